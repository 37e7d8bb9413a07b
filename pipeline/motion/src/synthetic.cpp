#include "facelight/motion/synthetic.hpp"

#include <cmath>

namespace facelight::motion {

namespace {

/// 0 before t0, 1 after t1, a half-cosine between (C¹).
double ramp(double t, double t0, double t1) {
  if (t <= t0) return 0;
  if (t >= t1) return 1;
  return 0.5 - 0.5 * std::cos(kPi * (t - t0) / (t1 - t0));
}
/// A smooth bump: 0 outside [t0, t1], 1 at the middle.
double bump(double t, double t0, double t1) {
  if (t <= t0 || t >= t1) return 0;
  return 0.5 - 0.5 * std::cos(2 * kPi * (t - t0) / (t1 - t0));
}

Quat axisAngle(const Vec3& axis, double angle) { return Quat(Eigen::AngleAxisd(angle, axis)); }

}  // namespace

Vec3 earthField_uT(double b, double inc, double dec) {
  return b * Vec3(std::cos(inc) * std::sin(dec), std::cos(inc) * std::cos(dec), -std::sin(inc));
}

const char* FieldWalkTrajectory::segment(double t) {
  if (t < 8) return "still";
  if (t < 38) return "slow-pan";
  if (t < 52) return "fast-turns";
  if (t < 82) return "walk";
  if (t < 100) return "magnet";
  if (t < 112) return "pitch-90";
  return "still-end";
}

Timestamp FieldWalkTrajectory::end() const {
  return Timestamp{std::chrono::nanoseconds(static_cast<std::int64_t>(o_.duration_s * 1e9))};
}

Quat FieldWalkTrajectory::orientation(double t) const {
  const double deg = kPi / 180.0;
  // Heading (about world up, positive = turning left, i.e. counter-clockwise seen from above).
  double yaw = 0;
  yaw += -90 * deg * ramp(t, 8, 20) + 120 * deg * ramp(t, 22, 36);  // slow pans (clockwise to 90°, back to −30°)
  const double turnStarts[] = {38, 40, 42.5, 45, 47.5, 50};
  const double turnSizes[] = {-150, 150, -180, 120, 180, -120};
  for (int i = 0; i < 6; ++i) yaw += turnSizes[i] * deg * ramp(t, turnStarts[i], turnStarts[i] + 0.8);
  yaw += 20 * deg * std::sin(2 * kPi * (t - 52) / 30) * (t > 52 && t < 82 ? 1 : 0);  // walk wander
  yaw += -25 * deg * ramp(t, 84, 96);                                                // slow pan past the magnet
  // Pitch (about device x: positive tips the top of the screen away, back camera upward).
  double pitch = 5 * deg * std::sin(2 * kPi * t / 20) * ramp(t, 8, 10) * (1 - ramp(t, 36, 38));
  const double tiltStarts[] = {39, 41.2, 43.6, 46.2, 48.6};
  const double tilts[] = {40, -70, 60, -40, 10};
  for (int i = 0; i < 5; ++i) pitch += tilts[i] * deg * ramp(t, tiltStarts[i], tiltStarts[i] + 0.7);
  pitch -= 0 * ramp(t, 51, 52);  // tilts above sum to 0
  const double walk = (t > 52 && t < 82) ? ramp(t, 52, 54) * (1 - ramp(t, 80, 82)) : 0;
  pitch += 4 * deg * std::sin(2 * kPi * 2 * t) * walk;
  pitch += -90 * deg * ramp(t, 100, 104) + 170 * deg * ramp(t, 105, 109) - 80 * deg * ramp(t, 109.5, 111.5);
  // Roll about device z (the screen normal).
  double roll = 3 * deg * std::sin(2 * kPi * t) * walk;
  roll += 30 * deg * bump(t, 39, 45) - 25 * deg * bump(t, 45, 51);

  // Held upright facing north: device x → east, y → up, z → south.
  Mat3 hold;
  hold.col(0) = Vec3(1, 0, 0);
  hold.col(1) = Vec3(0, 0, 1);
  hold.col(2) = Vec3(0, -1, 0);
  const Quat q0(hold);
  return (axisAngle(Vec3::UnitZ(), yaw) * q0 * axisAngle(Vec3::UnitX(), pitch) * axisAngle(Vec3::UnitZ(), roll))
      .normalized();
}

MotionState FieldWalkTrajectory::at(Timestamp ts) const {
  const double t = ts.seconds();
  MotionState m;
  m.q_world_device = orientation(t);
  // ω_device = 2 Im(q* ⊗ q̇), q̇ by central difference on the same hemisphere.
  const double h = 1e-5;
  Quat qp = orientation(t + h);
  Quat qm = orientation(t - h);
  if (qp.dot(m.q_world_device) < 0) qp.coeffs() *= -1;
  if (qm.dot(m.q_world_device) < 0) qm.coeffs() *= -1;
  Quat qdot;
  qdot.coeffs() = (qp.coeffs() - qm.coeffs()) / (2 * h);
  const Quat w = m.q_world_device.conjugate() * qdot;
  m.omega_device_radps = 2.0 * w.vec();

  // Walk: bounce and sway in the world frame.
  if (t > 52 && t < 82) {
    const double env = ramp(t, 52, 54) * (1 - ramp(t, 80, 82));
    const double a = o_.walkAccel_mps2 * env;
    const Vec3 fwd = m.q_world_device * Vec3(0, 0, -1);
    Vec3 fwdH(fwd.x(), fwd.y(), 0);
    if (fwdH.norm() > 1e-9) fwdH.normalize();
    const Vec3 side = fwdH.cross(Vec3::UnitZ());
    m.accel_world_mps2 = Vec3(0, 0, a * std::sin(2 * kPi * 2 * t)) + 0.4 * a * std::sin(2 * kPi * t) * side +
                         0.3 * a * std::sin(2 * kPi * 2 * t + 0.7) * fwdH;
  }
  m.mag_world_uT = earthField_uT(o_.fieldStrength_uT, o_.inclination_rad, o_.declination_rad);
  if (o_.magnetPeak_uT > 0) {
    // A magnet passing east of the unit: mostly horizontal field, sweeping direction as it passes.
    const double b = bump(t, 86, 92);
    const double phase = kPi * ramp(t, 86, 92);
    m.mag_world_uT += o_.magnetPeak_uT * b * Vec3(std::cos(phase), 0.3, std::sin(phase) * 0.5).normalized();
  }
  return m;
}

double hashedGaussian(std::uint64_t seed, std::int64_t t_ns, int channel) {
  auto mix = [](std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  };
  const std::uint64_t k = mix(seed ^ mix(static_cast<std::uint64_t>(t_ns) ^ mix(static_cast<std::uint64_t>(channel))));
  const std::uint64_t k2 = mix(k);
  const double u1 = (static_cast<double>(k >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = static_cast<double>(k2 >> 11) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * kPi * u2);
}

SensorTruth SyntheticSensorScene::at(Timestamp t) const {
  const MotionState m = trajectory_.at(t);
  const Quat qInv = m.q_world_device.conjugate();
  const std::int64_t ns = t.sinceEpoch.count();
  auto noise = [&](int ch, double sigma) -> Vec3 {
    return Vec3(hashedGaussian(e_.seed, ns, ch), hashedGaussian(e_.seed, ns, ch + 1),
                hashedGaussian(e_.seed, ns, ch + 2)) *
           sigma;
  };
  SensorTruth s;
  s.specificForce_device_mps2 =
      qInv * (m.accel_world_mps2 + Vec3(0, 0, kStandardGravity_mps2)) + noise(0, e_.accelNoise_mps2);
  s.omega_device_radps = m.omega_device_radps + e_.gyroBias_radps + noise(3, e_.gyroNoise_radps);
  s.mag_device_uT = e_.softIron * (qInv * m.mag_world_uT) + e_.hardIron_uT + noise(6, e_.magNoise_uT);
  s.temperature_C = e_.temperature_C;
  return s;
}

ImuSample sampleFromTruth(const SensorTruth& truth, Timestamp t, double accelRange, double gyroRange, bool withMag) {
  ImuSample s;
  s.stamp = t;
  s.hasAccel = s.hasGyro = true;
  s.hasMag = withMag;
  s.accel_mps2 = truth.specificForce_device_mps2.cwiseMax(-accelRange).cwiseMin(accelRange);
  s.gyro_radps = truth.omega_device_radps.cwiseMax(-gyroRange).cwiseMin(gyroRange);
  s.accelSaturated = truth.specificForce_device_mps2.cwiseAbs().maxCoeff() >= accelRange;
  s.gyroSaturated = truth.omega_device_radps.cwiseAbs().maxCoeff() >= gyroRange;
  s.mag_uT = truth.mag_device_uT;
  s.temperature_C = truth.temperature_C;
  return s;
}

}  // namespace facelight::motion
