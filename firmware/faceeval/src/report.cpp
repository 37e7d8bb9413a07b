#include "report.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

namespace facelight::faceeval {

Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)), total_(total), tty_(isatty(STDERR_FILENO) != 0) {}

void Progress::step(std::size_t n) {
  count_ += n;
  if (!tty_ || total_ == 0) return;
  const double frac = std::min(1.0, static_cast<double>(count_) / static_cast<double>(total_));
  const int width = 30, filled = static_cast<int>(frac * width);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = frac > 0 ? elapsed * (1 - frac) / frac : 0;
  std::fprintf(stderr, "\r%s [%s%s] %zu/%zu  %.0f s left ", label_.c_str(), std::string(filled, '#').c_str(),
               std::string(width - filled, '.').c_str(), count_, total_, eta);
  std::fflush(stderr);
}

void Progress::done() {
  if (tty_) std::fprintf(stderr, "\n");
}

std::string Table::markdown() const {
  std::ostringstream s;
  auto line = [&](const std::vector<std::string>& cells) {
    s << '|';
    for (const auto& c : cells) s << ' ' << c << " |";
    s << '\n';
  };
  line(header);
  s << '|';
  for (std::size_t i = 0; i < header.size(); ++i) s << "---|";
  s << '\n';
  for (const auto& r : rows) line(r);
  return s.str();
}

std::string Table::csv() const {
  std::ostringstream s;
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const bool quote = cells[i].find_first_of(",\"") != std::string::npos;
      if (i) s << ',';
      if (quote) {
        s << '"';
        for (char ch : cells[i]) s << (ch == '"' ? "\"\"" : std::string(1, ch));
        s << '"';
      } else {
        s << cells[i];
      }
    }
    s << '\n';
  };
  line(header);
  for (const auto& r : rows) line(r);
  return s.str();
}

double threadCpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

std::string fmt(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

Status writeText(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) return makeError("faceeval: cannot open " + file.string() + " for writing");
  out << text;
  if (!out.flush()) return makeError("faceeval: writing " + file.string() + " failed");
  return {};
}

}  // namespace facelight::faceeval
