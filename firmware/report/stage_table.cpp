#include "stage_table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

namespace facelight::report {
namespace {

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// Three significant digits, plain for 0.001..99999, else exponent.
std::string num(double v) {
  if (v == 0) return "0";
  const double a = std::fabs(v);
  if (a >= 1e5 || a < 1e-3) return fmt("%.2e", v);
  if (a >= 100) return fmt("%.0f", v);
  if (a >= 10) return fmt("%.1f", v);
  if (a >= 1) return fmt("%.2f", v);
  return fmt("%.3g", v);
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

Result<std::size_t> Csv::column(std::string_view name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  std::string have;
  for (const auto& h : header) have += (have.empty() ? "" : ", ") + h;
  return makeError("no column '" + std::string(name) + "' (the columns: " + have + ")");
}

Result<Csv> parseCsv(std::string_view text, const std::string& where) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, fieldStarted = false;
  std::size_t line = 1;
  auto endRecord = [&] {
    if (fieldStarted || !record.empty()) {
      record.push_back(std::move(field));
      records.push_back(std::move(record));
    }
    record.clear();
    field.clear();
    fieldStarted = false;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        if (c == '\n') ++line;
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
      fieldStarted = true;
    } else if (c == ',') {
      record.push_back(std::move(field));
      field.clear();
      fieldStarted = true;
    } else if (c == '\n') {
      endRecord();
      ++line;
    } else if (c != '\r') {
      field += c;
      fieldStarted = true;
    }
  }
  if (quoted) return makeError(where + ":" + std::to_string(line) + ": a quoted field is not closed");
  endRecord();
  if (records.empty()) return makeError(where + ": empty (no header)");
  Csv csv;
  csv.header = std::move(records.front());
  for (std::size_t r = 1; r < records.size(); ++r) {
    if (records[r].size() != csv.header.size())
      return makeError(where + ": record " + std::to_string(r + 1) + " has " + std::to_string(records[r].size()) +
                       " fields, the header " + std::to_string(csv.header.size()));
    csv.rows.push_back(std::move(records[r]));
  }
  return csv;
}

Result<Csv> readCsv(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return makeError(file.string() + ": cannot be read (was it written?)");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseCsv(ss.str(), file.string());
}

Result<double> parseNumber(std::string_view field, const std::string& what) {
  std::string_view s = field;
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size())
    return makeError(what + ": '" + std::string(field) + "' is not a number");
  return v;
}

std::vector<bool> paretoFront(const std::vector<Point>& points) {
  std::vector<bool> front(points.size(), true);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = 0; j < points.size() && front[i]; ++j) {
      const Point& a = points[j];
      const Point& b = points[i];
      if (a.cpuMs <= b.cpuMs && a.error <= b.error && (a.cpuMs < b.cpuMs || a.error < b.error)) front[i] = false;
    }
  return front;
}

Status validate(const StageTable& t) {
  if (t.points.empty()) return makeError(t.id + ": no settings measured");
  std::size_t defaults = 0;
  std::set<std::string> seen;
  for (const auto& p : t.points) {
    if (!std::isfinite(p.error)) return makeError(t.id + ": '" + p.setting + "' has a non-finite error");
    if (!std::isfinite(p.cpuMs) || p.cpuMs < 0)
      return makeError(t.id + ": '" + p.setting + "' has a non-finite or negative time");
    if (!seen.insert(p.setting).second) return makeError(t.id + ": setting '" + p.setting + "' twice");
    defaults += p.isDefault ? 1 : 0;
  }
  if (defaults != 1)
    return makeError(t.id + ": " + std::to_string(defaults) + " settings marked the shipped default (want one)");
  return {};
}

std::string toCsv(const StageTable& t) {
  const auto front = paretoFront(t.points);
  std::string s = "setting,is_default,on_front,error,cpu_ms\n";
  for (std::size_t i = 0; i < t.points.size(); ++i) {
    const Point& p = t.points[i];
    s += csvField(p.setting) + ',' + (p.isDefault ? "1" : "0") + ',' + (front[i] ? "1" : "0") + ',' +
         fmt("%.6g", p.error) + ',' + fmt("%.6g", p.cpuMs) + '\n';
  }
  return s;
}

std::string defaultStanding(const StageTable& t) {
  const auto front = paretoFront(t.points);
  const auto d = std::find_if(t.points.begin(), t.points.end(), [](const Point& p) { return p.isDefault; });
  if (d == t.points.end()) return "no default marked";
  if (front[static_cast<std::size_t>(d - t.points.begin())]) return "The shipped default is on the Pareto front";
  // The dominating point closest in time.
  const Point* best = nullptr;
  for (const auto& p : t.points)
    if (p.cpuMs <= d->cpuMs && p.error <= d->error && (p.cpuMs < d->cpuMs || p.error < d->error))
      if (!best || std::fabs(p.cpuMs - d->cpuMs) < std::fabs(best->cpuMs - d->cpuMs)) best = &p;
  return "The shipped default is dominated by `" + best->setting + "` (" + num(best->error) + " at " +
         num(best->cpuMs) + " ms against " + num(d->error) + " at " + num(d->cpuMs) + " ms)";
}

