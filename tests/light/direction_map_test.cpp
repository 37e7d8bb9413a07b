#include "facelight/light/direction_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace facelight::light {
namespace {

// Directions spread over the front hemisphere the way a face sees lights (towards the camera is −z).
std::vector<Vec3> frontDirections(int n, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> az(-130, 130), el(-40, 85);
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) out.push_back(cameraFromAzimuthElevation(degToRad(az(rng)), degToRad(el(rng))));
  return out;
}

// A smooth distortion of the kind the mean face gives: lights pulled towards the camera axis in proportion to how far
// off it they are (about 4° at 60° off the axis), plus a small tilt.
Vec3 pulled(const Vec3& t) {
  const Vec3 axis(0, 0, -1);
  const double off = std::acos(std::clamp(t.dot(axis), -1.0, 1.0));
  const Vec3 k = t.cross(axis);
  Vec3 e = t;
  if (k.norm() > 1e-9) e = Eigen::AngleAxisd(0.07 * off, k.normalized()) * t;
  return (Eigen::AngleAxisd(degToRad(1.5), Vec3::UnitX()) * e).normalized();
}

std::vector<DirectionPair> pairsOf(const std::vector<Vec3>& truths) {
  std::vector<DirectionPair> out;
  for (const Vec3& t : truths) out.push_back({pulled(t), t});
  return out;
}

double deg(const Vec3& a, const Vec3& b) { return radToDeg(angleBetween(a, b)); }

TEST(DirectionMap, TheDefaultIsTheIdentity) {
  const DirectionMap m;
  EXPECT_TRUE(m.empty());
  const Vec3 d = Vec3(0.3, -0.2, -0.9).normalized();
  EXPECT_EQ(m.apply(d), d);
  EXPECT_EQ(m.weight(d), 0.0);
}

TEST(DirectionMap, PairsThatAgreeLearnTheIdentity) {
  std::vector<DirectionPair> pairs;
  for (const Vec3& t : frontDirections(300)) pairs.push_back({t, t});
  auto m = DirectionMap::fit(pairs);
  ASSERT_TRUE(m) << m.error().message;
  for (const Vec3& d : frontDirections(50, 11)) EXPECT_LT(deg(m->apply(d), d), 1e-6);
}

TEST(DirectionMap, UndoesASmoothDistortionOnDirectionsItWasNotLearntOn) {
  auto m = DirectionMap::fit(pairsOf(frontDirections(1100)));
  ASSERT_TRUE(m) << m.error().message;
  double before = 0, after = 0;
  const auto held = frontDirections(200, 99);
  for (const Vec3& t : held) {
    before += deg(pulled(t), t);
    after += deg(m->apply(pulled(t)), t);
  }
  before /= static_cast<double>(held.size());
  after /= static_cast<double>(held.size());
  EXPECT_GT(before, 3.0);           // the distortion is there to undo
  EXPECT_LT(after, 0.25 * before);  // and mostly undone
}

TEST(DirectionMap, AStrongRidgeKeepsTheIdentity) {
  DirectionMapSettings s;
  s.ridge = 1e9;
  auto m = DirectionMap::fit(pairsOf(frontDirections(300)), s);
  ASSERT_TRUE(m) << m.error().message;
  const Vec3 d = cameraFromAzimuthElevation(degToRad(60), degToRad(20));
  EXPECT_LT(deg(m->apply(d), d), 0.01);
}

TEST(DirectionMap, TheCorrectionIsClampedAndContinuous) {
  // A distortion of 20° learnt; corrections clamped to 5°.
  std::vector<DirectionPair> pairs;
  const Mat3 big = Eigen::AngleAxisd(degToRad(20), Vec3::UnitY()).toRotationMatrix();
  for (const Vec3& t : frontDirections(500)) pairs.push_back({t, big * t});
  DirectionMapSettings s;
  s.maxCorrection_deg = 5;
  auto m = DirectionMap::fit(pairs, s);
  ASSERT_TRUE(m) << m.error().message;
  const Vec3 d = cameraFromAzimuthElevation(degToRad(10), degToRad(10));
  EXPECT_GT(deg(m->raw(d), d), 15);           // the raw map turns by ~20°
  EXPECT_NEAR(deg(m->apply(d), d), 5, 1e-6);  // the applied one by the clamp
  // No snapping: nearby inputs give nearby outputs, at every step of a sweep across the learnt range.
  Vec3 prev = m->apply(cameraFromAzimuthElevation(degToRad(-120), degToRad(20)));
  for (double az = -119.5; az <= 120; az += 0.5) {
    const Vec3 in = cameraFromAzimuthElevation(degToRad(az), degToRad(20));
    const Vec3 out = m->apply(in);
    EXPECT_LT(deg(out, prev), 1.0) << "at azimuth " << az;
    prev = out;
  }
}

