#pragma once
// Attitude and heading reference: orientation q_world_device (world ENU, device frame as sensors.hpp) from gyro,
// accelerometer and magnetometer. Pure: a caller-owned state struct, settings with units, one update per sample,
// no allocation, no clock (time comes from the sample stamps).
//
// The filter is the complementary filter on SO(3) of Mahony, Hamel & Pflimlin, "Nonlinear complementary filters
// on the special orthogonal group", IEEE TAC 53(5), 2008, eq. (32)-(34) (explicit complementary filter with bias
// estimation: ω' = ω − b̂ + k_P·e, d b̂/dt = −k_I·e, e = Σ v_i × v̂_i), with the refinements of Madgwick's revised
// AHRS as implemented by xioTechnologies/Fusion (Madgwick PhD thesis 2014, ch. 7):
//   * the magnetometer enters only through the horizontal "east" direction east = m × ĝ built with the *estimated*
//     gravity ĝ, so a bad magnetometer can tilt nothing, it only turns heading;
//   * feedback terms are normalised when the error exceeds 90° (so an upside-down start converges);
//   * a start-up gain ramp (startupGain → gain over startupPeriod) with rejection off while it runs;
//   * rejection of accelerations that are not gravity (angle and magnitude tests) and of magnetic disturbances
//     (angle, field strength and dip tests), each with a recovery trigger: a counter that rises by dt while the
//     error exceeds the threshold and falls by 9·dt while it does not; reaching recoveryTriggerPeriod forces the
//     feedback back on until the counter drains (Fusion's acceleration/magnetic recovery).
// Integration uses the exact exponential map q ← q ⊗ exp(½ ω' dt) followed by normalisation, so no Euler angles
// appear anywhere (pitch ±90° is an ordinary attitude) and the norm stays 1 to rounding.
#include <cstdint>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/core/sensors.hpp"

