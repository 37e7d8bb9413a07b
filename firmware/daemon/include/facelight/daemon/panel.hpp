#pragma once
// The unit's buttons and status LED (board file [gpio]; drivers/gpio: libgpiod, debounced on the kernel's edge
// stamps). Buttons: "calibrate" forgets the learnt user (a new person holds the unit), "snapshot" writes the full
// status to the journal and the pictures of `facelightctl snapshot` to its folder (facelightd, off the panel
// thread), "record" starts a recording of the session or stops the open one (Daemon::toggleRecording;
// every edge of every button goes into it too). The LED shows the daemon's state (ledPatternFor).
//
// Threads: one panel thread calls step(); the actions it runs must be thread-safe (they are: Daemon's).
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "facelight/daemon/health.hpp"
#include "facelight/daemon/user_learner.hpp"
#include "facelight/drivers/buttons.hpp"
#include "facelight/drivers/gpio.hpp"

namespace facelight::daemon {

struct PanelState {
  bool ready = false;      ///< the first estimate is out
  bool healthy = false;    ///< HealthVerdict::healthy
  bool fatal = false;      ///< a worker failed for good
  bool imuFaulty = false;  ///< the IMU is missing or faulting
  UserLearner::Stage user = UserLearner::Stage::Off;
  bool recording = false;  ///< a recording of the session is open
};

/// Pure: the LED's pattern for a state. Slow blink until the first estimate; error code 1 (one blink) when a worker
/// failed or went stale, 2 when the IMU is missing or faulting; steady on while recording (the record button's answer);
/// fast blink while the user's face is being learnt;
/// the heartbeat when all is well.
struct LedChoice {
  drivers::LedPattern pattern = drivers::LedPattern::Off;
  int code = 0;
};
[[nodiscard]] LedChoice ledPatternFor(const PanelState& s);

struct PanelActions {
  std::function<void()> forgetUser;
  std::function<void()> snapshot;
  std::function<void(const std::string&)> log;  ///< one line for the journal
  std::function<void()> record;                 ///< toggles the session's recording
  std::function<void(const GpioEvent&)> event;  ///< every debounced edge, before it is acted on (the recording)
};

/// An LED wired active-low (the board's `active_low`): the pattern's "on" drives the line low.
class ActiveLowOutput final : public drivers::GpioOutput {
 public:
  explicit ActiveLowOutput(std::unique_ptr<drivers::GpioOutput> line) : line_(std::move(line)) {}
  [[nodiscard]] Status set(bool on) override { return line_->set(!on); }

 private:
  std::unique_ptr<drivers::GpioOutput> line_;
};

class Panel {
 public:
  /// Borrows everything; `buttons` and `led` may each be null (the board has none, or they could not be opened).
  Panel(drivers::Buttons* buttons, drivers::StatusLed* led, drivers::Clock& clock)
      : buttons_(buttons), led_(led), clock_(clock) {}
  /// One turn: waits up to `timeout` for button presses and acts on them, then sets and drives the LED.
  /// Errors of the GPIO lines are logged through `actions.log`, never thrown.
  void step(Duration timeout, const PanelState& state, const PanelActions& actions);
  [[nodiscard]] std::uint64_t presses() const { return presses_; }

 private:
  drivers::Buttons* buttons_;
  drivers::StatusLed* led_;
  drivers::Clock& clock_;
  std::uint64_t presses_ = 0;
  std::string lastError_;
};

}  // namespace facelight::daemon
