#pragma once
// Synthetic motion with known ground truth, and a sensor error model, for tests, the chip simulators and the
// orientation evaluation (firmware/imueval). Pure and deterministic: every value is a function of t (and a seed).
#include <cstdint>

#include "facelight/core/motion_truth.hpp"
#include "facelight/core/sensors.hpp"

namespace facelight::motion {

/// The Earth's field from strength, inclination (dip, positive down) and declination (east positive).
[[nodiscard]] Vec3 earthField_uT(double strength_uT, double inclination_rad, double declination_rad);

/// The field-walk scenario, 120 s: the unit held upright (screen to the user, back camera north), then
///   [0, 8)    still
///   [8, 38)   slow pans: 0 → 90° → −30° heading at ≤ 10°/s with a gentle tilt
///   [38, 52)  fast turns: ±120–180° turns in 0.8 s (≈ 350°/s peak) with ±40° tilts
///   [52, 82)  a walk: 2 Hz vertical bounce ±2 m/s², 1 Hz sway ±0.8 m/s², ±4° bob, slow heading wander
///   [82, 100) a magnet waved past (peak ~150 µT, 86–92 s) while panning slowly
///   [100,112) pitch through −90° (back camera at the ground) and up to +80°
///   [112,120) still
/// Angular rate is the exact derivative of the orientation (central difference, h = 10 µs: error ~1e-7 rad/s).
struct FieldWalkOptions {
  double fieldStrength_uT = 48;
  double inclination_rad = degToRad(60);
  double declination_rad = degToRad(4);
  double magnetPeak_uT = 150;  ///< 0: no magnetic disturbance
  double walkAccel_mps2 = 2.0;
  double duration_s = 120;
};

class FieldWalkTrajectory final : public MotionTrajectory {
 public:
  explicit FieldWalkTrajectory(FieldWalkOptions options = {}) : o_(options) {}
  [[nodiscard]] MotionState at(Timestamp t) const override;
  [[nodiscard]] Timestamp begin() const override { return Timestamp{}; }
  [[nodiscard]] Timestamp end() const override;
  [[nodiscard]] Quat orientation(double t_s) const;
  /// Name of the segment at t ("still", "slow-pan", "fast-turns", "walk", "magnet", "pitch-90", "still-end").
  [[nodiscard]] static const char* segment(double t_s);
  [[nodiscard]] const FieldWalkOptions& options() const { return o_; }

 private:
  FieldWalkOptions o_;
};

/// Sensor errors applied to a trajectory: constant gyro bias, white noise (per-sample σ, from a counter-based
/// hash of (seed, t, channel) so order does not matter), hard and soft iron.
struct SensorErrorModel {
  Vec3 gyroBias_radps{degToRad(0.4), degToRad(-0.3), degToRad(0.2)};
  double gyroNoise_radps = degToRad(0.1);
  double accelNoise_mps2 = 0.02;
  double magNoise_uT = 0.3;
  Vec3 hardIron_uT{0, 0, 0};
  Mat3 softIron = Mat3::Identity();  ///< m_raw = softIron · m_true + hardIron
  double temperature_C = 30;
  std::uint64_t seed = 1;
};

class SyntheticSensorScene final : public SensorScene {
 public:
  /// Borrows the trajectory.
  SyntheticSensorScene(const MotionTrajectory& trajectory, SensorErrorModel errors)
      : trajectory_(trajectory), e_(errors) {}
  [[nodiscard]] SensorTruth at(Timestamp t) const override;

 private:
  const MotionTrajectory& trajectory_;
  SensorErrorModel e_;
};

/// Standard normal deviate from (seed, t, channel): a splitmix64 hash and Box–Muller.
[[nodiscard]] double hashedGaussian(std::uint64_t seed, std::int64_t t_ns, int channel);

/// An ImuSample as a chip with the given full-scale ranges would report it (clipped, saturation flagged),
/// without quantisation — the fast path of the evaluation; the chip simulators give the register-exact one.
[[nodiscard]] ImuSample sampleFromTruth(const SensorTruth& truth, Timestamp t, double accelRange_mps2,
                                        double gyroRange_radps, bool withMag);

}  // namespace facelight::motion
