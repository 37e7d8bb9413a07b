#include "facelight/light/user_calibration.hpp"

#include <gtest/gtest.h>

#include <random>

namespace facelight::light {
namespace {

// The angle of a·bᵀ from its axis-angle form (accurate near 0, unlike acos of the trace).
double rotationAngle_deg(const Mat3& a, const Mat3& b) { return radToDeg(Eigen::AngleAxisd(a * b.transpose()).angle()); }

std::vector<Vec3> randomDirections(int n, std::mt19937& rng) {
  std::normal_distribution<double> g;
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) out.push_back(Vec3(g(rng), g(rng), g(rng)).normalized());
  return out;
}

TEST(UserCalibration, RecoversAKnownRotationWithoutPrior) {
  std::mt19937 rng(3);
  const Mat3 truth = Eigen::AngleAxisd(degToRad(9), Vec3(1, 0.2, 0).normalized()).toRotationMatrix();
  UserCalibration cal({0.0, 15.0, 2});
  for (const Vec3& e : randomDirections(6, rng)) ASSERT_TRUE(cal.add(e, truth * e));
  EXPECT_LT(rotationAngle_deg(cal.rotation(), truth), 1e-9);
  EXPECT_NEAR(cal.angle_deg(), 9.0, 1e-6);
  EXPECT_NEAR(cal.rotation().determinant(), 1.0, 1e-12);
}

TEST(UserCalibration, PriorShrinksTowardsIdentityAndFadesWithPairs) {
  std::mt19937 rng(5);
  const Mat3 truth = Eigen::AngleAxisd(degToRad(10), Vec3::UnitX()).toRotationMatrix();
  const auto dirs = randomDirections(40, rng);
  UserCalibration few, many;
  for (int i = 0; i < 3; ++i) few.add(dirs[static_cast<std::size_t>(i)], truth * dirs[static_cast<std::size_t>(i)]);
  for (const Vec3& e : dirs) many.add(e, truth * e);
  EXPECT_LT(few.angle_deg(), 9.8);  // cautious with little evidence
  EXPECT_GT(few.angle_deg(), 6.0);
  EXPECT_LT(rotationAngle_deg(many.rotation(), truth), 0.5);  // the prior fades
}

TEST(UserCalibration, OnePairGivesTheSmallestRotation) {
  const Vec3 e(0, 0, -1), r = Vec3(0, -0.2, -1).normalized();
  UserCalibration cal({1e-9, 15.0, 2});
  cal.add(e, r);
  EXPECT_LT(radToDeg(angleBetween(cal.apply(e), r)), 1e-3);
  EXPECT_NEAR(cal.angle_deg(), radToDeg(angleBetween(e, r)), 1e-3);  // no spurious roll about the pair
}

TEST(UserCalibration, AnOutlierPairIsDownWeighted) {
  std::mt19937 rng(7);
  const Mat3 truth = Eigen::AngleAxisd(degToRad(6), Vec3(0, 1, 1).normalized()).toRotationMatrix();
  UserCalibration cal;
  const auto dirs = randomDirections(8, rng);
  for (const Vec3& e : dirs) cal.add(e, truth * e);
  cal.add(Vec3(0, 0, -1), Vec3(1, 0, 0));  // a 90° wrong estimate
  EXPECT_LT(rotationAngle_deg(cal.rotation(), truth), 1.0);
}

TEST(UserCalibration, StiffInput) {
  UserCalibration cal;
  EXPECT_TRUE(cal.rotation().isApprox(Mat3::Identity()));  // nothing known: no correction
  EXPECT_FALSE(cal.add(Vec3::Zero(), Vec3(0, 0, 1)));
  EXPECT_FALSE(cal.add(Vec3(0, 0, std::nan("")), Vec3(0, 0, 1)));
  EXPECT_FALSE(cal.add(Vec3(0, 0, 1), Vec3(0, 0, 1), -1.0));
  EXPECT_EQ(cal.count(), 0u);
  // Antipodal pairs: the best proper rotation is 180°; never a reflection, never NaN.
  UserCalibration flip({0.0, 15.0, 0});
  flip.add(Vec3(1, 0, 0), Vec3(-1, 0, 0));
  flip.add(Vec3(0, 1, 0), Vec3(0, -1, 0));
  const Mat3 c = flip.rotation();
  EXPECT_TRUE(c.allFinite());
  EXPECT_NEAR(c.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(flip.angle_deg(), 180.0, 1e-6);
  // Non-unit input is normalised.
  UserCalibration scaled({0.0, 15.0, 0});
  const Mat3 truth = Eigen::AngleAxisd(degToRad(4), Vec3::UnitY()).toRotationMatrix();
  for (const Vec3& e : {Vec3(3, 0, 0), Vec3(0, 0.5, 0), Vec3(0, 0, 7)}) scaled.add(e, truth * e * 2.0);
  EXPECT_LT(rotationAngle_deg(scaled.rotation(), truth), 1e-6);
}

}  // namespace
}  // namespace facelight::light