std::string toMarkdown(const StageTable& t, const std::string& pngName) {
  const auto front = paretoFront(t.points);
  std::vector<std::size_t> order(t.points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return t.points[a].cpuMs < t.points[b].cpuMs; });
  std::string s = "## " + t.title + "\n\n";
  s += "Knobs: " + t.knobs + ". Command: `" + t.command + "`.";
  if (!t.note.empty()) s += " " + t.note;
  s += "\n\n| setting | " + t.errorLabel + " | " + t.timeLabel + " | front |\n|---|---|---|---|\n";
  for (std::size_t i : order) {
    const Point& p = t.points[i];
    const std::string b = p.isDefault ? "**" : "";
    s += "| " + b + p.setting + (p.isDefault ? " (default)" : "") + b + " | " + num(p.error) + " | " + num(p.cpuMs) +
         " | " + (front[i] ? "◆" : "") + " |\n";
  }
  s += "\n" + defaultStanding(t) + ".\n\n![" + t.title + "](" + pngName + ")\n\n";
  return s;
}

bool writePlot(const StageTable& t, const std::filesystem::path& png) {
  if (t.points.empty()) return false;
  const int W = 900, H = 560, L = 80, R = 30, T = 46, B = 64;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double tmin = 1e300, tmax = 0, emin = 1e300, emax = -1e300;
  for (const auto& p : t.points) {
    tmin = std::min(tmin, p.cpuMs), tmax = std::max(tmax, p.cpuMs);
    emin = std::min(emin, p.error), emax = std::max(emax, p.error);
  }
  const bool logX = tmin > 0 && tmax / tmin > 20;
  auto xv = [&](double ms) { return logX ? std::log10(ms) : ms; };
  double x0 = xv(tmin), x1 = xv(tmax);
  if (x1 - x0 < 1e-12) x0 -= logX ? 0.5 : std::max(1e-6, 0.5 * tmin), x1 += logX ? 0.5 : std::max(1e-6, 0.5 * tmax);
  const double padX = 0.06 * (x1 - x0);
  x0 -= padX, x1 += padX;
  if (!logX) x0 = std::max(x0, 0.0);
  double y0 = std::min(0.0, emin), y1 = emax > y0 ? emax * 1.12 : y0 + 1;
  auto X = [&](double ms) { return L + static_cast<int>((xv(ms) - x0) / (x1 - x0) * (W - L - R)); };
  auto Y = [&](double e) { return H - B - static_cast<int>((e - y0) / (y1 - y0) * (H - T - B)); };
  const cv::Scalar black(0, 0, 0), grid(232, 232, 232), green(0, 150, 0), blue(180, 90, 0), red(0, 0, 220);
  cv::rectangle(img, {L, T}, {W - R, H - B}, black, 1);
  // Ticks: decades (and 2, 5) on a log axis, five steps on a linear one.
  std::vector<double> xt;
  if (logX) {
    for (double d = std::floor(x0); d <= x1; d += 1)
      for (double k : {1.0, 2.0, 5.0})  // 2 and 5 only where the axis spans few decades (else the labels collide)
        if (const double v = std::pow(10.0, d) * k;
            std::log10(v) >= x0 && std::log10(v) <= x1 && (k == 1.0 || x1 - x0 < 2.5))
          xt.push_back(v);
  } else {
    for (int k = 0; k <= 5; ++k) xt.push_back(x0 + (x1 - x0) * k / 5);
  }
  for (double v : xt) {
    cv::line(img, {X(v), T}, {X(v), H - B}, grid, 1);
    cv::putText(img, num(v), {X(v) - 14, H - B + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.42, black);
  }
  for (int k = 0; k <= 5; ++k) {
    const double e = y0 + (y1 - y0) * k / 5;
    cv::line(img, {L, Y(e)}, {W - R, Y(e)}, grid, 1);
    cv::putText(img, num(e), {4, Y(e) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.42, black);
  }
  cv::putText(img, t.title, {L, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, black);
  cv::putText(img, t.errorLabel + " against " + t.timeLabel + (logX ? " (log)" : ""), {L, 38}, cv::FONT_HERSHEY_SIMPLEX,
              0.45, black);
  const auto front = paretoFront(t.points);
  std::vector<std::size_t> f;
  for (std::size_t i = 0; i < t.points.size(); ++i)
    if (front[i]) f.push_back(i);
  std::sort(f.begin(), f.end(), [&](std::size_t a, std::size_t b) { return t.points[a].cpuMs < t.points[b].cpuMs; });
  // The front as a staircase: from each front point (by time) the error holds until the next, slower and better one.
  for (std::size_t k = 1; k < f.size(); ++k) {
    const Point& a = t.points[f[k - 1]];
    const Point& b = t.points[f[k]];
    cv::line(img, {X(a.cpuMs), Y(a.error)}, {X(b.cpuMs), Y(a.error)}, green, 2);
    cv::line(img, {X(b.cpuMs), Y(a.error)}, {X(b.cpuMs), Y(b.error)}, green, 2);
  }
  for (std::size_t i = 0; i < t.points.size(); ++i) {
    const Point& p = t.points[i];
    const cv::Point c{X(p.cpuMs), Y(p.error)};
    cv::circle(img, c, 4, front[i] ? green : blue, cv::FILLED);
    if (p.isDefault) cv::circle(img, c, 11, red, 2);
    if (t.points.size() <= 12 || front[i] || p.isDefault)  // a crowded plot labels the front and the default
      cv::putText(img, p.setting, {c.x + 7, c.y - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.33, p.isDefault ? red : black);
  }
  cv::putText(img, "green: Pareto front   red ring: shipped default", {L + 6, H - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              black);
  return cv::imwrite(png.string(), img);
}

}  // namespace facelight::report
