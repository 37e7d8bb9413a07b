// AHRS numerics: convergence, pitch ±90°, long-run norm, saturation, disturbances, bad intervals, and the
// field-walk trajectory against its ground truth.
#include "facelight/motion/ahrs.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "facelight/motion/synthetic.hpp"

namespace facelight::motion {
namespace {

constexpr double kDeg = kPi / 180.0;

ImuSample at(double t_s, const Vec3& a, const Vec3& w, const Vec3* m) {
  ImuSample s;
  s.stamp = Timestamp{std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(t_s * 1e9)))};
  s.accel_mps2 = a;
  s.gyro_radps = w;
  s.hasAccel = s.hasGyro = true;
  if (m) {
    s.mag_uT = *m;
    s.hasMag = true;
  }
  return s;
}

/// Static device in orientation q, sensors ideal.
ImuSample staticSample(double t, const Quat& q, const Vec3& fieldWorld, bool withMag = true) {
  const Vec3 a = q.conjugate() * Vec3(0, 0, kStandardGravity_mps2);
  const Vec3 m = q.conjugate() * fieldWorld;
  return at(t, a, Vec3::Zero(), withMag ? &m : nullptr);
}

/// Rotation angle between two orientations, without acos's loss of precision near 0.
double quatDistance(const Quat& a, const Quat& b) {
  const Quat d = a.conjugate() * b;
  return 2 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

TEST(AhrsTest, QuatExpMatchesAngleAxis) {
  const Vec3 w(0.3, -1.2, 2.0);
  const double dt = 0.37;
  const Quat ref(Eigen::AngleAxisd(w.norm() * dt, w.normalized()));
  EXPECT_LT(quatDistance(quatExp(w, dt), ref), 1e-14);
  EXPECT_NEAR(quatDistance(quatExp(Vec3(1e-12, 0, 0), 1.0), Quat::Identity()), 1e-12, 1e-24);  // Taylor branch
}

TEST(AhrsTest, ConvergesFromArbitraryStartUnderConstantInput) {
  // imu_tools #17 vector (numerics.md §6.3): gyro 0, acc (0,0,9.81), mag (−0.420, 0.302, 0.835) must converge.
  AhrsSettings s;
  s.declination_rad = 0;
  AhrsState st;
  st.aligned = true;  // force the ramp-and-feedback path from a wrong start, not the TRIAD shortcut
  st.q_world_device = Quat(Eigen::AngleAxisd(170 * kDeg, Vec3(1, 1, 0).normalized()));
  const Vec3 mag(-0.420, 0.302, 0.835);
  for (int i = 0; i < 200 * 30; ++i)
    ASSERT_TRUE(update(st, s, at(i / 200.0, Vec3(0, 0, 9.81), Vec3::Zero(), &mag)).ok());
  // Truth: up = device z; magnetic east = m × up, normalised.
  const Vec3 up = st.q_world_device.conjugate() * Vec3::UnitZ();
  EXPECT_LT(angleBetween(up, Vec3::UnitZ()), 1e-6);
  const Vec3 east = st.q_world_device.conjugate() * Vec3::UnitX();
  EXPECT_LT(angleBetween(east, mag.cross(Vec3::UnitZ())), 1e-6);
  EXPECT_TRUE(std::isfinite(st.q_world_device.w()));
}

TEST(AhrsTest, AlignmentMatchesTruthAtPitchPlusMinus90AndUpsideDown) {
  const Vec3 field = earthField_uT(48, 60 * kDeg, 4 * kDeg);
  for (double pitchDeg : {90.0, -90.0, 89.999, 180.0, 0.0}) {
    for (double yawDeg : {0.0, 37.0, -150.0}) {
      const Quat truth = Quat(Eigen::AngleAxisd(yawDeg * kDeg, Vec3::UnitZ())) *
                         Quat(Eigen::AngleAxisd(pitchDeg * kDeg, Vec3::UnitX()));
      const ImuSample smp = staticSample(0, truth, field);
      auto q = alignFromGravityAndField(smp.accel_mps2, &smp.mag_uT, 4 * kDeg);
      ASSERT_TRUE(q.ok());
      EXPECT_LT(quatDistance(*q, truth), 1e-9) << "pitch " << pitchDeg << " yaw " << yawDeg;
    }
  }
}

TEST(AhrsTest, TracksRotationThroughPitch90WithoutSingularity) {
  // Pitch from 0 to 180° at 45°/s about world x: passes straight through ±90°.
  AhrsSettings s;
  s.declination_rad = 0;
  const Vec3 field = earthField_uT(50, 65 * kDeg, 0);
  AhrsState st;
  const double rate = 45 * kDeg;
  double worst = 0;
  for (int i = 0; i <= 400 * 6; ++i) {
    const double t = i / 400.0;
    const double angle = t < 2 ? 0 : std::min(rate * (t - 2), kPi);
    const double w = (t >= 2 && angle < kPi) ? rate : 0;
    const Quat truth(Eigen::AngleAxisd(angle, Vec3::UnitX()));
    ImuSample smp = staticSample(t, truth, field);
    smp.gyro_radps = Vec3(w, 0, 0);  // body x = world x here
    ASSERT_TRUE(update(st, s, smp).ok());
    if (t > 2) worst = std::max(worst, quatDistance(st.q_world_device, truth));
  }
  EXPECT_LT(worst, 0.5 * kDeg);
}

TEST(AhrsTest, TenMillionUpdatesKeepUnitNorm) {
  AhrsSettings s;
  s.useMagnetometer = false;
  s.accelRejection_rad = 0;
  AhrsState st;
  const Vec3 w(0.7, -0.4, 1.9);
  ImuSample smp = at(0, Vec3(0, 0, 9.80665), w, nullptr);
  smp.hasAccel = false;  // pure integration: the worst case for norm drift
  ASSERT_TRUE(update(st, s, smp).ok());
  double worst = 0;
  // 10^7 updates (1.5 s optimised). Unoptimised sanitizer builds run Eigen ~300x slower, so they check 2·10^5.
#if defined(__OPTIMIZE__)
  constexpr std::int64_t kUpdates = 10'000'000;
#else
  constexpr std::int64_t kUpdates = 200'000;
#endif
  for (std::int64_t i = 1; i <= kUpdates; ++i) {
    smp.stamp = Timestamp{std::chrono::microseconds(1000 * i)};
    if (!update(st, s, smp).ok()) FAIL() << "update " << i;
    if ((i & 0xffff) == 0) worst = std::max(worst, std::abs(st.q_world_device.norm() - 1.0));
  }
  worst = std::max(worst, std::abs(st.q_world_device.norm() - 1.0));
  EXPECT_LT(worst, 1e-14);
  // And the integrated attitude is the closed form exp(ω t) (10^4 s at 2.1 rad/s: ~3.4e3 turns).
  const double seconds = static_cast<double>(kUpdates) * 1e-3;
  const Quat ref(Eigen::AngleAxisd(std::fmod(w.norm() * seconds, 2 * kPi), w.normalized()));
  EXPECT_LT(quatDistance(st.q_world_device, ref), 1e-6);
}

TEST(AhrsTest, RejectsZeroNegativeAndMissingIntervals) {
  AhrsSettings s;
  AhrsState st;
  const Vec3 field = earthField_uT(48, 60 * kDeg, 0);
  ASSERT_TRUE(update(st, s, staticSample(1.0, Quat::Identity(), field)).ok());
  const Quat before = st.q_world_device;
  Status zero = update(st, s, staticSample(1.0, Quat::Identity(), field));
  EXPECT_FALSE(zero.ok());
  EXPECT_NE(zero.error().message.find("not positive"), std::string::npos);
  EXPECT_FALSE(update(st, s, staticSample(0.5, Quat::Identity(), field)).ok());
  EXPECT_EQ(st.diag.rejectedIntervals, 2u);
  EXPECT_EQ(st.q_world_device.coeffs(), before.coeffs());
  // A 2 s gap: refused, and the filter re-aligns and ramps again.
  Status gap = update(st, s, staticSample(3.0, Quat::Identity(), field));
  EXPECT_FALSE(gap.ok());
  EXPECT_NE(gap.error().message.find("gap"), std::string::npos);
  EXPECT_EQ(st.diag.gaps, 1u);
  EXPECT_TRUE(update(st, s, staticSample(3.01, Quat::Identity(), field)).ok());
  EXPECT_TRUE(st.diag.initialising);
  // NaN and missing gyro.
  ImuSample bad = staticSample(3.02, Quat::Identity(), field);
  bad.gyro_radps.x() = std::nan("");
  EXPECT_FALSE(update(st, s, bad).ok());
  bad = staticSample(3.03, Quat::Identity(), field);
  bad.hasGyro = false;
  EXPECT_FALSE(update(st, s, bad).ok());
  EXPECT_EQ(st.diag.invalidSamples, 2u);
}

TEST(AhrsTest, ZeroAccelerometerAndFieldAreSkippedWithoutNaN) {
  AhrsSettings s;
  AhrsState st;
  const Vec3 zero(0, 0, 0);
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(update(st, s, at(i * 0.01, zero, Vec3(0, 0, 0.1), &zero)).ok());
  EXPECT_TRUE(std::isfinite(st.q_world_device.norm()));
  EXPECT_NEAR(st.q_world_device.norm(), 1.0, 1e-15);
}

TEST(AhrsTest, SettingsAreValidated) {
  AhrsSettings s;
  EXPECT_TRUE(validate(s).ok());
  s.gain = -1;
  EXPECT_FALSE(validate(s).ok());
  s = AhrsSettings{};
  s.maxSampleInterval_s = 0;
  EXPECT_FALSE(validate(s).ok());
  s = AhrsSettings{};
  s.gyroRange_radps = std::nan("");
  EXPECT_FALSE(validate(s).ok());
}

TEST(AhrsTest, GyroSaturationRestartsTheRampAndRecoversAttitude) {
  // A 3000°/s spin clipped at 2000°/s: the integrated attitude is wrong, gravity/field must pull it back.
  AhrsSettings s;
  s.gyroRange_radps = 2000 * kDeg;
  s.declination_rad = 0;
  const Vec3 field = earthField_uT(48, 60 * kDeg, 0);
  AhrsState st;
  const double rate = 3000 * kDeg;
  const double spin = 0.2;  // s
  double angle = 0;
  for (int i = 0; i < 1000 * 8; ++i) {
    const double t = i / 1000.0;
    const bool spinning = t >= 3 && t < 3 + spin;
    if (spinning) angle += rate / 1000.0;
    const Quat truth(Eigen::AngleAxisd(angle, Vec3::UnitZ()));
    ImuSample smp = staticSample(t, truth, field);
    if (spinning) {
      smp.gyro_radps = Vec3(0, 0, s.gyroRange_radps);
      smp.gyroSaturated = true;
    }
    ASSERT_TRUE(update(st, s, smp).ok());
    if (i == 3200) {
      EXPECT_GT(std::abs(headingError(st.q_world_device, truth)), 50 * kDeg);
    }
  }
  EXPECT_GE(st.diag.gyroSaturations, 100u);
  const Quat truth(Eigen::AngleAxisd(angle, Vec3::UnitZ()));
  EXPECT_LT(std::abs(headingError(st.q_world_device, truth)), 1 * kDeg);
}

TEST(AhrsTest, MagnetWavedPastIsRejectedAndHeadingHolds) {
  AhrsSettings s;
  s.declination_rad = 0;
  const Vec3 field = earthField_uT(48, 60 * kDeg, 0);
  AhrsState st;
  AhrsSettings noReject = s;
  noReject.magRejection_rad = 0;
  noReject.magFieldTolerance = 1e9;
  noReject.magDipTolerance_rad = 1e9;
  AhrsState st2;
  const Quat truth = Quat(Eigen::AngleAxisd(30 * kDeg, Vec3::UnitZ()));
  double worst = 0, worstNoReject = 0;
  for (int i = 0; i < 200 * 20; ++i) {
    const double t = i / 200.0;
    Vec3 f = field;
    if (t > 10 && t < 13) f += 200.0 * std::sin(kPi * (t - 10) / 3) * Vec3(0.8, -0.5, 0.3).normalized();
    const ImuSample smp = staticSample(t, truth, f);
    ASSERT_TRUE(update(st, s, smp).ok());
    ASSERT_TRUE(update(st2, noReject, smp).ok());
    if (t > 10) {
      worst = std::max(worst, std::abs(headingError(st.q_world_device, truth)));
      worstNoReject = std::max(worstNoReject, std::abs(headingError(st2.q_world_device, truth)));
    }
  }
  EXPECT_GT(st.diag.magRejections, 300u);
  EXPECT_LT(worst, 0.5 * kDeg);
  EXPECT_GT(worstNoReject, 5 * kDeg);  // the oracle: without rejection the magnet does turn the heading
  EXPECT_LT(std::abs(headingError(st.q_world_device, truth)), 0.1 * kDeg);
  EXPECT_LT(tiltError(st.q_world_device, truth), 1e-3 * kDeg);  // magnetometer never tilts
}

TEST(AhrsTest, SustainedAccelerationIsRejectedThenRecoveryTriggers) {
  AhrsSettings s;
  s.useMagnetometer = false;
  AhrsState st;
  const Quat truth = Quat::Identity();
  // 10 s of a centripetal 3 m/s² sideways: |a| ≈ 10.3 (inside the magnitude tolerance) but 17° off gravity.
  // Rejected for the trigger period (5 s), then recovery adopts it; after it stops, the same happens back.
  for (int i = 0; i < 200 * 30; ++i) {
    const double t = i / 200.0;
    Vec3 a(0, 0, kStandardGravity_mps2);
    if (t > 5 && t < 15) a.x() += 3.0;
    ASSERT_TRUE(update(st, s, at(t, a, Vec3::Zero(), nullptr)).ok());
    if (t > 5.5 && t < 9.5) {
      ASSERT_TRUE(st.diag.accelRejected) << t;
    }
  }
  EXPECT_GE(st.diag.accelRecoveries, 2u);  // after ~5 s the filter accepts the new "gravity", and again after
  EXPECT_LT(tiltError(st.q_world_device, truth), 0.5 * kDeg);  // and returns once it is gone
}

TEST(AhrsTest, EstimatesGyroBias) {
  AhrsSettings s;
  s.declination_rad = 0;
  const Vec3 bias(0.8 * kDeg, -0.5 * kDeg, 0.3 * kDeg);
  const Vec3 field = earthField_uT(48, 60 * kDeg, 0);
  AhrsState st;
  for (int i = 0; i < 200 * 30; ++i) {
    ImuSample smp = staticSample(i / 200.0, Quat::Identity(), field);
    smp.gyro_radps = bias;
    ASSERT_TRUE(update(st, s, smp).ok());
  }
  EXPECT_LT((st.gyroBias_radps - bias).norm(), 0.01 * kDeg);
}

TEST(AhrsTest, HeadingAndErrorMetricsAgainstClosedForm) {
  // Device upright, back camera (−z) pointing at azimuth 30° (clockwise from north).
  Mat3 hold;
  hold.col(0) = Vec3(1, 0, 0);
  hold.col(1) = Vec3(0, 0, 1);
  hold.col(2) = Vec3(0, -1, 0);
  const Quat q = Quat(Eigen::AngleAxisd(-30 * kDeg, Vec3::UnitZ())) * Quat(hold);
  auto h = headingOfAxis(q, Vec3(0, 0, -1));
  ASSERT_TRUE(h.ok());
  EXPECT_NEAR(radToDeg(*h), 30.0, 1e-12);
  EXPECT_FALSE(headingOfAxis(Quat(hold), Vec3(0, 1, 0)).ok());  // y is vertical: undefined
  // Compass form with declination +4° agrees with the orientation form, also pitched 89.999°.
  const double dec = 4 * kDeg;
  for (double pitch : {0.0, 60.0, -89.0}) {
    const Quat qp = q * Quat(Eigen::AngleAxisd(pitch * kDeg, Vec3::UnitX()));
    const Vec3 fieldW = earthField_uT(48, 60 * kDeg, dec);
    const Vec3 a = qp.conjugate() * Vec3(0, 0, 9.8);
    const Vec3 m = qp.conjugate() * fieldW;
    auto c = compassHeading(a, m, Vec3(0, 0, -1), dec);
    auto ho = headingOfAxis(qp, Vec3(0, 0, -1));
    ASSERT_TRUE(c.ok() && ho.ok());
    EXPECT_NEAR(*c, *ho, 1e-9) << pitch;
  }
  EXPECT_FALSE(compassHeading(Vec3(0, 0, 1), Vec3(0, 0, -5), Vec3(0, 1, 0), 0).ok());  // a ∥ m
  // Error metrics: a pure heading offset has zero tilt error; a pure tilt has zero heading error.
  const Quat yaw5 = Quat(Eigen::AngleAxisd(5 * kDeg, Vec3::UnitZ())) * q;
  EXPECT_NEAR(headingError(yaw5, q), 5 * kDeg, 1e-12);
  EXPECT_NEAR(tiltError(yaw5, q), 0, 1e-12);
  const Quat tilt3 = Quat(Eigen::AngleAxisd(3 * kDeg, Vec3::UnitX())) * q;
  EXPECT_NEAR(tiltError(tilt3, q), 3 * kDeg, 1e-12);
  EXPECT_NEAR(headingError(tilt3, q), 0, 1e-12);
  // q and −q are the same rotation.
  Quat neg = yaw5;
  neg.coeffs() *= -1;
  EXPECT_NEAR(headingError(neg, q), 5 * kDeg, 1e-12);
}

TEST(AhrsTest, FieldWalkTrajectoryErrorBounds) {
  // The evaluation's scenario at 200 Hz with the default settings (see firmware/imueval for the full sweep).
  const FieldWalkTrajectory traj;
  const SyntheticSensorScene scene(traj, SensorErrorModel{});
  AhrsSettings s;
  s.declination_rad = traj.options().declination_rad;
  AhrsState st;
  double sumTilt2 = 0, sumHead2 = 0;
  int n = 0;
  for (int i = 0; i < 200 * 120; ++i) {
    const Timestamp t{std::chrono::microseconds(5000 * i)};
    const ImuSample smp = sampleFromTruth(scene.at(t), t, 16 * kStandardGravity_mps2, 2000 * kDeg, true);
    ASSERT_TRUE(update(st, s, smp).ok());
    if (t.seconds() < 10) continue;
    const Quat truth = traj.at(t).q_world_device;
    sumTilt2 += std::pow(tiltError(st.q_world_device, truth), 2);
    sumHead2 += std::pow(headingError(st.q_world_device, truth), 2);
    ++n;
  }
  EXPECT_LT(radToDeg(std::sqrt(sumTilt2 / n)), 2.0);
  EXPECT_LT(radToDeg(std::sqrt(sumHead2 / n)), 3.0);
}

TEST(SyntheticTest, AngularRateIsTheDerivativeOfOrientation) {
  // Integrate the trajectory's ω with small steps and compare with its orientation (independent path).
  const FieldWalkTrajectory traj;
  Quat q = traj.orientation(37.5);
  const double dt = 1e-4;
  for (int i = 0; i < 20000; ++i) {  // 37.5 .. 39.5 s, across the first fast turn
    const double t = 37.5 + i * dt;
    const Vec3 w0 = traj.at(Timestamp{std::chrono::nanoseconds(std::llround((t + dt / 2) * 1e9))}).omega_device_radps;
    q = (q * quatExp(w0, dt)).normalized();
  }
  EXPECT_LT(quatDistance(q, traj.orientation(39.5)), 1e-5);
}

}  // namespace
}  // namespace facelight::motion
