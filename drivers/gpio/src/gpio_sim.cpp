#include <algorithm>

#include "facelight/drivers/gpio.hpp"

namespace facelight::drivers {

void SimGpioInputs::injectBouncyPress(std::size_t index, Timestamp start, Duration held, int bounces,
                                      Duration bounceGap) {
  // Press (active low): falling, then bounces alternate; the final level is low. Release mirrors it.
  auto burst = [&](Timestamp t0, GpioEdge settle) {
    const GpioEdge other = settle == GpioEdge::Rising ? GpioEdge::Falling : GpioEdge::Rising;
    inject({t0, index, settle});
    for (int b = 0; b < bounces; ++b) {
      inject({t0 + bounceGap * (2 * b + 1), index, other});
      inject({t0 + bounceGap * (2 * b + 2), index, settle});
    }
  };
  burst(start, GpioEdge::Falling);
  burst(start + held, GpioEdge::Rising);
}

Result<std::vector<RawEdge>> SimGpioInputs::wait(Duration timeout) {
  if (!failure_.empty()) {
    std::string why = std::move(failure_);
    failure_.clear();
    return makeError("gpio: sim: " + why);
  }
  std::vector<RawEdge> out;
  if (pending_.empty() || pending_.front().stamp > clock_.now() + timeout) {
    clock_.advance(timeout);
    return out;
  }
  if (pending_.front().stamp > clock_.now()) clock_.set(pending_.front().stamp);
  while (!pending_.empty() && pending_.front().stamp <= clock_.now()) {
    const RawEdge e = pending_.front();
    pending_.pop_front();
    if (e.index < levels_.size()) levels_[e.index] = e.edge == GpioEdge::Rising;
    out.push_back(e);
  }
  return out;
}

Result<bool> SimGpioInputs::level(std::size_t index) {
  if (index >= levels_.size()) return makeError("gpio: sim: no input #" + std::to_string(index));
  return static_cast<bool>(levels_[index]);
}

}  // namespace facelight::drivers
