#include "facelight/motion/orientation_history.hpp"

#include <algorithm>
#include <string>

#include "facelight/motion/ahrs.hpp"

namespace facelight::motion {

OrientationHistory::OrientationHistory(std::size_t capacity) : ring_(std::max<std::size_t>(capacity, 2)) {}

Status OrientationHistory::push(Timestamp t, const Quat& q, const Vec3& omega) {
  if (size_ > 0 && !(t > get(size_ - 1).t)) {
    return makeError("orientation history: stamp " + std::to_string(t.sinceEpoch.count()) +
                     " ns is not after the newest entry");
  }
  const double n = q.norm();
  if (!(std::abs(n - 1.0) < 1e-6))
    return makeError("orientation history: quaternion is not unit (|q| = " + std::to_string(n) + ")");
  const Entry e{t, q.normalized(), omega};
  if (size_ < ring_.size()) {
    ring_[(head_ + size_) % ring_.size()] = e;
    ++size_;
  } else {
    ring_[head_] = e;
    head_ = (head_ + 1) % ring_.size();
  }
  return {};
}

Result<Quat> OrientationHistory::at(Timestamp t, Duration maxExtrapolation) const {
  if (size_ == 0) return makeError("orientation history: empty");
  const Entry& oldest = get(0);
  const Entry& newest = get(size_ - 1);
  if (t < oldest.t) {
    return makeError("orientation history: t is " + std::to_string((oldest.t - t).count() / 1000) +
                     " us before the oldest entry");
  }
  if (t >= newest.t) {
    const Duration ahead = t - newest.t;
    if (ahead > maxExtrapolation) {
      return makeError("orientation history: t is " + std::to_string(ahead.count() / 1000) +
                       " us past the newest entry (limit " + std::to_string(maxExtrapolation.count() / 1000) + " us)");
    }
    return Quat((newest.q * quatExp(newest.omega, std::chrono::duration<double>(ahead).count())).normalized());
  }
  // Binary search for the first entry after t.
  std::size_t lo = 0;
  std::size_t hi = size_ - 1;  // get(hi).t > t, get(lo).t <= t
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (get(mid).t <= t) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const Entry& a = get(lo);
  const Entry& b = get(hi);
  const double u = std::chrono::duration<double>(t - a.t).count() / std::chrono::duration<double>(b.t - a.t).count();
  return Quat(a.q.slerp(u, b.q).normalized());  // Eigen's slerp takes the shorter arc (q and −q alike)
}

}  // namespace facelight::motion
