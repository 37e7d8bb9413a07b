#include "facelight/light/fcm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace facelight::light {
namespace {

Eigen::VectorXd memberships(std::initializer_list<double> d2, double m) {
  Eigen::VectorXd d(static_cast<Eigen::Index>(d2.size()));
  Eigen::Index i = 0;
  for (double v : d2) d[i++] = v;
  Eigen::VectorXd u(d.size());
  fcmMemberships(d, m, u);
  return u;
}

TEST(Fcm, ReferenceMemberships) {
  // Centres {0, 10} (numerics.md §7.1): squared distances from x.
  auto u = memberships({4, 64}, 2);  // x = 2
  EXPECT_NEAR(u[0], 16.0 / 17.0, 1e-12);
  EXPECT_NEAR(u[1], 1.0 / 17.0, 1e-12);
  u = memberships({25, 25}, 2);  // x = 5
  EXPECT_NEAR(u[0], 0.5, 1e-15);
  u = memberships({4, 64}, 25);
  EXPECT_NEAR(u[0], 0.528849055, 1e-8);
  u = memberships({4, 64}, 1.01);
  EXPECT_NEAR(u[1], 3.87e-121, 1e-122);
  u = memberships({4, 64}, 1.0001);  // the naive power overflows to Inf here
  EXPECT_TRUE(u.allFinite());
  EXPECT_EQ(u[0], 1.0);
}

TEST(Fcm, PointOnACentreUsesBezdeksRule) {
  auto u = memberships({0, 100}, 2);
  EXPECT_EQ(u[0], 1.0);
  EXPECT_EQ(u[1], 0.0);
  u = memberships({0, 0, 36}, 2);  // duplicated centres {3, 3, 9} at x = 3
  EXPECT_EQ(u[0], 0.5);
  EXPECT_EQ(u[1], 0.5);
  EXPECT_EQ(u[2], 0.0);
}

TEST(Fcm, ThreeBlobs) {
  // scikit-fuzzy's peer test: 3 Gaussian blobs, σ 0.5, 200 points each; centres within rtol 0.1.
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0, 0.5);
  const double c[3][2] = {{7, 3}, {1, 2}, {4, 1}};
  Eigen::MatrixXd X(2, 600);
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 200; ++i) X.col(k * 200 + i) << c[k][0] + g(rng), c[k][1] + g(rng);
  FcmSettings s;
  s.clusters = 3;
  s.maxIterations = 1000;
  s.tolerance = 0.005;
  s.seed = 7;
  const auto r = fuzzyCMeans(X, s);
  ASSERT_EQ(r.centres.rows(), 3);
  for (const auto& t : c) {
    double best = 1e9;
    for (int i = 0; i < 3; ++i) best = std::min(best, std::hypot(r.centres(i, 0) - t[0], r.centres(i, 1) - t[1]));
    EXPECT_LT(best, 0.1 * std::hypot(t[0], t[1]));
  }
  // Same seed, same result.
  const auto again = fuzzyCMeans(X, s);
  EXPECT_EQ((again.centres - r.centres).norm(), 0.0);
}

TEST(Fcm, StiffCases) {
  FcmSettings s;
  // All points identical: no NaN, every centre on the point.
  Eigen::MatrixXd same = Eigen::MatrixXd::Constant(2, 10, 3.0);
  auto r = fuzzyCMeans(same, s);
  ASSERT_EQ(r.centres.rows(), 2);
  EXPECT_TRUE(r.memberships.allFinite());
  EXPECT_TRUE(r.centres.allFinite());
  EXPECT_NEAR(r.centres(0, 0), 3.0, 1e-12);
  // A single sample: one cluster, membership 1.
  Eigen::MatrixXd one(2, 1);
  one << 1, 2;
  r = fuzzyCMeans(one, s);
  ASSERT_EQ(r.centres.rows(), 1);
  EXPECT_EQ(r.memberships(0, 0), 1.0);
  // NaN features are refused, not propagated.
  Eigen::MatrixXd bad = Eigen::MatrixXd::Zero(2, 3);
  bad(1, 1) = std::nan("");
  EXPECT_EQ(fuzzyCMeans(bad, s).centres.rows(), 0);
  // m ≤ 1 is refused.
  s.fuzziness = 1.0;
  EXPECT_EQ(fuzzyCMeans(one, s).centres.rows(), 0);
}

TEST(Fcm, AzimuthsStraddlingZeroClusterOnTheCircle) {
  // Two groups at 350°–10° and 170°–190°: on (cos, sin) the first is one cluster, not split at 0°.
  std::vector<double> az = {350, 355, 0, 5, 10, 170, 175, 180, 185, 190};
  Eigen::MatrixXd X(2, static_cast<Eigen::Index>(az.size()));
  for (std::size_t i = 0; i < az.size(); ++i)
    X.col(static_cast<Eigen::Index>(i)) << std::cos(az[i] * M_PI / 180), std::sin(az[i] * M_PI / 180);
  const auto r = fuzzyCMeans(X, {});
  ASSERT_EQ(r.centres.rows(), 2);
  const int first = r.memberships(0, 0) > 0.5 ? 0 : 1;
  for (int j = 0; j < 5; ++j) EXPECT_GT(r.memberships(first, j), 0.9);
  for (int j = 5; j < 10; ++j) EXPECT_LT(r.memberships(first, j), 0.1);
}

}  // namespace
}  // namespace facelight::light
