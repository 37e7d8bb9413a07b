#pragma once
// Ground truth for motion: what a device really did and what ideal-plus-modelled sensors on it read. Shared by
// the chip simulators (drivers/imu), the synthetic trajectories (pipeline/motion) and the orientation evaluation.
// Frames: world is ENU (conventions.hpp); device frame as in sensors.hpp. q_world_device maps device vectors
// into world (v_world = q_world_device * v_device).
#include "facelight/core/conventions.hpp"

namespace facelight {

inline constexpr double kStandardGravity_mps2 = 9.80665;

struct MotionState {
  Quat q_world_device = Quat::Identity();
  Vec3 omega_device_radps{0, 0, 0};  ///< body angular rate, device frame
  Vec3 accel_world_mps2{0, 0, 0};    ///< linear acceleration (gravity excluded), world frame
  Vec3 mag_world_uT{0, 0, 0};        ///< flux density at the device (Earth + disturbances), world frame
};

/// A trajectory with known orientation. Pure: at(t) depends only on t.
class MotionTrajectory {
 public:
  virtual ~MotionTrajectory() = default;
  [[nodiscard]] virtual MotionState at(Timestamp t) const = 0;
  [[nodiscard]] virtual Timestamp begin() const = 0;
  [[nodiscard]] virtual Timestamp end() const = 0;
};

/// What the sensors physically see, in the device frame, including the modelled sensor errors (bias, noise,
/// hard/soft iron) but before quantisation and range limits, which the chip (or chip simulator) applies.
struct SensorTruth {
  Vec3 specificForce_device_mps2{0, 0, 0};
  Vec3 omega_device_radps{0, 0, 0};
  Vec3 mag_device_uT{0, 0, 0};
  double temperature_C = 25;
};

/// Pure: at(t) depends only on t (noise is a function of t and a seed), so any sampling order is reproducible.
class SensorScene {
 public:
  virtual ~SensorScene() = default;
  [[nodiscard]] virtual SensorTruth at(Timestamp t) const = 0;
};

}  // namespace facelight
