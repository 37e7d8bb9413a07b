#include "facelight/light/circular.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "facelight/core/conventions.hpp"

namespace facelight::light {
namespace {

std::vector<double> deg(std::initializer_list<double> d) {
  std::vector<double> r;
  for (double v : d) r.push_back(degToRad(v));
  return r;
}

TEST(Circular, ScipyReference) {
  // SciPy test_morestats: circmean 0.167690146°, circstd 6.520702116° (numerics.md §7.2).
  const auto a = deg({355, 5, 2, 359, 10, 350});
  const auto s = circularSummary(a);
  ASSERT_TRUE(s.meanDefined);
  EXPECT_NEAR(radToDeg(s.mean), 0.167690146, 1e-7);
  EXPECT_NEAR(s.resultant, 0.993544825999, 1e-10);
  EXPECT_NEAR(radToDeg(s.circularStd), 6.520702116, 1e-7);
}

TEST(Circular, WrapAroundIsNotTheNaiveMean) {
  const auto s = circularSummary(deg({350, 10}));
  EXPECT_NEAR(radToDeg(s.mean), 0.0, 1e-12);
  EXPECT_NEAR(s.resultant, 0.984807753, 1e-9);
  EXPECT_NEAR(radToDeg(s.circularStd), 10.0256, 1e-3);
}

TEST(Circular, AntipodalMeanIsUndefinedNot180) {
  const auto s = circularSummary(deg({90, 270}));
  EXPECT_FALSE(s.meanDefined);
  EXPECT_TRUE(std::isnan(s.mean));
  EXPECT_TRUE(std::isinf(s.circularStd));
  const auto ring = circularSummary(deg({0, 90, 180, 270}));
  EXPECT_FALSE(ring.meanDefined);
}

TEST(Circular, SingleSampleEmptyAndNaN) {
  const auto one = circularSummary(deg({123}));
  EXPECT_TRUE(one.meanDefined);
  EXPECT_NEAR(radToDeg(one.mean), 123, 1e-12);
  EXPECT_EQ(one.circularStd, 0.0);
  const auto none = circularSummary({});
  EXPECT_FALSE(none.meanDefined);
  EXPECT_EQ(none.n, 0u);
  std::vector<double> withNan = deg({10, 20});
  withNan.push_back(std::nan(""));
  const auto nan = circularSummary(withNan);
  EXPECT_EQ(nan.n, 2u);
  EXPECT_NEAR(radToDeg(nan.mean), 15, 1e-12);
}

TEST(Circular, WeightsAndWrap) {
  const std::vector<double> w = {3, 1};
  const auto s = circularSummary(deg({0, 90}), w);
  EXPECT_NEAR(s.mean, std::atan2(1.0, 3.0), 1e-15);
  EXPECT_NEAR(wrapAngle(degToRad(350)), degToRad(-10), 1e-15);
  EXPECT_NEAR(wrapAngle(-kPi), kPi, 1e-15);  // (−π, π]
  EXPECT_NEAR(angularDifference(degToRad(5), degToRad(355)), degToRad(10), 1e-14);
}

}  // namespace
}  // namespace facelight::light
