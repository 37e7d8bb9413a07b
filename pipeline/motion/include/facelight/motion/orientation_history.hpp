#pragma once
// Orientation at any timestamp: a fixed-capacity ring of filter outputs, interpolated by slerp (Shoemake 1985,
// "Animating rotation with quaternion curves", SIGGRAPH, eq. for slerp) between the two samples around t, and
// extrapolated a bounded distance past the newest sample with its angular rate (q ⊗ exp(½ ω Δt)).
// Pure; no allocation after construction. Thread safety: one writer; readers need external locking.
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::motion {

class OrientationHistory {
 public:
  explicit OrientationHistory(std::size_t capacity = 1024);
  /// Stamps must increase; a non-increasing stamp is refused.
  [[nodiscard]] Status push(Timestamp t, const Quat& q_world_device, const Vec3& omega_device_radps);
  /// Orientation at t: slerp inside the history, rate extrapolation up to maxExtrapolation past the newest,
  /// an error before the oldest entry or further in the future.
  [[nodiscard]] Result<Quat> at(Timestamp t, Duration maxExtrapolation = std::chrono::milliseconds(50)) const;
  [[nodiscard]] std::size_t size() const { return size_; }
  void clear() { size_ = head_ = 0; }

 private:
  struct Entry {
    Timestamp t;
    Quat q;
    Vec3 omega;
  };
  [[nodiscard]] const Entry& get(std::size_t i) const { return ring_[(head_ + i) % ring_.size()]; }
  std::vector<Entry> ring_;
  std::size_t head_ = 0;  ///< index of the oldest entry
  std::size_t size_ = 0;
};

}  // namespace facelight::motion
