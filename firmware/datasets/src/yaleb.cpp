#include "facelight/datasets/yaleb.hpp"

#include <algorithm>
#include <charconv>
#include <system_error>

namespace facelight::datasets {
namespace {

// Parses a signed integer with explicit sign at s[pos..pos+len).
std::optional<int> signedField(const std::string& s, std::size_t pos, std::size_t len) {
  if (pos + len > s.size() || (s[pos] != '+' && s[pos] != '-')) return std::nullopt;
  int v = 0;
  const char* b = s.data() + pos + 1;
  const auto r = std::from_chars(b, s.data() + pos + len, v);
  if (r.ec != std::errc() || r.ptr != s.data() + pos + len) return std::nullopt;
  return s[pos] == '-' ? -v : v;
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

std::optional<YaleImage> parseYaleName(const std::filesystem::path& file) {
  // yaleB01_P00A+050E-20.pgm
  const std::string n = file.filename().string();
  const auto p = n.find("_P00A");
  if (n.rfind("yaleB", 0) != 0 || p == std::string::npos || n.size() != p + 5 + 4 + 1 + 3 + 4) return std::nullopt;
  if (n.substr(n.size() - 4) != ".pgm" || n[p + 9] != 'E') return std::nullopt;
  const auto az = signedField(n, p + 5, 4);
  const auto el = signedField(n, p + 10, 3);
  if (!az || !el) return std::nullopt;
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
  for (const auto& entry : std::filesystem::directory_iterator(root, ec)) {
    if (!entry.is_directory() || entry.path().filename().string().rfind("yaleB", 0) != 0) continue;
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
    std::sort(subj.images.begin(), subj.images.end(),
              [](const YaleImage& a, const YaleImage& b) { return a.file < b.file; });
    std::sort(subj.flaggedBad.begin(), subj.flaggedBad.end());
    ds.subjects.push_back(std::move(subj));
  }
  if (ec) return makeError(root.string() + ": cannot list: " + ec.message());
  if (ds.subjects.empty()) return makeError(root.string() + ": no yaleB* subject folders found");
  std::sort(ds.subjects.begin(), ds.subjects.end(),
            [](const YaleSubject& a, const YaleSubject& b) { return a.name < b.name; });
  return ds;
}

}  // namespace facelight::datasets
