// Eq. 3.1 (Koc 2011) on synthetic eye positions: every case, including the "0 otherwise".
#include "facelight/face/roll.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace facelight::face {
namespace {

const Vec2 kCentre(100, 100);

TEST(ThesisRoll, FirstCaseRightEyeOnTheRight) {
  // P_R right of the centre, P_L left: atan2(P_Ry − P_Ly, P_Rx − P_Lx).
  EXPECT_NEAR(thesisRoll({130, 90}, {70, 90}, kCentre), 0.0, 1e-15);
  const double a = degToRad(12);
  const Vec2 r = kCentre + 30 * Vec2(std::cos(a), std::sin(a));
  const Vec2 l = kCentre - 30 * Vec2(std::cos(a), std::sin(a));
  EXPECT_NEAR(thesisRoll(r, l, kCentre), a, 1e-12);
  EXPECT_NEAR(thesisRoll({130, 80}, {70, 100}, kCentre), std::atan2(-20.0, 60.0), 1e-15);
}

TEST(ThesisRoll, SecondCaseEyesSwappedGivesTheSameLine) {
  // The cascade's order is arbitrary: P_R left of the centre, P_L right: atan2(P_Ly − P_Ry, P_Lx − P_Rx).
  EXPECT_NEAR(thesisRoll({70, 100}, {130, 80}, kCentre), std::atan2(-20.0, 60.0), 1e-15);
  EXPECT_NEAR(thesisRoll({70, 100}, {130, 80}, kCentre), thesisRoll({130, 80}, {70, 100}, kCentre), 1e-15);
  const double a = degToRad(-25);
  const Vec2 d(std::cos(a), std::sin(a));
  EXPECT_NEAR(thesisRoll(kCentre - 40 * d, kCentre + 40 * d, kCentre), a, 1e-12);
}

TEST(ThesisRoll, OtherwiseZero) {
  // Both eyes on one side of the centre, or one exactly on it: the third case.
  EXPECT_EQ(thesisRoll({120, 80}, {140, 100}, kCentre), 0.0);
  EXPECT_EQ(thesisRoll({60, 80}, {80, 100}, kCentre), 0.0);
  EXPECT_EQ(thesisRoll({100, 80}, {60, 100}, kCentre), 0.0);   // P_Rx == P_Cx
  EXPECT_EQ(thesisRoll({140, 80}, {100, 100}, kCentre), 0.0);  // P_Lx == P_Cx
  EXPECT_EQ(thesisRoll(kCentre, kCentre, kCentre), 0.0);
}

TEST(ThesisRoll, ExtremeAnglesStayInRange) {
  // A near-vertical eye line (impossible for a face, possible for a false eye pair) gives ±π/2-ish, not NaN.
  const double r = thesisRoll({101, 0}, {99, 200}, kCentre);
  EXPECT_TRUE(std::isfinite(r));
  EXPECT_NEAR(r, std::atan2(-200.0, 2.0), 1e-15);
}

}  // namespace
}  // namespace facelight::face
