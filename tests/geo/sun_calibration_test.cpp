// The user's face pitch from the astronomical sun's elevation (geo::SunPitchCalibration): an oracle with a known pitch
// under random head orientations, with noise and outliers, and the stiff cases (one pair, a head whose ear-to-ear
// axis is vertical, a low sun, repeats, bad input, a pitch beyond the clamp).
#include "facelight/geo/sun_calibration.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "facelight/geo/frames.hpp"

namespace facelight::geo {
namespace {

Mat3 rx(double deg) { return Eigen::AngleAxisd(degToRad(deg), Vec3::UnitX()).toRotationMatrix(); }

Vec3 fromAzEl(double azDeg, double elDeg) {
  const double az = degToRad(azDeg), el = degToRad(elDeg);
  return {std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el)};
}

// A head facing `yaw` (from north) with its ear-to-ear axis tilted by `roll` from the horizontal and the face pitched
// by `pitch`: head frame x right, y down, z into the head (the camera's conventions).
Mat3 headInWorld(double yawDeg, double pitchDeg, double rollDeg) {
  // Head looking north, level: x → east, y → down, z → north.
  Mat3 level;
  level.col(0) = Vec3(1, 0, 0);
  level.col(1) = Vec3(0, 0, -1);
  level.col(2) = Vec3(0, 1, 0);
  const Mat3 yaw = Eigen::AngleAxisd(-degToRad(yawDeg), Vec3::UnitZ()).toRotationMatrix();
  return yaw * level * Eigen::AngleAxisd(degToRad(rollDeg), Vec3::UnitZ()).toRotationMatrix() * rx(pitchDeg);
}

struct Pair {
  Vec3 head;
  Mat3 R;
  Vec3 sun;
};

// The face light as an estimator biased by `biasDeg` of pitch reads it: the true head-frame sun turned by Rx(−bias),
// so that Rx(bias) is the correction.
Pair pairFor(double biasDeg, const Mat3& R, const Vec3& sun, double noiseDeg, std::mt19937& rng) {
  std::normal_distribution<double> n(0, degToRad(noiseDeg));
  Vec3 e = rx(-biasDeg) * (R.transpose() * sun);
  e = (Eigen::AngleAxisd(n(rng), Vec3::UnitX()) * Eigen::AngleAxisd(n(rng), Vec3::UnitY()) * e).normalized();
  return {e, R, sun};
}

TEST(SunPitchCalibration, RecoversAKnownPitchUnderMovingHeadsWithNoiseAndOutliers) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> yaw(0, 360), pitch(-20, 20), roll(-15, 15), az(0, 360), el(15, 70);
  for (double bias : {-8.0, 3.0, 11.0}) {
    SunPitchCalibration cal;
    int kept = 0;
    for (int i = 0; i < 120; ++i) {
      const Mat3 R = headInWorld(yaw(rng), pitch(rng), roll(rng));
      const Vec3 sun = fromAzEl(az(rng), el(rng));
      Pair p = pairFor(bias, R, sun, 1.5, rng);
      // Every tenth pair is another light 20° in elevation away: an outlier, not a repeat or refused.
      if (i % 10 == 9) p.head = (R.transpose() * fromAzEl(az(rng), std::min(85.0, el(rng) + 20))).normalized();
      if (cal.add(p.head, 0.8, false, p.R, p.sun) == SunPitchCalibration::Outcome::Kept) ++kept;
    }
    EXPECT_GT(kept, 100);
    EXPECT_NEAR(radToDeg(cal.pitch()), bias, 0.6) << "bias " << bias;
  }
}

TEST(SunPitchCalibration, OnePairIsShrunkTowardsNoCorrectionAndNeverOvershoots) {
  std::mt19937 rng(1);
  SunPitchCalibration cal;
  const Mat3 R = headInWorld(30, 0, 0);
  const Pair p = pairFor(6, R, fromAzEl(200, 40), 0, rng);
  ASSERT_EQ(cal.add(p.head, 1.0, false, p.R, p.sun), SunPitchCalibration::Outcome::Kept);
  // λ = 2 pairs of "none" against one pair of 6°, unit Jacobian: ≈ 6 / 3.
  EXPECT_GT(radToDeg(cal.pitch()), 1.0);
  EXPECT_LT(radToDeg(cal.pitch()), 3.0);
}

TEST(SunPitchCalibration, AVerticalEarToEarAxisSaysNothingAndStaysFinite) {
  std::mt19937 rng(2);
  SunPitchCalibration cal;
  // Roll 90°: the head's x axis is vertical; a pitch turns the light about it and leaves every elevation as it was.
  for (int i = 0; i < 20; ++i) {
    const Mat3 R = headInWorld(20.0 * i, 0, 90);
    const Pair p = pairFor(10, R, fromAzEl(40.0 * i, 45), 0, rng);
    (void)cal.add(p.head, 1.0, false, p.R, p.sun);
  }
  EXPECT_TRUE(std::isfinite(cal.pitch()));
  EXPECT_LT(std::abs(radToDeg(cal.pitch())), 0.5);
}

