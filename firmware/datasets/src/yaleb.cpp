#include "facelight/datasets/yaleb.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <string_view>
#include <system_error>

namespace facelight::datasets {
namespace {

// A plain decimal ("50", "-7.25", "+12.5": an optional sign, digits at both ends, no exponent) filling t exactly.
std::optional<double> decimal(std::string_view t) {
  bool negative = false;
  if (!t.empty() && (t.front() == '+' || t.front() == '-')) negative = t.front() == '-', t.remove_prefix(1);
  if (t.empty() || !std::isdigit(static_cast<unsigned char>(t.front())) ||
      !std::isdigit(static_cast<unsigned char>(t.back())))
    return std::nullopt;  // no "+.5", no "+-1", no "+5."
  double v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v, std::chars_format::fixed);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || !std::isfinite(v)) return std::nullopt;
  return negative ? -v : v;
}

// The same with its sign written ("+050", "-20"), filling s[pos, end) exactly: a file name's angle.
std::optional<double> signedDecimal(const std::string& s, std::size_t pos, std::size_t end) {
  if (pos >= end || end > s.size() || (s[pos] != '+' && s[pos] != '-')) return std::nullopt;
  return decimal(std::string_view(s).substr(pos, end - pos));
}

std::string trimmed(std::string_view t) {
  const auto b = t.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  return std::string(t.substr(b, t.find_last_not_of(" \t\r") - b + 1));
}

// One CSV record's fields (RFC 4180 as spreadsheets write it): a field may be quoted, "" inside quotes is one quote,
// a comma inside quotes is text; blanks around a field (and around its quotes) are dropped. A quote left open at the
// end of the line (a field spanning lines, which a manifest has no need of), text after a closing quote, or a quote
// inside an unquoted field is an error.
Result<std::vector<std::string>> csvFields(std::string_view line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  for (;;) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::string field;
    if (i < line.size() && line[i] == '"') {
      const std::size_t open = i++;
      for (;;) {
        if (i >= line.size())
          return makeError("the quote opened at column " + std::to_string(open + 1) + " is not closed on its line");
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"', i += 2;
            continue;
          }
          ++i;
          break;
        }
        field += line[i++];
      }
      const std::size_t closedAt = i;  // the closing quote's column, 1-based
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i < line.size() && line[i] != ',')
        return makeError("text after the quoted field closed at column " + std::to_string(closedAt));
    } else {
      const auto comma = line.find(',', i);
      const std::string_view raw = line.substr(i, comma == std::string_view::npos ? comma : comma - i);
      if (raw.find('"') != std::string_view::npos)
        return makeError("a quote inside the unquoted field '" + trimmed(raw) + "'");
      field = trimmed(raw);
      i += raw.size();
    }
    out.push_back(std::move(field));
    if (i >= line.size()) return out;
    ++i;  // the comma
  }
}

bool validAngles(double azimuth, double elevation) {
  return azimuth >= -180 && azimuth <= 180 && elevation >= -90 && elevation <= 90;
}

void sortSubject(YaleSubject& subj) {
  std::sort(subj.images.begin(), subj.images.end(),
            [](const YaleImage& a, const YaleImage& b) { return a.file < b.file; });
  std::sort(subj.flaggedBad.begin(), subj.flaggedBad.end());
}

// The folder's MANIFEST.csv as the list of its images (scanYaleDataset's contract).
Status readManifest(const std::filesystem::path& file, YaleDataset& ds) {
  std::ifstream in(file);
  if (!in) return makeError(file.string() + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) return makeError(file.string() + ": empty (a header line is needed)");
  if (line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);  // a spreadsheet's UTF-8 byte-order mark
  const auto headerFields = csvFields(line);
  if (!headerFields) return makeError(file.string() + " line 1: " + headerFields.error().message);
  const std::vector<std::string>& header = *headerFields;
  auto column = [&](const char* name) -> std::optional<std::size_t> {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) return std::nullopt;
    return static_cast<std::size_t>(it - header.begin());
  };
  const auto subjectCol = column("subject"), fileCol = column("file"), azCol = column("azimuth_deg"),
             elCol = column("elevation_deg"), statusCol = column("status");
  if (!subjectCol || !fileCol || !azCol || !elCol)
    return makeError(file.string() + ": the header needs subject, file, azimuth_deg and elevation_deg columns");
  std::map<std::string, YaleSubject> subjects;
  std::set<std::filesystem::path> listed;
  for (int n = 2; std::getline(in, line); ++n) {
    if (trimmed(line).empty()) continue;
    const std::string where = file.string() + " line " + std::to_string(n);
    const auto fields = csvFields(line);
    if (!fields) return makeError(where + ": " + fields.error().message);
    const std::vector<std::string>& f = *fields;
    if (f.size() != header.size())
      return makeError(where + ": " + std::to_string(f.size()) + " fields, the header has " +
                       std::to_string(header.size()));
    const std::string& name = f[*subjectCol];
    const std::string& fileName = f[*fileCol];
    if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos)
      return makeError(where + ": subject '" + name + "' is not a folder name");
    if (fileName.empty() || fileName.find('/') != std::string::npos)
      return makeError(where + ": file '" + fileName + "' is not a file name");
    const std::filesystem::path path = ds.root / name / fileName;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return makeError(where + ": " + path.string() + " is missing");
    YaleSubject& subj = subjects[name];
    subj.name = name;
    listed.insert(path);
    const std::string status = statusCol ? f[*statusCol] : "ok";
    if (status == "bad") {
      subj.flaggedBad.push_back(path);
    } else if (status == "ambient") {
      subj.ambient = path;
    } else if (status == "ok" || status.empty()) {
      const auto az = decimal(f[*azCol]), el = decimal(f[*elCol]);
      if (!az || !el || !validAngles(*az, *el))
        return makeError(where + ": azimuth '" + f[*azCol] + "', elevation '" + f[*elCol] +
                         "' are not angles in [-180, 180] x [-90, 90] degrees");
      if (const auto named = parseYaleName(path);
          named && (std::abs(named->azimuth_deg - *az) > 0.01 || std::abs(named->elevation_deg - *el) > 0.01))
        return makeError(where + ": " + fileName + " names other angles than the manifest's (" + f[*azCol] + ", " +
                         f[*elCol] + ")");
      YaleImage img;
      img.subject = name;
      img.file = path;
      img.azimuth_deg = *az;
      img.elevation_deg = *el;
      subj.images.push_back(std::move(img));
    } else {
      return makeError(where + ": status '" + status + "' is none of ok, bad, ambient");
    }
  }
  for (auto& [name, subj] : subjects) {
    sortSubject(subj);
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(ds.root / name, ec))
      if (e.path().extension() == ".pgm" && !listed.contains(e.path())) ++ds.unlisted;
    ds.subjects.push_back(std::move(subj));
  }
  ds.fromManifest = true;
  return {};
}

}  // namespace

