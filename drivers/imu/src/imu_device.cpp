#include "facelight/drivers/imu_device.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace facelight::drivers {

Status validateAxisMap(const AxisMap& m, const std::string& what) {
  for (int r = 0; r < 3; ++r) {
    int nonZero = 0;
    for (int c = 0; c < 3; ++c) {
      const double v = m(r, c);
      if (v == 1.0 || v == -1.0) {
        ++nonZero;
      } else if (v != 0.0) {
        return makeError(what + ": axis map entries must be -1, 0 or 1");
      }
    }
    if (nonZero != 1) return makeError(what + ": axis map row " + std::to_string(r) + " must have one non-zero");
  }
  if (std::abs(m.determinant() - 1.0) > 1e-12) {
    return makeError(what + ": axis map must be a rotation (det +1), not a reflection");
  }
  return {};
}

bool StuckDetector::update(const std::uint8_t* frame, std::size_t size) {
  size = std::min(size, sizeof(last_));
  if (size == lastSize_ && std::memcmp(frame, last_, size) == 0) {
    ++repeats_;
  } else {
    repeats_ = 1;
    std::memcpy(last_, frame, size);
    lastSize_ = size;
  }
  return limit_ > 0 && repeats_ >= limit_;
}

ImuRead LiveImuSource::next(Duration timeout) {
  const Timestamp deadline = clock_.now() + timeout;
  for (;;) {
    auto r = device_.poll();
    if (!r) {
      ++faults_;
      return ImuRead{ImuReadStatus::Fault, {}, r.error()};
    }
    if (r->has_value()) return ImuRead{ImuReadStatus::Sample, **r, {}};
    const Timestamp now = clock_.now();
    if (now >= deadline) return ImuRead{ImuReadStatus::Timeout, {}, {}};
    clock_.sleepFor(std::min(pollInterval_, deadline - now));
  }
}

}  // namespace facelight::drivers
