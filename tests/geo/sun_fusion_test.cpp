// Fusion of the face-derived sun with the astronomical sun: night, agreement, compass error, overcast, other
// lights, the vMF product in closed form, the zenith, non-finite input, and the running heading estimate.
#include "facelight/geo/sun_fusion.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace facelight::geo {
namespace {

SunPosition sunAt(double azimuthDeg, double elevationDeg) {
  SunPosition s;
  s.azimuth = degToRad(azimuthDeg);
  s.zenith = degToRad(90 - elevationDeg);
  s.zenithNoRefraction = s.zenith;
  s.directionEnu = enuFromAzimuthZenith(s.azimuth, s.zenith);
  s.aboveHorizon = elevationDeg > -0.26667;
  return s;
}

SunFusionInput faceAt(double azimuthDeg, double elevationDeg, double sigmaDeg, double confidence,
                      const SunPosition& astro) {
  SunFusionInput in;
  const Vec3 d = enuFromAzimuthZenith(degToRad(azimuthDeg), degToRad(90 - elevationDeg));
  in.faceSunWorld = UncertainDirection{d, isotropicTangentCovariance(d, degToRad(sigmaDeg))};
  in.faceConfidence = confidence;
  in.astronomical = astro;
  return in;
}

TEST(SunFusion, NightMeansNoSun) {
  const SunPosition astro = sunAt(200, -5);
  const SunFusionResult r = fuseSun(faceAt(200, 30, 2, 0.95, astro));
  EXPECT_EQ(r.verdict, SunVerdict::Night);
  EXPECT_FALSE(r.hasSunPrior);
  EXPECT_FALSE(r.headingObservable);
}

TEST(SunFusion, AgreementGivesFullHealthAndTheProductPrior) {
  const SunPosition astro = sunAt(135, 40);
  const SunFusionResult r = fuseSun(faceAt(135, 40, 2, 0.9, astro));
  EXPECT_EQ(r.verdict, SunVerdict::Agrees);
  EXPECT_NEAR(r.disagreement, 0, 1e-12);
  EXPECT_NEAR(r.health, 1, 1e-12);
  EXPECT_NEAR(r.headingOffset, 0, 1e-9);
  EXPECT_TRUE(r.headingObservable);
  const double kf = 0.9 / std::pow(degToRad(2), 2);
  const double ka = 1 / std::pow(degToRad(0.27), 2);
  EXPECT_NEAR(r.priorKappa, kf + ka, 1e-6 * (kf + ka));
  EXPECT_LT((r.priorDirection - astro.directionEnu).norm(), 1e-12);
}

TEST(SunFusion, VmfProductClosedForm) {
  // Face 1° above the sun (elevation only: no heading correction): the product mean lies on the great circle
  // between them at angle atan2(κf sin θ, κa + κf cos θ) from the astronomical sun.
  SunFusionSettings st;
  st.astronomicalSigma = degToRad(1.0);  // a broad astronomical prior makes the product visibly move
  const SunPosition astro = sunAt(90, 20);
  const SunFusionResult r = fuseSun(faceAt(90, 21, 1.0, 0.5, astro), st);
  ASSERT_EQ(r.verdict, SunVerdict::Agrees);
  const double theta = degToRad(1.0);
  const double kf = 0.5 / (theta * theta);
  const double ka = 1 / (theta * theta);
  const double expected = std::atan2(kf * std::sin(theta), ka + kf * std::cos(theta));
  EXPECT_NEAR(angleBetween(r.priorDirection, astro.directionEnu), expected, 1e-12);
  EXPECT_NEAR(r.priorKappa, std::hypot(ka + kf * std::cos(theta), kf * std::sin(theta)), 1e-6 * r.priorKappa);
  EXPECT_NEAR(r.elevationResidual, theta, 1e-12);
}

TEST(SunFusion, AzimuthOffsetEstimatesTheCompassError) {
  // The compass reads 10° off: the face sun appears at azimuth +10° from the astronomical one, same elevation.
  const double e = 30;
  const SunPosition astro = sunAt(170, e);
  SunFusionInput in = faceAt(180, e, 2, 0.9, astro);
  const SunFusionResult r = fuseSun(in);
  ASSERT_EQ(r.verdict, SunVerdict::Agrees);
  EXPECT_NEAR(radToDeg(r.headingOffset), 10.0, 1e-9);
  EXPECT_NEAR(r.elevationResidual, 0, 1e-12);
  // σ_az = sqrt(σf² + σa²) / cos e (the tangent-plane spread along the azimuth, divided by cos elevation).
  const double sAz = std::hypot(degToRad(2), degToRad(0.27)) / std::cos(degToRad(e));
  EXPECT_NEAR(r.headingOffsetSigma, sAz, 1e-9);
  // Removing the offset turns the face sun onto the astronomical sun.
  EXPECT_LT((headingCorrection(r.headingOffset) * in.faceSunWorld.direction - astro.directionEnu).norm(), 1e-12);
  EXPECT_NEAR(radToDeg(r.disagreement), 10.0 * std::cos(degToRad(e)), 0.05);  // small-angle on the sky
  // Once the heading is trusted the same 10° is a real disagreement: a confident light that is not the sun.
  SunFusionSettings trusted;
  trusted.headingTrusted = true;
  const SunFusionResult t = fuseSun(in, trusted);
  EXPECT_EQ(t.verdict, SunVerdict::OtherLight);
  EXPECT_GT(t.mahalanobis2, trusted.chi2TwoDof);
  EXPECT_LT(t.health, 0.01);
}

TEST(SunFusion, OvercastFromConfidenceFlagOrModestDisagreement) {
  const SunPosition astro = sunAt(200, 35);
  EXPECT_EQ(fuseSun(faceAt(200, 35, 2, 0.1, astro)).verdict, SunVerdict::Overcast);
  SunFusionInput flagged = faceAt(200, 35, 2, 0.9, astro);
  flagged.faceOvercast = true;
  EXPECT_EQ(fuseSun(flagged).verdict, SunVerdict::Overcast);
  SunFusionInput invalid = faceAt(200, 35, 2, 0.9, astro);
  invalid.faceValid = false;
  EXPECT_EQ(fuseSun(invalid).verdict, SunVerdict::Overcast);
  // 20° too high: with moderate confidence it is a diffuse sky, with high confidence a different light.
  const SunFusionResult modest = fuseSun(faceAt(200, 55, 3, 0.45, astro));
  EXPECT_EQ(modest.verdict, SunVerdict::Overcast);
  EXPECT_FALSE(modest.headingObservable);
  EXPECT_NEAR(radToDeg(modest.elevationResidual), 20, 1e-9);
  const SunFusionResult strong = fuseSun(faceAt(200, 55, 3, 0.9, astro));
  EXPECT_EQ(strong.verdict, SunVerdict::OtherLight);
  // In every non-agreeing case the prior is the astronomical sun alone.
  EXPECT_LT((strong.priorDirection - astro.directionEnu).norm(), 1e-12);
  EXPECT_TRUE(strong.hasSunPrior);
  // Within 2.5 σ of elevation it still agrees (the threshold is the 99 % χ²(1) quantile, 2.576 σ).
  EXPECT_EQ(fuseSun(faceAt(200, 35 + 2.4 * 2, 2, 0.9, astro)).verdict, SunVerdict::Agrees);
  EXPECT_NE(fuseSun(faceAt(200, 35 + 2.8 * 2, 2, 0.9, astro)).verdict, SunVerdict::Agrees);
}

TEST(SunFusion, SunAtTheZenithAndNonFiniteFace) {
  const SunPosition zenith = sunAt(0, 90);
  const SunFusionResult r = fuseSun(faceAt(40, 89, 2, 0.9, zenith));
  EXPECT_EQ(r.verdict, SunVerdict::Agrees);
  EXPECT_FALSE(r.headingObservable);
  EXPECT_TRUE(std::isfinite(r.mahalanobis2));
  EXPECT_TRUE(r.priorDirection.allFinite());
  SunFusionInput nan = faceAt(40, 30, 2, 0.9, sunAt(40, 30));
  nan.faceSunWorld.direction.x() = NAN;
  const SunFusionResult n = fuseSun(nan);
  EXPECT_EQ(n.verdict, SunVerdict::Overcast);
  EXPECT_TRUE(n.priorDirection.allFinite());
  // The face sun exactly opposite the astronomical one: no NaN from the log map.
  SunFusionInput opposite = faceAt(20, -30, 2, 0.9, sunAt(200, 30));
  const SunFusionResult o = fuseSun(opposite);
  EXPECT_NEAR(o.disagreement, kPi, 1e-9);
  EXPECT_TRUE(std::isfinite(o.mahalanobis2));
}

TEST(SunFusion, EndToEndCompassErrorAtTheReferenceSite) {
  // The SPA reference instant at Golden, CO. The user faces south-west, device upright. The face estimator sees
  // the true sun (expressed in the front camera through the TRUE orientation); the AHRS heading is 8° off.
  const SpaInput site = spaTestVector();
  Result<SunPosition> sun = solarPosition(site, SolarAlgorithm::Spa);
  ASSERT_TRUE(sun.ok());
  Iso3 front = Iso3::Identity();
  front.linear() = Vec3(-1, -1, 1).asDiagonal();
  Iso3 back = Iso3::Identity();
  back.linear() = Vec3(1, -1, -1).asDiagonal();
  // Upright facing azimuth 225°: back camera (−z_device) towards 225°, y_device up.
  const double facing = degToRad(225);
  Mat3 r;
  r.col(1) = Vec3(0, 0, 1);
  r.col(2) = -Vec3(std::sin(facing), std::cos(facing), 0);
  r.col(0) = r.col(1).cross(r.col(2));
  const Quat truth(r);
  const double compassError = degToRad(8);  // the AHRS believes the device is turned 8° further clockwise
  const Quat believed = Quat(Eigen::AngleAxisd(-compassError, Vec3::UnitZ())) * truth;
  Result<FrameChain> trueChain = FrameChain::create(front, back, DeviceOrientation{truth, Mat3::Zero()});
  Result<FrameChain> believedChain =
      FrameChain::create(front, back, DeviceOrientation{believed, orientationCovariance(degToRad(1), degToRad(5))});
  ASSERT_TRUE(trueChain.ok() && believedChain.ok());
  LightEstimate est;
  est.valid = true;
  DirectionalLight light;
  light.direction = trueChain->R_world_front().transpose() * sun->directionEnu;
  light.spread = degToRad(3);
  light.confidence = 0.85;
  est.lights = {light};
  Result<SunFusionResult> fused = fuseEstimateWithSite(est, *believedChain, site, SolarAlgorithm::Spa);
  ASSERT_TRUE(fused.ok()) << fused.error().message;
  EXPECT_EQ(fused->verdict, SunVerdict::Agrees) << fused->reason;
  // A device believed turned 8° clockwise shows the sun 8° further clockwise too.
  EXPECT_NEAR(radToDeg(fused->headingOffset), 8.0, 1e-6);
  // Correcting the believed orientation by the offset recovers the true one.
  const Quat corrected = headingCorrection(fused->headingOffset) * believed;
  EXPECT_NEAR(std::abs(corrected.dot(truth)), 1.0, 1e-12);
  // The fast algorithm gives the same answer to its accuracy, and at night the verdict is night.
  Result<SunFusionResult> fast = fuseEstimateWithSite(est, *believedChain, site, SolarAlgorithm::Fast);
  ASSERT_TRUE(fast.ok());
  EXPECT_NEAR(radToDeg(fast->headingOffset), 8.0, 0.02);
  SpaInput night = site;
  night.utc.hour = 5;  // 22:30 local
  Result<SunFusionResult> dark = fuseEstimateWithSite(est, *believedChain, night);
  ASSERT_TRUE(dark.ok());
  EXPECT_EQ(dark->verdict, SunVerdict::Night);
  // No lights in the estimate by day: overcast.
  est.lights.clear();
  Result<SunFusionResult> none = fuseEstimateWithSite(est, *believedChain, site);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->verdict, SunVerdict::Overcast);
  // Invalid site input is an error, not a verdict.
  SpaInput bad = site;
  bad.latitude_deg = 95;
  EXPECT_FALSE(fuseEstimateWithSite(est, *believedChain, bad).ok());
}