namespace facelight::motion {

struct AhrsSettings {
  double gain = 0.5;                        ///< k_P, rad/s per unit of cross-product error
  double biasGain = 0.01;                   ///< k_I, 1/s² (integral gyro-bias estimation; 0 disables)
  double maxBias_radps = degToRad(10);      ///< anti-windup clamp per axis
  double gyroRange_radps = degToRad(2000);  ///< saturation is declared at 98 % of this
  bool useMagnetometer = true;
  double declination_rad = 0;                 ///< magnetic declination, east positive: true = magnetic + D
  double accelRejection_rad = degToRad(10);   ///< 0 disables acceleration rejection
  double accelMagnitudeTolerance = 0.15;      ///< reject when | |a|/g − 1 | exceeds this
  double magRejection_rad = degToRad(10);     ///< 0 disables magnetic rejection
  double magFieldTolerance = 0.2;             ///< reject when | |m|/|m_ref| − 1 | exceeds this
  double magDipTolerance_rad = degToRad(10);  ///< reject when the dip angle moves this far from the reference
  double magReferenceTimeConstant_s = 20;     ///< how fast the field-strength/dip reference follows accepted samples
  double recoveryTriggerPeriod_s = 5;         ///< acceleration recovery (Fusion's default)
  double magRecoveryTriggerPeriod_s = 20;     ///< magnetic recovery: longer than a magnet passing by (measured in
                                              ///< facelight-imueval: at 5 s a 6 s pass is adopted as the new field)
  double startupPeriod_s = 3;
  double startupGain = 10;
  double maxSampleInterval_s = 0.1;  ///< a longer gap is a missing-sample fault: the filter restarts
  /// At rest: |ω − b̂| below restThreshold AND the (low-passed, τ = 0.2 s) gravity and field directions within
  /// restTiltTolerance / restFieldTolerance of where they were when the rest began, for restTime_s. The
  /// direction tests keep a slow real rotation (a 1°/s sway) from being learned as bias.
  double restThreshold_radps = degToRad(2);
  double restTiltTolerance_rad = degToRad(0.3);
  double restFieldTolerance_rad = degToRad(0.75);
  double restTime_s = 2.0;
  double restBiasTimeConstant_s = 5.0;  ///< at rest, b̂ follows ω with this time constant (0 disables)
};

[[nodiscard]] Status validate(const AhrsSettings& s);

struct AhrsDiagnostics {
  bool initialising = true;    ///< start-up ramp running
  bool accelRejected = false;  ///< this update ignored the accelerometer
  bool magRejected = false;    ///< this update ignored the magnetometer
  bool accelRecovering = false;
  bool magRecovering = false;
  bool atRest = false;
  double accelError_rad = 0;  ///< angle between measured and estimated gravity
  double magError_rad = 0;    ///< angle between measured and estimated magnetic east
  std::uint64_t updates = 0;
  std::uint64_t rejectedIntervals = 0;  ///< zero/negative intervals (sample refused)
  std::uint64_t gaps = 0;               ///< intervals > maxSampleInterval (filter restarted)
  std::uint64_t invalidSamples = 0;     ///< NaN/Inf or missing gyro
  std::uint64_t accelRejections = 0;
  std::uint64_t magRejections = 0;
  std::uint64_t accelRecoveries = 0;
  std::uint64_t magRecoveries = 0;
  std::uint64_t gyroSaturations = 0;
};

struct AhrsState {
  Quat q_world_device = Quat::Identity();
  Vec3 gyroBias_radps{0, 0, 0};
  Vec3 omega_radps{0, 0, 0};  ///< last bias-corrected rate (for extrapolation)
  Timestamp lastStamp{};
  bool hasStamp = false;
  bool aligned = false;  ///< orientation initialised from gravity (and field)
  double rampElapsed_s = 0;
  double accelTrigger_s = 0;
  double magTrigger_s = 0;
  double restElapsed_s = 0;
  Vec3 restAccel{0, 0, 0};  ///< low-passed accelerometer / field, and their values when the rest began
  Vec3 restMag{0, 0, 0};
  Vec3 restAccelRef{0, 0, 0};
  Vec3 restMagRef{0, 0, 0};
  double magRefNorm_uT = 0;  ///< 0: not yet known
  double magRefDip_rad = 0;
  AhrsDiagnostics diag;
};

/// One filter step. Errors leave the orientation unchanged and say why:
///  * a sample without gyro, or with NaN/Inf values;
///  * a stamp not after the previous one (zero or negative interval);
///  * a gap longer than maxSampleInterval_s — here the filter also restarts (re-aligns from this sample's
///    gravity and field and ramps its gain again), because integrating across the gap would be a guess.
[[nodiscard]] Status update(AhrsState& state, const AhrsSettings& settings, const ImuSample& sample);

/// Back to the power-on state (keeps the learned gyro bias when keepBias).
void restart(AhrsState& state, bool keepBias = true);

/// Orientation from one accelerometer (+ optional magnetometer) reading: world up from a, east from m × a
/// (TRIAD). Without a usable field the heading is chosen so the device's x axis points as far east as possible.
[[nodiscard]] Result<Quat> alignFromGravityAndField(const Vec3& accel, const Vec3* mag, double declination_rad);

// ---- heading, tilt and error metrics (no Euler angles) ----------------------------------------------------
/// Azimuth (radians clockwise from true north, [0, 2π)) of a device axis, e.g. −z, the back camera's view.
/// Fails when the axis is within 1e-6 rad of vertical (heading undefined).
[[nodiscard]] Result<double> headingOfAxis(const Quat& q_world_device, const Vec3& axis_device);
/// Tilt-compensated compass heading of `axis_device` straight from one accel + mag reading (cross-product form,
/// Fusion's FusionCompassCalculateHeading transposed to ENU): no pitch singularity; fails when a ∥ m or the
/// axis is vertical.
[[nodiscard]] Result<double> compassHeading(const Vec3& accel, const Vec3& mag, const Vec3& axis_device,
                                            double declination_rad);
/// Tilt error: angle between the estimated and true up directions seen from the device.
[[nodiscard]] double tiltError(const Quat& estimate, const Quat& truth);
/// Heading error: the twist about world up of estimate ⊗ truth⁻¹, in (−π, π].
[[nodiscard]] double headingError(const Quat& estimate, const Quat& truth);
/// Rotation exp(½ ω dt) as a unit quaternion (exact for constant ω over dt).
[[nodiscard]] Quat quatExp(const Vec3& omega_radps, double dt_s);

}  // namespace facelight::motion
