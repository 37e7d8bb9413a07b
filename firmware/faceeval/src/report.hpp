#pragma once
// Small output helpers of facelight-faceeval: a terminal progress bar, Markdown/CSV tables, statistics.
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"

namespace facelight::faceeval {

/// A one-line progress bar on stderr, drawn only when stderr is a terminal.
class Progress {
 public:
  Progress(std::string label, std::size_t total);
  void step(std::size_t n = 1);
  void done();

 private:
  std::string label_;
  std::size_t total_, count_ = 0;
  bool tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// A table kept as strings: written as Markdown (for people) and as CSV (for tools).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  [[nodiscard]] std::string markdown() const;
  [[nodiscard]] std::string csv() const;
};

/// CPU time of the calling thread, milliseconds: per-frame costs that do not depend on how loaded the machine is.
[[nodiscard]] double threadCpu_ms();

[[nodiscard]] std::string fmt(double v, int decimals = 1);
[[nodiscard]] double median(std::vector<double> v);  ///< NaN for an empty vector
[[nodiscard]] double mean(const std::vector<double>& v);
[[nodiscard]] Status writeText(const std::filesystem::path& file, const std::string& text);

}  // namespace facelight::faceeval