TEST(HeadingOffsetEstimator, CircularWeightedMeanWithForgetting) {
  HeadingOffsetEstimator est(1.0);
  EXPECT_FALSE(est.hasEstimate());
  // Across the ±180° wrap: 179° and −179° average to 180°, not 0°.
  est.update(degToRad(179), degToRad(2));
  est.update(degToRad(-179), degToRad(2));
  EXPECT_NEAR(std::abs(radToDeg(est.offset())), 180.0, 1e-9);
  EXPECT_NEAR(est.sigma(), degToRad(2) / std::sqrt(2.0), 1e-12);
  // Inverse-variance weighting: a 1° sample outweighs a 4° one 16:1.
  HeadingOffsetEstimator w(1.0);
  w.update(degToRad(10), degToRad(1));
  w.update(degToRad(0), degToRad(4));
  EXPECT_NEAR(radToDeg(w.offset()), radToDeg(std::atan2(16 * std::sin(degToRad(10)), 16 * std::cos(degToRad(10)) + 1)),
              1e-9);
  // Forgetting: after a compass change from +5° to −5°, the estimate follows.
  HeadingOffsetEstimator f(0.9);
  for (int i = 0; i < 100; ++i) f.update(degToRad(5), degToRad(3));
  for (int i = 0; i < 100; ++i) f.update(degToRad(-5), degToRad(3));
  EXPECT_NEAR(radToDeg(f.offset()), -5.0, 0.01);
  EXPECT_GT(f.resultantLength(), 0.99);
  // Bad samples are ignored.
  f.update(NAN, 1);
  f.update(0.1, 0);
  EXPECT_NEAR(radToDeg(f.offset()), -5.0, 0.01);
}

}  // namespace
}  // namespace facelight::geo
