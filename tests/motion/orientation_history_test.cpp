#include "facelight/motion/orientation_history.hpp"

#include <gtest/gtest.h>

#include "facelight/motion/ahrs.hpp"

namespace facelight::motion {
namespace {

Timestamp ms(std::int64_t v) { return Timestamp{std::chrono::milliseconds(v)}; }

TEST(OrientationHistoryTest, SlerpMatchesConstantRateRotation) {
  // Constant rate about a fixed axis: the slerp between samples is exact.
  const Vec3 w(0.2, 0.5, -1.0);
  OrientationHistory h(64);
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(h.push(ms(10 * i), quatExp(w, 0.01 * i), w).ok());
  }
  for (double t : {0.0, 0.0123, 0.2555, 0.48999}) {
    auto q = h.at(Timestamp{std::chrono::nanoseconds(std::llround(t * 1e9))});
    ASSERT_TRUE(q.ok());
    EXPECT_LT(std::abs(std::abs(q->dot(quatExp(w, t))) - 1.0), 1e-12) << t;
  }
  // Extrapolation with the newest rate, bounded.
  auto ahead = h.at(ms(520));
  ASSERT_TRUE(ahead.ok());
  EXPECT_LT(std::abs(std::abs(ahead->dot(quatExp(w, 0.52))) - 1.0), 1e-12);
  EXPECT_FALSE(h.at(ms(1000)).ok());
  EXPECT_FALSE(h.at(Timestamp{std::chrono::milliseconds(-1)}).ok());
}

TEST(OrientationHistoryTest, ShortestArcAcrossSignFlipAndRingWrap) {
  OrientationHistory h(4);
  const Quat a(Eigen::AngleAxisd(0.1, Vec3::UnitZ()));
  Quat b(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  b.coeffs() *= -1;  // same rotation, other hemisphere
  ASSERT_TRUE(h.push(ms(0), a, Vec3::Zero()).ok());
  ASSERT_TRUE(h.push(ms(10), b, Vec3::Zero()).ok());
  auto mid = h.at(ms(5));
  ASSERT_TRUE(mid.ok());
  EXPECT_NEAR(std::abs(mid->dot(Quat(Eigen::AngleAxisd(0.2, Vec3::UnitZ())))), 1.0, 1e-12);
  for (int i = 2; i < 10; ++i) ASSERT_TRUE(h.push(ms(10 * i), a, Vec3::Zero()).ok());
  EXPECT_EQ(h.size(), 4u);
  EXPECT_FALSE(h.at(ms(50)).ok());  // dropped off the ring
  EXPECT_TRUE(h.at(ms(65)).ok());
  EXPECT_FALSE(h.push(ms(90), a, Vec3::Zero()).ok());  // not after the newest
  Quat notUnit = a;
  notUnit.coeffs() *= 1.1;
  EXPECT_FALSE(h.push(ms(200), notUnit, Vec3::Zero()).ok());
}

}  // namespace
}  // namespace facelight::motion
