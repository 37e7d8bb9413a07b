#pragma once
// The driver-side clock. Drivers never read a clock directly: they are handed a Clock, so tests run against a
// ManualClock whose sleepFor() advances simulated time deterministically (and drives the chip simulators).
// Thread safety: MonotonicClock may be called from any thread; ManualClock from one thread at a time.
#include <ctime>

#include "facelight/core/conventions.hpp"

namespace facelight::drivers {

class Clock {
 public:
  virtual ~Clock() = default;
  /// CLOCK_MONOTONIC time now.
  [[nodiscard]] virtual Timestamp now() = 0;
  /// Block for (at least) d. Simulated clocks advance instead.
  virtual void sleepFor(Duration d) = 0;
};

/// The real CLOCK_MONOTONIC (the clock the kernel stamps GPIO edges and V4L2 buffers with).
class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] Timestamp now() override {
    timespec ts{};
    ::clock_gettime(CLOCK_MONOTONIC, &ts);
    return Timestamp{std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec)};
  }
  void sleepFor(Duration d) override {
    if (d <= Duration::zero()) return;
    timespec req{static_cast<time_t>(d.count() / 1'000'000'000), static_cast<long>(d.count() % 1'000'000'000)};
    while (::clock_nanosleep(CLOCK_MONOTONIC, 0, &req, &req) != 0) {
    }
  }
};

/// Simulated time: starts at `start`, moves only by sleepFor()/advance().
class ManualClock final : public Clock {
 public:
  explicit ManualClock(Timestamp start = Timestamp{}) : now_(start) {}
  [[nodiscard]] Timestamp now() override { return now_; }
  void sleepFor(Duration d) override {
    if (d > Duration::zero()) now_ = now_ + d;
  }
  void advance(Duration d) { sleepFor(d); }
  void set(Timestamp t) { now_ = t; }

 private:
  Timestamp now_;
};

}  // namespace facelight::drivers
