// The frame chain front camera → device → world → back camera, uncertainty propagation and SH rotation.
// Oracles: hand-computed rotations for a device held upright facing north, closed-form spreads, a seeded Monte
// Carlo of the orientation error, and an independent polynomial evaluation of the SH before/after rotation.
#include "facelight/geo/frames.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace facelight::geo {
namespace {

// The devkit's mounts (board/devkit.toml): front camera looks at the user (+z_device) with image x = −x_device,
// back camera looks away (−z_device) with image x = +x_device; image y is down (−y_device) for both.
Iso3 frontMount() {
  Iso3 t = Iso3::Identity();
  t.linear() = Vec3(-1, -1, 1).asDiagonal();
  t.translation() = Vec3(0.02, 0.06, 0.004);
  return t;
}
Iso3 backMount() {
  Iso3 t = Iso3::Identity();
  t.linear() = Vec3(1, -1, -1).asDiagonal();
  t.translation() = Vec3(-0.03, 0.05, -0.004);
  return t;
}

// Device upright, screen towards the user who faces north: x_device = east, y_device = up, z_device = south.
Quat uprightFacingNorth() {
  Mat3 r;
  r.col(0) = Vec3(1, 0, 0);
  r.col(1) = Vec3(0, 0, 1);
  r.col(2) = Vec3(0, -1, 0);
  return Quat(r);
}

FrameChain chain(const Quat& q, const Mat3& cov = Mat3::Zero()) {
  Result<FrameChain> c = FrameChain::create(frontMount(), backMount(), DeviceOrientation{q, cov});
  EXPECT_TRUE(c.ok()) << c.error().message;
  return *c;
}

UncertainDirection dir(const Vec3& d, double sigma = 0) {
  return UncertainDirection{d.normalized(), isotropicTangentCovariance(d, sigma)};
}

Quat randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
}

TEST(FrameChain, HandComputedUprightFacingNorth) {
  // Sun in the south-east (azimuth 135°) at 30° elevation.
  const double el = degToRad(30);
  const Vec3 sunWorld = enuFromAzimuthZenith(degToRad(135), kPi / 2 - el);
  const double h = std::cos(el) * std::sqrt(0.5);  // 0.6124: the east and south components
  // By hand: device (x, y, z) = (east, up, south) = (h, 0.5, h); front = (−x, −y, z); back = (x, −y, −z).
  const Vec3 sunFront(-h, -0.5, h);
  const Vec3 sunBack(h, -0.5, -h);
  const FrameChain c = chain(uprightFacingNorth());
  EXPECT_LT((c.frontToWorld(dir(sunFront)).direction - sunWorld).norm(), 1e-12);
  EXPECT_LT((c.frontToBack(dir(sunFront)).direction - sunBack).norm(), 1e-12);
  EXPECT_LT((c.worldToBack(dir(sunWorld)).direction - sunBack).norm(), 1e-12);
  // The back camera looks north: a light due north on the horizon is straight ahead of it (+z).
  EXPECT_LT((c.worldToBack(dir(Vec3(0, 1, 0))).direction - Vec3(0, 0, 1)).norm(), 1e-12);
}

TEST(FrameChain, FrontToBackDoesNotDependOnOrientation) {
  std::mt19937 rng(7);
  const Vec3 d = Vec3(0.3, -0.4, 0.86).normalized();
  const UncertainDirection reference = chain(Quat::Identity()).frontToBack(dir(d, 0.05));
  for (int i = 0; i < 50; ++i) {
    const FrameChain c = chain(randomRotation(rng), orientationCovariance(0.02, 0.1));
    const UncertainDirection viaWorld = dir(c.R_world_back().transpose() * c.frontToWorld(dir(d)).direction);
    const UncertainDirection direct = c.frontToBack(dir(d, 0.05));
    EXPECT_LT((viaWorld.direction - reference.direction).norm(), 1e-12);
    EXPECT_LT((direct.direction - reference.direction).norm(), 1e-12);
    EXPECT_NEAR(direct.spread(), 0.05, 1e-12);  // no orientation error on this path
  }
}

