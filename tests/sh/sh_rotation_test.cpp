// Rotation tests: the oracle is re-projection of the rotated function by an exact quadrature rule (band-limited
// functions are projected exactly), plus orthogonality, composition, the zonal fast path and the error paths.
#include "facelight/render/sh_rotation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "facelight/render/sh.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/sh_projection.hpp"
#include "sh_test_util.hpp"

namespace facelight::sh {
namespace {

using testing::randomCoeffs;

Mat3 axisAngle(const Vec3& axis, double angle) { return Eigen::AngleAxisd(angle, axis.normalized()).matrix(); }

std::vector<Mat3> testRotations() {
  std::vector<Mat3> rs;
  for (const Vec3& ax : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)}) {
    for (double a : {0.0, kPi / 2, kPi, -kPi / 2, 1e-6}) rs.push_back(axisAngle(ax, a));
  }
  rs.push_back(axisAngle(Vec3(1, 2, 3), 0.423));
  rs.push_back(axisAngle(Vec3(-0.3, 0.9, 0.1), kPi - 1e-3));
  return rs;
}

TEST(ShRotation, EqualsReprojectionOfRotatedFunction) {
  for (int band : {1, 2, 4, 8}) {
    const Coeffs f = randomCoeffs(band, 7 + band);
    const QuadratureRule rule = exactRule(band);
    for (const Mat3& r : testRotations()) {
      auto rot = Rotation::fromMatrix(r, band);
      ASSERT_TRUE(rot.ok()) << rot.error().message;
      Coeffs g(f.size());
      rot->apply(f, g);
      // g(s) = f(R⁻¹ s), projected exactly.
      const Coeffs ref = project(
          rule, [&](const Vec3& s) { return evalSum(f, r.transpose() * s); }, band);
      for (std::size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(g[i], ref[i], 1e-12) << "band " << band << " i " << i;
    }
  }
}

TEST(ShRotation, OrthogonalToBand40AndComposes) {
  const Mat3 a = axisAngle(Vec3(1, 2, 3), 0.423), b = axisAngle(Vec3(0, 1, 0), kPi / 2);
  const int band = 40;
  auto ra = Rotation::fromMatrix(a, band), rb = Rotation::fromMatrix(b, band), rab = Rotation::fromMatrix(a * b, band);
  ASSERT_TRUE(ra.ok() && rb.ok() && rab.ok());
  double orthErr = 0, compErr = 0;
  for (int l = 0; l <= band; ++l) {
    const auto& m = rb->band(l);
    orthErr =
        std::max(orthErr, (m * m.transpose() - Eigen::MatrixXd::Identity(m.rows(), m.cols())).cwiseAbs().maxCoeff());
    compErr = std::max(compErr, (ra->band(l) * rb->band(l) - rab->band(l)).cwiseAbs().maxCoeff());
  }
  std::printf("band 40, 90 deg about y: |RR^T - I| = %.2e; |R(a)R(b) - R(ab)| = %.2e\n", orthErr, compErr);
  EXPECT_LT(orthErr, 2e-13);
  EXPECT_LT(compErr, 2e-13);
}

TEST(ShRotation, MovesALightWithTheRotation) {
  // A delta light at d rotated by R is a delta light at R d; includes the ±z axis (the poles).
  const int band = 6;
  for (const Mat3& r : testRotations()) {
    for (const Vec3& d : {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(0.6, 0, 0.8)}) {
      Coeffs f(static_cast<std::size_t>(shCount(band)), 0.0), expect = f;
      addDeltaLight(f, d, 1.0);
      addDeltaLight(expect, r * d, 1.0);
      auto rot = Rotation::fromMatrix(r, band);
      ASSERT_TRUE(rot.ok());
      rot->apply(f, f);  // in place
      for (std::size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(f[i], expect[i], 1e-13);
    }
  }
}

TEST(ShRotation, ZonalFastPathAgreesWithFullRotation) {
  const int band = 8;
  const std::vector<double> zh = capZonal(0.4, band);
  Coeffs aboutZ(static_cast<std::size_t>(shCount(band)), 0.0);
  for (int l = 0; l <= band; ++l) aboutZ[static_cast<std::size_t>(shIndex(l, 0))] = zh[static_cast<std::size_t>(l)];
  for (const Vec3& d : {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 0, 0), Vec3(0.3, -0.4, 0.5).normalized()}) {
    Coeffs fast(aboutZ.size());
    rotateZonal(zh, d, fast);
    const Mat3 r = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), d).toRotationMatrix();
    auto rot = Rotation::fromMatrix(r, band);
    ASSERT_TRUE(rot.ok());
    Coeffs full(aboutZ.size());
    rot->apply(aboutZ, full);
    for (std::size_t i = 0; i < full.size(); ++i) EXPECT_NEAR(fast[i], full[i], 1e-14) << d.transpose() << " " << i;
  }
}

TEST(ShRotation, IncrementalDriftIsSmallInDouble) {
  // 360 × 1° about a tilted axis must return to the start (numerics.md §1.4: 4.6e-14 in double, band 8).
  const int band = 8;
  auto step = Rotation::fromMatrix(axisAngle(Vec3(1, 1, 1), degToRad(1.0)), band);
  ASSERT_TRUE(step.ok());
  const Coeffs f0 = randomCoeffs(band, 99);
  Coeffs f = f0;
  for (int i = 0; i < 360; ++i) step->apply(f, f);
  double drift = 0;
  for (std::size_t i = 0; i < f.size(); ++i) drift = std::max(drift, std::abs(f[i] - f0[i]));
  EXPECT_LT(drift, 1e-12);
}

TEST(ShRotation, RejectsBadInput) {
  Mat3 reflect = Mat3::Identity();
  reflect(0, 0) = -1;
  EXPECT_FALSE(Rotation::fromMatrix(reflect, 3).ok());
  EXPECT_FALSE(Rotation::fromMatrix(2 * Mat3::Identity(), 3).ok());
  Mat3 nan = Mat3::Identity();
  nan(1, 1) = std::nan("");
  EXPECT_FALSE(Rotation::fromMatrix(nan, 3).ok());
  EXPECT_FALSE(Rotation::fromMatrix(Mat3::Identity(), -1).ok());
  EXPECT_FALSE(Rotation::fromMatrix(Mat3::Identity(), kMaxRotationBand + 1).ok());
  EXPECT_FALSE(Rotation::fromQuaternion(Quat(2, 0, 0, 0), 3).ok());
  EXPECT_TRUE(Rotation::fromQuaternion(Quat(1, 0, 0, 0), 3).ok());
  auto rot = Rotation::fromMatrix(Mat3::Identity(), 2);
  ASSERT_TRUE(rot.ok());
  std::vector<double> big(16), out(16), odd(7), out7(7);
  EXPECT_THROW(rot->apply(big, out), std::invalid_argument);
  EXPECT_THROW(rot->apply(odd, out7), std::invalid_argument);
  const std::string msg = Rotation::fromMatrix(reflect, 3).error().message;
  EXPECT_NE(msg.find("det"), std::string::npos) << msg;
}

}  // namespace
}  // namespace facelight::sh