std::size_t YaleDataset::imageCount() const {
  std::size_t n = 0;
  for (const auto& s : subjects) n += s.images.size();
  return n;
}
std::size_t YaleDataset::badCount() const {
  std::size_t n = 0;
  for (const auto& s : subjects) n += s.flaggedBad.size();
  return n;
}

const YaleImage* mostFrontalLit(const YaleSubject& subject) {
  const YaleImage* best = nullptr;
  double bestCos = -2;
  for (const YaleImage& y : subject.images) {
    const double c = -y.lightDirection().z();  // cos of the angle to the camera axis (towards the viewer: −z)
    if (c > bestCos) best = &y, bestCos = c;
  }
  return best;
}

std::optional<YaleImage> parseYaleName(const std::filesystem::path& file) {
  // yaleB01_P00A+050E-20.pgm; a light anywhere: yaleB01_P00A+012.5E-07.25.pgm
  const std::string n = file.filename().string();
  if (!n.ends_with(".pgm")) return std::nullopt;
  const auto p = n.rfind("_P");
  if (p == std::string::npos || p == 0 || p + 5 > n.size() || !std::isdigit(static_cast<unsigned char>(n[p + 2])) ||
      !std::isdigit(static_cast<unsigned char>(n[p + 3])) || n[p + 4] != 'A')
    return std::nullopt;
  const std::size_t azAt = p + 5, end = n.size() - 4;
  const auto e = n.find('E', azAt);
  if (e == std::string::npos || e >= end) return std::nullopt;
  const auto az = signedDecimal(n, azAt, e);
  const auto el = signedDecimal(n, e + 1, end);
  if (!az || !el || !validAngles(*az, *el)) return std::nullopt;
  YaleImage img;
  img.subject = n.substr(0, p);
  img.file = file;
  img.azimuth_deg = *az;
  img.elevation_deg = *el;
  return img;
}

Result<YaleDataset> scanYaleDataset(const std::filesystem::path& root) {
  std::error_code ec;
  if (!std::filesystem::exists(root, ec)) return makeError(root.string() + ": no such folder");
  if (!std::filesystem::is_directory(root, ec)) return makeError(root.string() + ": not a folder");
  YaleDataset ds;
  ds.root = root;
  if (const auto manifest = root / "MANIFEST.csv"; std::filesystem::exists(manifest, ec)) {
    if (Status s = readManifest(manifest, ds); !s) return s.error();
    if (ds.subjects.empty()) return makeError(manifest.string() + ": lists no image");
    return ds;
  }
  for (const auto& entry : std::filesystem::directory_iterator(root, ec)) {
    if (!entry.is_directory()) continue;
    YaleSubject subj;
    subj.name = entry.path().filename().string();
    for (const auto& f : std::filesystem::directory_iterator(entry.path(), ec)) {
      const std::string fn = f.path().filename().string();
      if (fn.size() > 8 && fn.ends_with(".pgm.bad")) {
        subj.flaggedBad.push_back(f.path());
      } else if (fn.ends_with("_Ambient.pgm")) {
        subj.ambient = f.path();
      } else if (auto img = parseYaleName(f.path())) {
        subj.images.push_back(*img);
      }
    }
    if (subj.images.empty() && !subj.ambient && subj.flaggedBad.empty()) continue;  // not a subject's folder
    sortSubject(subj);
    ds.subjects.push_back(std::move(subj));
  }
  if (ec) return makeError(root.string() + ": cannot list: " + ec.message());
  if (ds.subjects.empty())
    return makeError(
        root.string() +
        ": no subject folders found (no MANIFEST.csv, and no folder holds SUBJECT_PnnA±azE±el.pgm images)");
  std::sort(ds.subjects.begin(), ds.subjects.end(),
            [](const YaleSubject& a, const YaleSubject& b) { return a.name < b.name; });
  return ds;
}

}  // namespace facelight::datasets