TEST(SunPitchCalibration, RefusesWhatIsNotTheSunLightingTheFace) {
  SunPitchCalibration cal;
  const Mat3 R = headInWorld(0, 0, 0);
  const Vec3 sun = fromAzEl(180, 40);
  const Vec3 e = R.transpose() * sun;
  using O = SunPitchCalibration::Outcome;
  EXPECT_EQ(cal.add(e, 1.0, false, R, fromAzEl(180, 2)), O::SunLow);
  EXPECT_EQ(cal.add(e, 1.0, false, R, fromAzEl(180, -10)), O::SunLow);  // night
  EXPECT_EQ(cal.add(e, 1.0, true, R, sun), O::Diffuse);
  EXPECT_EQ(cal.add(e, 0.1, false, R, sun), O::NoLight);
  EXPECT_EQ(cal.add(R.transpose() * fromAzEl(180, 80), 1.0, false, R, sun), O::TooFar);
  EXPECT_EQ(cal.add(Vec3(NAN, 0, 1), 1.0, false, R, sun), O::Invalid);
  EXPECT_EQ(cal.add(Vec3::Zero(), 1.0, false, R, sun), O::Invalid);
  EXPECT_EQ(cal.add(e, NAN, false, R, sun), O::Invalid);
  EXPECT_EQ(cal.add(e, 1.0, false, 2.0 * R, sun), O::Invalid);  // not a rotation
  EXPECT_EQ(cal.count(), 0U);
  EXPECT_EQ(cal.pitch(), 0.0);
  EXPECT_EQ(cal.add(e, 1.0, false, R, sun), O::Kept);
  EXPECT_EQ(cal.add(e, 1.0, false, R, sun), O::Repeat);  // a steady head under a steady sun: one pair
  EXPECT_EQ(cal.count(), 1U);
}

TEST(SunPitchCalibration, ClampsAPitchNoFaceIsHeldAtAndKeepsTheNewestPairs) {
  std::mt19937 rng(3);
  SunCalibrationSettings s;
  s.maxPairs = 25;
  SunPitchCalibration cal(s);
  for (int i = 0; i < 60; ++i) {
    const Mat3 R = headInWorld(6.0 * i, 0, 0);
    const Pair p = pairFor(28, R, fromAzEl(11.0 * i, 30), 0, rng);
    (void)cal.add(p.head, 1.0, false, p.R, p.sun);
  }
  EXPECT_EQ(cal.count(), 25U);
  EXPECT_NEAR(radToDeg(cal.pitch()), s.maxCorrection_deg, 1e-9);
  cal.clear();
  EXPECT_EQ(cal.count(), 0U);
  EXPECT_EQ(cal.pitch(), 0.0);
}

TEST(SunPitchCalibration, CorrectsTheWholeEstimateInTheCameraFrame) {
  std::mt19937 rng(4);
  SunPitchCalibration cal;
  const Quat R_cam_head(Eigen::AngleAxisd(degToRad(25), Vec3(0.2, 1, 0.1).normalized()));
  for (int i = 0; i < 40; ++i) {
    const Mat3 R_world_cam = headInWorld(9.0 * i, 5, 3);
    const Mat3 R_world_head = R_world_cam * R_cam_head.toRotationMatrix();
    const Pair p = pairFor(7, R_world_head, fromAzEl(360.0 - 9.0 * i, 50), 0, rng);
    (void)cal.add(p.head, 1.0, false, p.R, p.sun);
  }
  // The prior (λ = 2) shrinks a little: the head's x axis is tilted away from the horizontal, weakening each pair.
  ASSERT_NEAR(radToDeg(cal.pitch()), 7, 1.0);
  const double left = 7 - radToDeg(cal.pitch());
  // A light the estimator read through the biased face: the correction gives the true camera direction.
  const Vec3 trueHead = Vec3(0.3, -0.5, -0.8).normalized();
  LightEstimate est;
  est.valid = true;
  DirectionalLight l;
  l.direction = R_cam_head * (rx(-7) * trueHead);
  est.lights.push_back(l);
  est.ambient.channel[0] = {1.0, 0.4, -0.2, 0.3, 0, 0, 0, 0, 0};
  const LightEstimate c = cal.corrected(est, R_cam_head);
  EXPECT_LT((c.lights[0].direction - R_cam_head * (rx(-left) * trueHead)).norm(), 1e-9);
  EXPECT_LT(angleBetween(c.lights[0].direction, R_cam_head * trueHead),
            angleBetween(l.direction, R_cam_head * trueHead));
  EXPECT_DOUBLE_EQ(c.ambient.channel[0][0], 1.0);  // band 0 does not turn
  double band1 = 0, band1In = 0;
  for (int k = 1; k < 4; ++k) band1 += c.ambient.channel[0][k] * c.ambient.channel[0][k];
  for (int k = 1; k < 4; ++k) band1In += est.ambient.channel[0][k] * est.ambient.channel[0][k];
  EXPECT_NEAR(band1, band1In, 1e-12);  // a rotation keeps each band's energy
  EXPECT_GT(std::abs(c.ambient.channel[0][1] - est.ambient.channel[0][1]), 1e-3);
  // Without pairs the estimate is left as it is.
  EXPECT_EQ(SunPitchCalibration().corrected(est, R_cam_head).lights[0].direction, est.lights[0].direction);
}

}  // namespace
}  // namespace facelight::geo
