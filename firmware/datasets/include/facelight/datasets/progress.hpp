#pragma once
// A progress bar for long tool runs: drawn on a terminal (stderr is a TTY), silent otherwise so logs stay clean.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace facelight::datasets {

class ProgressBar {
 public:
  ProgressBar(std::string label, std::size_t total)
      : label_(std::move(label)),
        total_(total),
        tty_(isatty(STDERR_FILENO) == 1),
        start_(std::chrono::steady_clock::now()) {}
  ~ProgressBar() { finish(); }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void update(std::size_t done) {
    done_ = done;
    if (!tty_ || total_ == 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double frac = static_cast<double>(done) / static_cast<double>(total_);
    const int width = 30, filled = static_cast<int>(frac * width);
    const double secs = std::chrono::duration<double>(now - start_).count();
    const double eta = frac > 0 ? secs * (1 - frac) / frac : 0;
    std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu  %.0fs, %.0fs left ", label_.c_str(), filled,
                 "##############################", width - filled, "", done, total_, secs, eta);
    std::fflush(stderr);
  }
  void finish() {
    if (finished_) return;
    finished_ = true;
    if (tty_ && total_ > 0) std::fprintf(stderr, "\n");
  }

 private:
  std::string label_;
  std::size_t total_, done_ = 0;
  bool tty_, finished_ = false;
  std::chrono::steady_clock::time_point start_, last_{};
};

}  // namespace facelight::datasets
