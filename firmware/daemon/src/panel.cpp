#include "facelight/daemon/panel.hpp"

#include <thread>

namespace facelight::daemon {

LedChoice ledPatternFor(const PanelState& s) {
  using drivers::LedPattern;
  if (s.fatal || (s.ready && !s.healthy)) return {LedPattern::ErrorCode, 1};
  if (!s.ready) return {LedPattern::SlowBlink, 0};
  if (s.imuFaulty) return {LedPattern::ErrorCode, 2};
  if (s.recording) return {LedPattern::On, 0};
  if (s.user == UserLearner::Stage::Shape || s.user == UserLearner::Stage::Face) return {LedPattern::FastBlink, 0};
  return {LedPattern::Heartbeat, 0};
}

void Panel::step(Duration timeout, const PanelState& state, const PanelActions& actions) {
  auto log = [&](const std::string& line) {
    if (actions.log) actions.log(line);
  };
  if (buttons_) {
    auto events = buttons_->wait(timeout);
    if (!events) {
      if (events.error().message != lastError_) log("buttons: " + events.error().message);
      lastError_ = events.error().message;
      clock_.sleepFor(timeout);  // a failing line must not spin the thread
    } else {
      for (const GpioEvent& e : *events) {
        if (actions.event) actions.event(e);
        if (e.edge != GpioEdge::Rising) continue;  // act on the press
        ++presses_;
        if (e.line == "calibrate") {
          log("button calibrate: forgetting the user; learning again");
          if (actions.forgetUser) actions.forgetUser();
        } else if (e.line == "snapshot") {
          if (actions.snapshot) actions.snapshot();
        } else if (e.line == "record") {
          if (actions.record) actions.record();
        } else {
          log("button " + e.line + ": not handled by facelightd");
        }
      }
    }
  } else {
    clock_.sleepFor(timeout);
  }
  if (led_) {
    const LedChoice c = ledPatternFor(state);
    const Timestamp now = clock_.now();
    led_->setPattern(c.pattern, now, c.code);
    if (Status s = led_->update(now); !s) {
      if (s.error().message != lastError_) log("status LED: " + s.error().message);
      lastError_ = s.error().message;
    }
  }
}

}  // namespace facelight::daemon
