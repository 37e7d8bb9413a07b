#include "facelight/drivers/buttons.hpp"

#include <algorithm>

namespace facelight::drivers {

ButtonDebouncer::ButtonDebouncer(std::vector<ButtonSpec> buttons, std::vector<bool> initialLevels, Duration debounce)
    : debounce_(debounce) {
  for (std::size_t i = 0; i < buttons.size(); ++i) {
    Line l;
    l.spec = std::move(buttons[i]);
    l.stable = l.current = i < initialLevels.size() ? initialLevels[i] : l.spec.activeLow;
    lines_.push_back(std::move(l));
  }
}

void ButtonDebouncer::edge(const RawEdge& e) {
  if (e.index >= lines_.size()) return;
  Line& l = lines_[e.index];
  const bool level = e.edge == GpioEdge::Rising;
  if (!l.pending) {
    if (level == l.stable) return;  // a duplicate report of the settled level
    l.pending = true;
    l.burstStart = e.stamp;
  } else {
    ++bounces_;
  }
  l.current = level;
  l.lastEdge = e.stamp;
}

std::vector<GpioEvent> ButtonDebouncer::poll(Timestamp now) {
  std::vector<GpioEvent> out;
  for (Line& l : lines_) {
    if (!l.pending || now - l.lastEdge < debounce_) continue;
    l.pending = false;
    if (l.current == l.stable) continue;  // bounced back: no change
    l.stable = l.current;
    const bool pressed = l.spec.activeLow ? !l.stable : l.stable;
    out.push_back(GpioEvent{l.burstStart, l.spec.name, pressed ? GpioEdge::Rising : GpioEdge::Falling});
  }
  std::sort(out.begin(), out.end(), [](const GpioEvent& a, const GpioEvent& b) { return a.stamp < b.stamp; });
  return out;
}

std::optional<Timestamp> ButtonDebouncer::nextDeadline() const {
  std::optional<Timestamp> d;
  for (const Line& l : lines_) {
    if (l.pending && (!d || l.lastEdge + debounce_ < *d)) d = l.lastEdge + debounce_;
  }
  return d;
}

bool ButtonDebouncer::pressed(std::size_t i) const {
  const Line& l = lines_.at(i);
  return l.spec.activeLow ? !l.stable : l.stable;
}

Result<std::unique_ptr<Buttons>> Buttons::open(GpioInputs& inputs, Clock& clock, std::vector<ButtonSpec> buttons,
                                               Duration debounce) {
  if (buttons.size() != inputs.count()) {
    return makeError("buttons: " + std::to_string(buttons.size()) + " buttons for " + std::to_string(inputs.count()) +
                     " GPIO lines");
  }
  if (debounce <= Duration::zero()) return makeError("buttons: debounce must be > 0");
  std::vector<bool> levels;
  for (std::size_t i = 0; i < buttons.size(); ++i) {
    auto v = inputs.level(i);
    if (!v) return makeError("buttons: " + buttons[i].name + ": " + v.error().message);
    levels.push_back(*v);
  }
  return std::unique_ptr<Buttons>(new Buttons(inputs, clock, ButtonDebouncer(std::move(buttons), levels, debounce)));
}

Result<std::vector<GpioEvent>> Buttons::wait(Duration timeout) {
  const Timestamp deadline = clock_.now() + timeout;
  for (;;) {
    std::vector<GpioEvent> ev = debouncer_.poll(clock_.now());
    if (!ev.empty()) return ev;
    Timestamp until = deadline;
    if (auto d = debouncer_.nextDeadline(); d && *d < until) until = *d;
    const Duration left = until - clock_.now();
    auto edges = inputs_.wait(std::max(left, Duration::zero()));
    if (!edges) return edges.error();
    for (const RawEdge& e : *edges) debouncer_.edge(e);
    if (clock_.now() >= deadline && edges->empty()) return debouncer_.poll(clock_.now());
  }
}

// ---- LED patterns ------------------------------------------------------------------------------------------

bool ledLevel(LedPattern p, int code, Duration since) {
  using std::chrono::milliseconds;
  const auto ms = std::chrono::duration_cast<milliseconds>(std::max(since, Duration::zero())).count();
  switch (p) {
    case LedPattern::Off: return false;
    case LedPattern::On: return true;
    case LedPattern::SlowBlink: return ms % 1000 < 500;
    case LedPattern::FastBlink: return ms % 250 < 125;
    case LedPattern::Heartbeat: {
      const auto t = ms % 1200;
      return t < 100 || (t >= 250 && t < 350);
    }
    case LedPattern::ErrorCode: {
      const int n = std::max(1, code);
      const auto period = 400 * n + 1200;
      const auto t = ms % period;
      return t < 400 * n && t % 400 < 200;
    }
  }
  return false;
}

void StatusLed::setPattern(LedPattern p, Timestamp now, int code) {
  if (p == pattern_ && code == code_) return;
  pattern_ = p;
  code_ = code;
  start_ = now;
}

Status StatusLed::update(Timestamp now) {
  const int level = ledLevel(pattern_, code_, now - start_) ? 1 : 0;
  if (level == written_) return {};
  if (Status s = out_.set(level != 0); !s) {
    written_ = -1;
    return s;
  }
  written_ = level;
  return {};
}

}  // namespace facelight::drivers