TEST(DirectionMap, FadesToNoCorrectionAwayFromWhatItLearnt) {
  // Learnt on lights from the right only (azimuth 20 … 80°).
  std::vector<DirectionPair> pairs;
  for (double az = 20; az <= 80; az += 2)
    for (double el = -20; el <= 40; el += 5) {
      const Vec3 t = cameraFromAzimuthElevation(degToRad(az), degToRad(el));
      pairs.push_back({pulled(t), t});
    }
  auto m = DirectionMap::fit(pairs);
  ASSERT_TRUE(m) << m.error().message;
  const Vec3 inside = cameraFromAzimuthElevation(degToRad(50), degToRad(10));
  const Vec3 far = cameraFromAzimuthElevation(degToRad(-60), degToRad(10));
  EXPECT_DOUBLE_EQ(m->weight(inside), 1.0);
  EXPECT_DOUBLE_EQ(m->weight(far), 0.0);
  EXPECT_LT(deg(m->apply(far), far), 1e-9);
  EXPECT_GT(deg(m->apply(inside), inside), 1.0);
  // In between the weight falls without a jump.
  double prev = 1;
  for (double az = 80; az >= -10; az -= 0.5) {
    const double w = m->weight(cameraFromAzimuthElevation(degToRad(az), degToRad(10)));
    EXPECT_LE(w, 1.0);
    EXPECT_GE(w, 0.0);
    EXPECT_LT(std::abs(w - prev), 0.2) << "at azimuth " << az;
    prev = w;
  }
}

TEST(DirectionMap, BadInputIsAnErrorOrPassesThrough) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<DirectionPair> few = pairsOf(frontDirections(10));
  few.push_back({Vec3(nan, 0, 0), Vec3(0, 0, -1)});
  few.push_back({Vec3::Zero(), Vec3(0, 0, -1)});
  auto m = DirectionMap::fit(few);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("10 usable pairs"), std::string::npos) << m.error().message;
  DirectionMapSettings s;
  s.ridge = -1;
  EXPECT_FALSE(DirectionMap::fit(pairsOf(frontDirections(100)), s));
  // All pairs on one direction, no ridge: degenerate, said so.
  s.ridge = 0;
  std::vector<DirectionPair> same(50, {Vec3(0, 0, -1), Vec3(0.1, 0, -1).normalized()});
  EXPECT_FALSE(DirectionMap::fit(same, s));
  // A good map leaves what is not a direction as it is.
  auto good = DirectionMap::fit(pairsOf(frontDirections(300)));
  ASSERT_TRUE(good);
  EXPECT_TRUE(std::isnan(good->apply(Vec3(nan, 0, 1)).x()));
  EXPECT_EQ(good->apply(Vec3::Zero()), Vec3::Zero());
  // Not unit length: read as its direction.
  const Vec3 d = cameraFromAzimuthElevation(degToRad(40), degToRad(10));
  EXPECT_LT(deg(good->apply(3 * d), good->apply(d)), 1e-9);
}

