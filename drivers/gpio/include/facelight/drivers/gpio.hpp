#pragma once
// GPIO: input lines with kernel-timestamped edge events, output lines, and their backends — Linux (libgpiod 1.6,
// the C API Debian 12 ships: gpiod_chip_open_by_name, gpiod_line_request_*, gpiod_line_event_wait_bulk) and a
// simulated one for tests. Edge stamps come from the kernel (struct gpiod_line_event.ts), which the GPIO v1 uAPI
// takes on CLOCK_MONOTONIC since Linux 5.7 — the same clock as every other sensor stamp.
// Thread safety: one thread at a time per object.
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/core/sensors.hpp"
#include "facelight/drivers/clock.hpp"

namespace facelight::drivers {

/// A physical edge on input `index` (the position in the requested line list), before debouncing.
struct RawEdge {
  Timestamp stamp;
  std::size_t index = 0;
  GpioEdge edge = GpioEdge::Rising;  ///< physical level change (Rising: low → high)
};

class GpioInputs {
 public:
  virtual ~GpioInputs() = default;
  /// Blocks up to `timeout` for edges; returns those that arrived (possibly none).
  [[nodiscard]] virtual Result<std::vector<RawEdge>> wait(Duration timeout) = 0;
  /// Current physical level of input `index`.
  [[nodiscard]] virtual Result<bool> level(std::size_t index) = 0;
  [[nodiscard]] virtual std::size_t count() const = 0;
};

class GpioOutput {
 public:
  virtual ~GpioOutput() = default;
  [[nodiscard]] virtual Status set(bool high) = 0;
};

// ---- Linux (libgpiod 1.6) --------------------------------------------------------------------------------

struct GpioLineRequest {
  std::string chip = "gpiochip0";  ///< name under /dev, or a full path
  std::vector<unsigned> offsets;   ///< line offsets on that chip
  bool pullUp = true;              ///< bias pull-up (buttons to ground)
  std::string consumer = "facelight";
};

/// Opens the chip and requests both-edge events on the lines. A missing /dev/gpiochip* is a clear error.
[[nodiscard]] Result<std::unique_ptr<GpioInputs>> openLinuxGpioInputs(const GpioLineRequest& request);
/// The offset of the line the kernel calls `lineName` (gpioinfo's names, as board files give them) on `chip`.
[[nodiscard]] Result<unsigned> findLinuxGpioLine(const std::string& chip, const std::string& lineName);
/// Requests one output line, initially `initial`.
[[nodiscard]] Result<std::unique_ptr<GpioOutput>> openLinuxGpioOutput(const std::string& chip, unsigned offset,
                                                                      bool initial,
                                                                      const std::string& consumer = "facelight");

// ---- simulation -------------------------------------------------------------------------------------------

/// Inputs driven by a script of edges on a ManualClock: wait() advances the clock to the next edge (or by the
/// whole timeout), as a blocking wait would.
class SimGpioInputs final : public GpioInputs {
 public:
  SimGpioInputs(ManualClock& clock, std::size_t count, bool initialLevel = true)
      : clock_(clock), levels_(count, initialLevel), count_(count) {}
  /// Edges must be injected in time order per call sequence; the level follows them.
  void inject(const RawEdge& e) { pending_.push_back(e); }
  /// A press on an active-low button with contact bounce: `bounces` extra transitions `bounceGap` apart at both
  /// the press and the release.
  void injectBouncyPress(std::size_t index, Timestamp start, Duration held, int bounces, Duration bounceGap);
  /// Make the next wait() fail (a device error).
  void failNextWait(std::string why) { failure_ = std::move(why); }
  [[nodiscard]] Result<std::vector<RawEdge>> wait(Duration timeout) override;
  [[nodiscard]] Result<bool> level(std::size_t index) override;
  [[nodiscard]] std::size_t count() const override { return count_; }

 private:
  ManualClock& clock_;
  std::vector<bool> levels_;
  std::size_t count_;
  std::deque<RawEdge> pending_;
  std::string failure_;
};

/// Records every level written, with the clock's time.
class SimGpioOutput final : public GpioOutput {
 public:
  explicit SimGpioOutput(Clock& clock) : clock_(clock) {}
  [[nodiscard]] Status set(bool high) override {
    writes_.push_back({clock_.now(), high});
    return {};
  }
  struct Write {
    Timestamp t;
    bool high;
  };
  [[nodiscard]] const std::vector<Write>& writes() const { return writes_; }

 private:
  Clock& clock_;
  std::vector<Write> writes_;
};

}  // namespace facelight::drivers
