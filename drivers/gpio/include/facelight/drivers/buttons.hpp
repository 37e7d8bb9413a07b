#pragma once
// Buttons (calibrate, snapshot, record) with debounce, and the status LED patterns.
//
// Debounce works on the kernel's edge timestamps, not on when we happened to read them: a line's new level is
// accepted once no further edge has arrived for `debounce`; the resulting event carries the stamp of the *first*
// edge of the burst (the moment the finger pressed). Events are logical: Rising = pressed, Falling = released,
// after the active-low inversion. Thread safety: one thread at a time.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/sensors.hpp"
#include "facelight/drivers/gpio.hpp"

namespace facelight::drivers {

struct ButtonSpec {
  std::string name;  ///< "calibrate", "snapshot", "record", ...
  bool activeLow = true;
};

/// Pure state machine: feed raw edges, poll with the current time, get debounced logical events.
class ButtonDebouncer {
 public:
  /// `initialLevels` are the physical levels at start (one per button).
  ButtonDebouncer(std::vector<ButtonSpec> buttons, std::vector<bool> initialLevels, Duration debounce);
  void edge(const RawEdge& e);
  /// Events whose level has been stable for `debounce` by `now`, in stamp order.
  [[nodiscard]] std::vector<GpioEvent> poll(Timestamp now);
  /// The earliest time at which poll() could emit something new (or nullopt when nothing is pending).
  [[nodiscard]] std::optional<Timestamp> nextDeadline() const;
  [[nodiscard]] bool pressed(std::size_t index) const;
  [[nodiscard]] std::uint64_t bouncesFiltered() const { return bounces_; }

 private:
  struct Line {
    ButtonSpec spec;
    bool stable = true;   ///< physical level accepted
    bool current = true;  ///< physical level after the latest edge
    Timestamp burstStart{};
    Timestamp lastEdge{};
    bool pending = false;
  };
  std::vector<Line> lines_;
  Duration debounce_;
  std::uint64_t bounces_ = 0;
};

/// Buttons on a GpioInputs, debounced.
class Buttons {
 public:
  /// Borrows inputs and clock. Reads the initial levels; fails if the button count differs from the lines'.
  [[nodiscard]] static Result<std::unique_ptr<Buttons>> open(GpioInputs& inputs, Clock& clock,
                                                             std::vector<ButtonSpec> buttons,
                                                             Duration debounce = std::chrono::milliseconds(20));
  /// Waits up to `timeout` for debounced events (returns early when some are ready).
  [[nodiscard]] Result<std::vector<GpioEvent>> wait(Duration timeout);

 private:
  Buttons(GpioInputs& inputs, Clock& clock, ButtonDebouncer debouncer)
      : inputs_(inputs), clock_(clock), debouncer_(std::move(debouncer)) {}
  GpioInputs& inputs_;
  Clock& clock_;
  ButtonDebouncer debouncer_;
};

enum class LedPattern : std::uint8_t {
  Off,
  On,
  SlowBlink,  ///< 1 Hz, 50 % (starting up, waiting for the first frame)
  FastBlink,  ///< 4 Hz, 50 % (learning the user's face)
  Heartbeat,  ///< two 100 ms blips every 1.2 s (running, healthy)
  ErrorCode,  ///< `code` blinks of 200 ms on / 200 ms off, then 1.2 s dark (fault number `code`)
};

/// The LED level `sinceStart` into a pattern. Pure.
[[nodiscard]] bool ledLevel(LedPattern pattern, int code, Duration sinceStart);

/// Drives an output line with a pattern; writes only when the level changes.
class StatusLed {
 public:
  explicit StatusLed(GpioOutput& out) : out_(out) {}
  void setPattern(LedPattern pattern, Timestamp now, int code = 0);
  [[nodiscard]] Status update(Timestamp now);

 private:
  GpioOutput& out_;
  LedPattern pattern_ = LedPattern::Off;
  int code_ = 0;
  Timestamp start_{};
  int written_ = -1;  ///< -1: nothing written yet
};

}  // namespace facelight::drivers