TEST(DirectionMap, AMapThatReversesADirectionLeavesItAsItIs) {
  // W = −[I | 0]: every direction mapped to its opposite, with no great circle to turn along; the clamp would forbid
  // the flip anyway. Read from the text form, as no fit of real pairs gives it.
  const std::string text =
      "facelight-direction-map 1\nprovenance reversed\nlearnt_for test\nridge 0\nmax_correction_deg 10\n"
      "coverage_deg 90\nfade_deg 15\nsupport_points 400\nw -1 0 0 0 0 0 0 0 0\nw 0 -1 0 0 0 0 0 0 0\n"
      "w 0 0 -1 0 0 0 0 0 0\nsupport 1\n0 0 -1\n";
  auto m = DirectionMap::fromText(text);
  ASSERT_TRUE(m) << m.error().message;
  const Vec3 d = cameraFromAzimuthElevation(degToRad(30), degToRad(10));
  EXPECT_GT(deg(m->raw(d), d), 179.9);
  EXPECT_LT(deg(m->apply(d), d), 1e-12);
}

TEST(DirectionMap, TheTextFormRoundTripsAndNamesTheBadLine) {
  auto m = DirectionMap::fit(pairsOf(frontDirections(400)));
  ASSERT_TRUE(m);
  m->provenance = "a test\nwith a newline";
  m->learntFor = "user_face=30";
  auto back = DirectionMap::fromText(m->toText());
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->provenance, "a test with a newline");
  EXPECT_EQ(back->learntFor, "user_face=30");
  EXPECT_EQ(back->coefficients(), m->coefficients());
  ASSERT_EQ(back->support().size(), m->support().size());
  for (const Vec3& d : frontDirections(30, 5)) EXPECT_LT(deg(back->apply(d), m->apply(d)), 1e-12);

  EXPECT_FALSE(DirectionMap::fromText(""));
  EXPECT_FALSE(DirectionMap::fromText("facelight-direction-map 2\n"));
  std::string text = m->toText();
  const std::string truncated = text.substr(0, text.size() / 2);
  auto t = DirectionMap::fromText(truncated);
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("line "), std::string::npos) << t.error().message;
  std::string badRow = text;
  badRow.replace(badRow.find("\nw ") + 3, 1, "x");
  auto b = DirectionMap::fromText(badRow);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("line 9"), std::string::npos) << b.error().message;
  EXPECT_FALSE(DirectionMap::fromText(text + "trailing\n"));
  std::string huge = text;
  const auto at = huge.find("support_points ");
  huge.replace(at, huge.find('\n', at) - at, "support_points 1e300");
  auto h = DirectionMap::fromText(huge);
  ASSERT_FALSE(h);
  EXPECT_NE(h.error().message.find("support_points"), std::string::npos) << h.error().message;
}

TEST(DirectionMap, AnEstimatesLightsAreMappedInTheHeadFrameTheRestKept) {
  auto map = DirectionMap::fit(pairsOf(frontDirections(600)));
  ASSERT_TRUE(map);
  const Quat R(Eigen::AngleAxisd(degToRad(20), Vec3::UnitY()) * Eigen::AngleAxisd(degToRad(-8), Vec3::UnitX()));
  LightEstimate e;
  e.valid = true;
  for (const auto& [az, el] : {std::pair{30.0, 15.0}, std::pair{-70.0, 40.0}}) {
    DirectionalLight l;
    l.direction = R * cameraFromAzimuthElevation(degToRad(az), degToRad(el));
    l.intensity = 100 + az;
    l.spread = 0.1;
    e.lights.push_back(l);
  }
  e.ambient.channel[0][0] = 7;
  LightEstimate mapped = e;
  applyDirectionMap(mapped, *map, R);
  ASSERT_EQ(mapped.lights.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const Vec3 expect = R * map->apply(R.inverse() * e.lights[i].direction);
    EXPECT_LT(deg(mapped.lights[i].direction, expect), 1e-9);
    EXPECT_GT(deg(mapped.lights[i].direction, e.lights[i].direction), 0.5);
    EXPECT_EQ(mapped.lights[i].intensity, e.lights[i].intensity);
    EXPECT_EQ(mapped.lights[i].spread, e.lights[i].spread);
  }
  EXPECT_EQ(mapped.ambient.channel[0][0], 7);
  LightEstimate same = e;
  applyDirectionMap(same, DirectionMap{}, R);  // the empty map: nothing moves
  EXPECT_EQ(same.lights[0].direction, e.lights[0].direction);
}

}  // namespace
}  // namespace facelight::light