TEST(FrameChain, SpreadClosedForms) {
  const double sl = 0.04;  // light spread
  // Isotropic orientation error σo: spread² = σl² + σo² for any direction.
  {
    const double so = 0.03;
    const FrameChain c = chain(uprightFacingNorth(), orientationCovariance(so, so));
    for (const Vec3& d : {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0.2, -0.7, 0.3)}) {
      const UncertainDirection w = c.frontToWorld(dir(d, sl));
      EXPECT_NEAR(w.spread(), std::sqrt(sl * sl + so * so), 1e-12);
      EXPECT_LT((w.covariance * w.direction).norm(), 1e-15);  // stays in the tangent plane
    }
  }
  // Heading-only error σh adds σh² cos²e along the azimuth: spread² = σl² + σh² cos²(e) / 2.
  {
    const double sh = 0.1;
    const FrameChain c = chain(Quat::Identity(), orientationCovariance(0, sh));
    for (double elDeg : {90.0, 60.0, 30.0, 0.0, -20.0}) {
      const double e = degToRad(elDeg);
      // With R_world_device = I the world direction is R_device_front·d_front; pick d_front to land at elevation e.
      const Vec3 world(std::cos(e), 0, std::sin(e));
      const Vec3 front = frontMount().linear().transpose() * world;
      const UncertainDirection w = c.frontToWorld(dir(front, sl));
      EXPECT_LT((w.direction - world).norm(), 1e-12);
      const double ce = std::cos(e);
      EXPECT_NEAR(w.spread(), std::sqrt(sl * sl + sh * sh * ce * ce / 2), 1e-12) << elDeg;
      // The added part points along east-west only (the azimuth direction at azimuth 90°): Σ_yy gets σh² cos² e.
      EXPECT_NEAR(w.covariance(1, 1) - sl * sl, sh * sh * ce * ce, 1e-12) << elDeg;
    }
  }
}

TEST(FrameChain, LinearisedCovarianceMatchesMonteCarlo) {
  // Sample world rotation errors δθ ~ N(0, Σθ), rotate the world direction by Exp(δθ), compare the empirical
  // tangent covariance with [d]× Σθ [d]×ᵀ. Seeded; 20 000 samples give ~1.5 % sampling error on each entry.
  std::mt19937 rng(42);
  const Mat3 sigma = orientationCovariance(0.01, 0.03);
  const FrameChain c = chain(uprightFacingNorth(), sigma);
  const Vec3 front = Vec3(-0.3, -0.5, 0.8).normalized();
  const UncertainDirection lin = c.frontToWorld(dir(front));
  const Vec3 d0 = lin.direction;
  Eigen::LLT<Mat3> llt(sigma);
  std::normal_distribution<double> n(0, 1);
  Mat3 acc = Mat3::Zero();
  const int samples = 20000;
  for (int i = 0; i < samples; ++i) {
    const Vec3 theta = llt.matrixL() * Vec3(n(rng), n(rng), n(rng));
    const Vec3 d = Eigen::AngleAxisd(theta.norm(), theta.normalized()) * d0;
    const Vec3 delta = d - d0;
    acc += delta * delta.transpose();
  }
  acc /= samples;
  EXPECT_NEAR(std::sqrt(acc.trace() / 2), lin.spread(), 0.03 * lin.spread());
  EXPECT_LT((acc - lin.covariance).norm(), 0.05 * lin.covariance.norm());
}

TEST(FrameChain, RejectsBadInputs) {
  const DeviceOrientation ok{Quat::Identity(), Mat3::Zero()};
  EXPECT_TRUE(FrameChain::create(frontMount(), backMount(), ok).ok());
  {
    DeviceOrientation o = ok;
    o.R_world_device = Quat(1.01, 0, 0, 0);
    Result<FrameChain> r = FrameChain::create(frontMount(), backMount(), o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("unit quaternion"), std::string::npos);
  }
  {
    DeviceOrientation o = ok;
    o.covariance_rad2(0, 0) = -1e-3;
    EXPECT_FALSE(FrameChain::create(frontMount(), backMount(), o).ok());
    o.covariance_rad2 = Mat3::Zero();
    o.covariance_rad2(0, 1) = 1e-3;  // not symmetric
    EXPECT_FALSE(FrameChain::create(frontMount(), backMount(), o).ok());
    o.covariance_rad2 = Mat3::Identity() * NAN;
    EXPECT_FALSE(FrameChain::create(frontMount(), backMount(), o).ok());
  }
  {
    Iso3 mirror = frontMount();
    mirror.linear() = Vec3(1, 1, -1).asDiagonal();  // det −1
    Result<FrameChain> r = FrameChain::create(mirror, backMount(), ok);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("T_device_front"), std::string::npos);
    Iso3 sheared = backMount();
    sheared.linear()(0, 1) = 0.1;
    r = FrameChain::create(frontMount(), sheared, ok);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("T_device_back"), std::string::npos);
  }
}

