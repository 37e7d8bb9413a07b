// The shared pieces of facelight-stageeval: timing, statistics, and the CSV + Markdown writer.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <system_error>

#include "stageeval.hpp"

namespace facelight::stageeval {

namespace fs = std::filesystem;

double threadCpuNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0 : std::sqrt(s / static_cast<double>(v.size()));
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::max(1.0, std::ceil(p * static_cast<double>(v.size()))));
  return v[std::min(v.size(), rank) - 1];
}

std::string num(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

Status prepareOutputDir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    return makeError("cannot make the output folder " + dir.string() + (ec ? ": " + ec.message() : ""));
  }
  const fs::path probe = dir / ".stageeval-write-test";
  if (!std::ofstream(probe).good()) return makeError("cannot write in the output folder " + dir.string());
  fs::remove(probe, ec);
  return {};
}

namespace {

std::string csvText(const Table& t) {
  std::string s = "setting,is_default,error,error_unit,cpu_ms";
  if (!t.rows.empty())
    for (const auto& [name, value] : t.rows.front().extra) s += "," + name;
  s += "\n";
  for (const Row& r : t.rows) {
    s +=
        r.setting + "," + (r.isDefault ? "1" : "0") + "," + num(r.error, 6) + "," + r.errorUnit + "," + num(r.cpuMs, 6);
    for (const auto& [name, value] : r.extra) s += "," + value;
    s += "\n";
  }
  return s;
}

std::string markdownText(const std::string& command, const Table& t) {
  std::string s = "Command: `" + command + "`\n\n# " + t.title + "\n\n";
  for (const std::string& n : t.notes) s += n + "\n\n";
  s += "| setting | default | error | unit | CPU ms/call |";
  std::string rule = "|---|---|---|---|---|";
  if (!t.rows.empty())
    for (const auto& [name, value] : t.rows.front().extra) {
      s += " " + name + " |";
      rule += "---|";
    }
  s += "\n" + rule + "\n";
  for (const Row& r : t.rows) {
    s += "| " + r.setting + " | " + (r.isDefault ? "**yes**" : "") + " | " + num(r.error) + " | " + r.errorUnit +
         " | " + num(r.cpuMs) + " |";
    for (const auto& [name, value] : r.extra) s += " " + value + " |";
    s += "\n";
  }
  return s;
}

Status writeFile(const fs::path& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  f.close();
  if (!f) return makeError("cannot write " + path.string());
  return {};
}

}  // namespace

Status writeTable(const fs::path& dir, const std::string& stem, const std::string& command, const Table& table) {
  if (Status s = writeFile(dir / (stem + ".csv"), csvText(table)); !s) return s;
  return writeFile(dir / (stem + ".md"), markdownText(command, table));
}

}  // namespace facelight::stageeval