// Independent evaluation of the 9 real SH (CS phase) by their Cartesian polynomials (numerics.md §1.1).
double evalSh9(const Sh9& c, const Vec3& d) {
  const double x = d.x(), y = d.y(), z = d.z();
  const double y00 = 0.28209479177387814;
  const double k1 = 0.48860251190291992;
  const double k2 = 1.0925484305920791;
  const double k20 = 0.31539156525252001;
  const double k22 = 0.54627421529603954;
  return c[0] * y00 - c[1] * k1 * y + c[2] * k1 * z - c[3] * k1 * x + c[4] * k2 * x * y - c[5] * k2 * y * z +
         c[6] * k20 * (3 * z * z - 1) - c[7] * k2 * x * z + c[8] * k22 * (x * x - y * y);
}

TEST(ShRotation, RotatedFunctionAtRotatedDirectionIsUnchanged) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Sh9 c;
    for (double& v : c) v = u(rng);
    const Mat3 r = randomRotation(rng).toRotationMatrix();
    const Sh9 rc = rotateSh9(c, r);
    for (int k = 0; k < 30; ++k) {
      const Vec3 d = Vec3(u(rng), u(rng), u(rng)).normalized();
      EXPECT_NEAR(evalSh9(rc, r * d), evalSh9(c, d), 1e-12);
    }
  }
}

TEST(ShRotation, IdentityHalfTurnAndComposition) {
  Sh9 c{0.9, 0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8};
  const Sh9 same = rotateSh9(c, Mat3::Identity());
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(same[i], c[i], 1e-15);
  // Half turn about z: (x, y, z) → (−x, −y, z); the terms odd in (x, y) flip: m = ±1 of both bands.
  const Sh9 h = rotateSh9(c, Eigen::AngleAxisd(kPi, Vec3::UnitZ()).toRotationMatrix());
  const double sign[9] = {1, -1, 1, -1, 1, -1, 1, -1, 1};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(h[i], sign[i] * c[i], 1e-15) << i;
  // Composition.
  const Mat3 r1 = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Mat3 r2 = Eigen::AngleAxisd(-1.9, Vec3(-2, 0.5, 1).normalized()).toRotationMatrix();
  const Sh9 a = rotateSh9(rotateSh9(c, r1), r2);
  const Sh9 b = rotateSh9(c, r2 * r1);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(a[i], b[i], 1e-14);
  // A rotation preserves the energy of each band (orthonormal basis).
  auto band = [](const Sh9& s, int l) {
    double e = 0;
    for (int m = -l; m <= l; ++m) e += s[l * (l + 1) + m] * s[l * (l + 1) + m];
    return e;
  };
  for (int l = 0; l <= 2; ++l) EXPECT_NEAR(band(b, l), band(c, l), 1e-14);
}

TEST(FrameChain, ProjectsAWholeLightEstimate) {
  LightEstimate est;
  est.stamp = Timestamp{std::chrono::milliseconds(1234)};
  est.valid = true;
  est.overcast = false;
  DirectionalLight sun;
  sun.direction = Vec3(-0.3, -0.5, 0.8).normalized();
  sun.spread = 0.05;
  sun.intensity = 3.0;
  sun.confidence = 0.8;
  est.lights = {sun, sun};
  est.lights[1].direction = Vec3(0.1, 0.9, 0.2).normalized();
  est.ambient.channel[0] = {0.9, 0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8};
  const double so = 0.02;
  const FrameChain c = chain(uprightFacingNorth(), orientationCovariance(so, so));
  const ProjectedLightEstimate w = c.projectToWorld(est);
  ASSERT_EQ(w.estimate.lights.size(), 2u);
  ASSERT_EQ(w.lightCovariance.size(), 2u);
  EXPECT_EQ(w.estimate.stamp, est.stamp);
  EXPECT_TRUE(w.estimate.valid);
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT((w.estimate.lights[i].direction - c.R_world_front() * est.lights[i].direction).norm(), 1e-12);
    EXPECT_NEAR(w.estimate.lights[i].spread, std::hypot(0.05, so), 1e-12);
    EXPECT_EQ(w.estimate.lights[i].intensity, 3.0);
    EXPECT_EQ(w.estimate.lights[i].confidence, 0.8);
  }
  // The ambient light arriving from front direction d arrives from R_world_front·d in the world.
  const Vec3 d = Vec3(0.4, 0.1, -0.9).normalized();
  EXPECT_NEAR(evalSh9(w.estimate.ambient.channel[0], c.R_world_front() * d), evalSh9(est.ambient.channel[0], d), 1e-12);
  const ProjectedLightEstimate b = c.projectToBack(est);
  EXPECT_NEAR(b.estimate.lights[0].spread, 0.05, 1e-12);
  EXPECT_NEAR(evalSh9(b.estimate.ambient.channel[0], c.R_back_front() * d), evalSh9(est.ambient.channel[0], d), 1e-12);
}

}  // namespace
}  // namespace facelight::geo
