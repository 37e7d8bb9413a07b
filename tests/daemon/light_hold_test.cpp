// LightHold: which front estimate a back frame is drawn under. Paired by stamp (the newest face estimate at or before
// the back frame, within the tolerance), held while the face is missed for less than the hold, never from the
// future beyond the tolerance, forgotten across a stamp that goes back.
#include "facelight/daemon/light_hold.hpp"

#include <gtest/gtest.h>

#include "facelight/daemon/front_path.hpp"

using namespace facelight;
using namespace facelight::daemon;
using namespace std::chrono_literals;

namespace {

Timestamp at(Duration d) { return Timestamp{d}; }

LightEstimate lightFrom(double x) {
  LightEstimate e;
  e.valid = true;
  DirectionalLight l;
  l.direction = Vec3(x, 0, 1).normalized();
  e.lights.push_back(l);
  return e;
}

double xOf(const LightHold::Pick& p) { return p.held->light.lights.front().direction.x(); }

}  // namespace

TEST(LightHold, ABackFrameGetsTheNewestFaceLightAtOrBeforeItsStampWithinTheTolerance) {
  LightHold h({.hold = 2s, .tolerance = 20ms, .capacity = 300});
  EXPECT_EQ(h.at(at(1s)).held, nullptr);
  EXPECT_STREQ(h.at(at(1s)).why, "no face light yet");
  EXPECT_FALSE(h.newest().has_value());

  h.push(at(1000ms), true, lightFrom(0.1), std::nullopt);
  h.push(at(1033ms), true, lightFrom(0.2), std::nullopt);
  h.push(at(1066ms), true, lightFrom(0.3), 0.5);

  const LightHold::Pick before = h.at(at(900ms));  // earlier than any face frame: nothing from the future
  EXPECT_EQ(before.held, nullptr);
  EXPECT_STREQ(before.why, "no face light before this frame");
  const LightHold::Pick p40 = h.at(at(1040ms));  // 1040 + 20 < 1066: the 1033 frame, 7 ms old
  ASSERT_NE(p40.held, nullptr);
  EXPECT_NEAR(xOf(p40), Vec3(0.2, 0, 1).normalized().x(), 1e-12);
  EXPECT_EQ(p40.age, 7ms);
  EXPECT_FALSE(p40.held->sunElevation.has_value());
  const LightHold::Pick p50 = h.at(at(1050ms));  // 1050 + 20 ≥ 1066: the younger frame counts, age negative
  ASSERT_NE(p50.held, nullptr);
  EXPECT_EQ(p50.age, -16ms);
  ASSERT_TRUE(p50.held->sunElevation.has_value());
  EXPECT_DOUBLE_EQ(*p50.held->sunElevation, 0.5);
  EXPECT_EQ(h.newest(), at(1066ms));
  EXPECT_TRUE(h.covers(at(1040ms)));
  EXPECT_FALSE(h.covers(at(1050ms)));  // a front frame up to 1070 could still change the answer
}

TEST(LightHold, AMissedFaceKeepsTheLightForTheHoldAndNoLonger) {
  LightHold h({.hold = 100ms, .tolerance = 0ms, .capacity = 300});
  h.push(at(1000ms), true, lightFrom(0.4), std::nullopt);
  for (int i = 1; i <= 10; ++i) h.push(at(1000ms + i * 33ms), false, LightEstimate{}, std::nullopt);  // no face
  EXPECT_EQ(h.size(), 1u);
  EXPECT_EQ(h.newest(), at(1330ms));
  const LightHold::Pick held = h.at(at(1100ms));  // exactly the hold: still lit
  ASSERT_NE(held.held, nullptr);
  EXPECT_EQ(held.age, 100ms);
  const LightHold::Pick gone = h.at(at(1101ms));
  EXPECT_EQ(gone.held, nullptr);
  EXPECT_STREQ(gone.why, "no face light for longer than the hold");
  EXPECT_EQ(gone.age, 101ms);
  // The face back: lit again from its new frame.
  h.push(at(1400ms), true, lightFrom(-0.4), std::nullopt);
  ASSERT_NE(h.at(at(1410ms)).held, nullptr);
  EXPECT_LT(xOf(h.at(at(1410ms))), 0);
}

TEST(LightHold, AFaceTheEstimatorCouldNotReadIsAMissedFaceButADiffuseReadingIsAReading) {
  LightHold h({.hold = 2s, .tolerance = 0ms, .capacity = 300});
  h.push(at(1000ms), true, lightFrom(0.4), std::nullopt);
  LightEstimate failed;  // valid false: e.g. too few usable pixels
  failed.failure = "too few pixels";
  h.push(at(1033ms), true, failed, std::nullopt);
  EXPECT_EQ(h.size(), 1u);
  const LightHold::Pick p = h.at(at(1040ms));
  ASSERT_NE(p.held, nullptr);
  EXPECT_EQ(p.age, 40ms);  // the 1000 ms reading still stands
  LightEstimate diffuse = lightFrom(0);
  diffuse.overcast = true;
  h.push(at(1066ms), true, diffuse, std::nullopt);
  ASSERT_NE(h.at(at(1070ms)).held, nullptr);
  EXPECT_TRUE(h.at(at(1070ms)).held->light.overcast);  // the back path draws it under the overcast sky
}

TEST(LightHold, AStampGoingBackForgetsWhatWasHeldAndTheCapacityBoundsIt) {
  LightHold h({.hold = 2s, .tolerance = 20ms, .capacity = 3});
  for (int i = 0; i < 5; ++i) h.push(at(1s + i * 10ms), true, lightFrom(0.1 * i), std::nullopt);
  EXPECT_EQ(h.size(), 3u);                   // the oldest two went first
  EXPECT_EQ(h.at(at(995ms)).held, nullptr);  // 1000 and 1010 are gone: what is left is younger than 995 + 20
  h.push(at(500ms), true, lightFrom(0.9), std::nullopt);  // a replay restarted
  EXPECT_EQ(h.size(), 1u);
  EXPECT_EQ(h.newest(), at(500ms));
  const LightHold::Pick p = h.at(at(1040ms));  // the 1.04 s light is gone: the restarted stream's is the newest
  ASSERT_NE(p.held, nullptr);
  EXPECT_EQ(p.age, 540ms);
  EXPECT_NEAR(xOf(p), Vec3(0.9, 0, 1).normalized().x(), 1e-12);
}

TEST(LightHold, TheEphemerisElevationComesOnlyWithALightTheFusionFoundToBeTheSun) {
  LightHold h;
  FrontResult r;
  r.stamp = at(1s);
  r.faceFound = true;
  r.front = lightFrom(0);
  r.sun = geo::SunFusionResult{};
  r.sun->astronomical = Vec3(0, 1, 1).normalized();  // 45° up, north
  r.sun->verdict = geo::SunVerdict::OtherLight;
  h.push(r);
  ASSERT_NE(h.at(at(1s)).held, nullptr);
  EXPECT_FALSE(h.at(at(1s)).held->sunElevation.has_value());
  r.stamp = at(2s);
  r.sun->verdict = geo::SunVerdict::Agrees;
  h.push(r);
  ASSERT_TRUE(h.at(at(2s)).held->sunElevation.has_value());
  EXPECT_NEAR(radToDeg(*h.at(at(2s)).held->sunElevation), 45.0, 1e-9);
  r.stamp = at(3s);
  r.faceFound = false;  // a frame without a face holds nothing, whatever else it carries
  h.push(r);
  EXPECT_EQ(h.size(), 2u);
  EXPECT_EQ(h.newest(), at(3s));
}

TEST(LightHold, AWorldFixedLightTurnsInTheCameraAsTheDeviceTurnsAndACommonHeadingErrorCancels) {
  const Quat R0(Eigen::AngleAxisd(0.7, Vec3(0.3, -0.5, 0.8).normalized()));
  const Quat R1 = Quat(Eigen::AngleAxisd(degToRad(35), Vec3::UnitZ())) * R0;  // the device turned about up
  const Mat3 rdc = Vec3(-1, -1, 1).asDiagonal();                              // the devkit's front mount
  const Vec3 world = Vec3(0.2, 0.9, 0.4).normalized();                        // a light fixed in ENU
  const Vec3 then = rdc.transpose() * R0.toRotationMatrix().transpose() * world;
  const Vec3 now = rdc.transpose() * R1.toRotationMatrix().transpose() * world;
  const Mat3 m = cameraTurnBetween(R0, R1, rdc);
  EXPECT_LT((m * then - now).norm(), 1e-12);
  EXPECT_NEAR(radToDeg(Eigen::AngleAxisd(m).angle()), 35.0, 1e-9);
  EXPECT_LT((cameraTurnBetween(R0, R0, rdc) - Mat3::Identity()).norm(), 1e-12);
  // An AHRS heading off by 20° at both stamps (the compass not yet checked) changes nothing: only the relative
  // rotation enters.
  const Quat yawError(Eigen::AngleAxisd(degToRad(20), Vec3::UnitZ()));
  EXPECT_LT((cameraTurnBetween(yawError * R0, yawError * R1, rdc) - m).norm(), 1e-12);
  // Unnormalised quaternions (as a filter may hand them over) give the same turn.
  EXPECT_LT((cameraTurnBetween(Quat(R0.coeffs() * 2.0), R1, rdc) - m).norm(), 1e-12);
}

TEST(LightHold, ADiffuseReadingAfterADirectionalOneIsHeldOnlyOnceItLasts) {
  // What a tracker gives for the few frames after the face has gone (until its next detection): the background read
  // as diffuse. The sun the user had stands; readings that stay diffuse for diffuseAfter (a cloud) replace it.
  LightHold h({.hold = 2s, .tolerance = 0ms, .capacity = 300, .diffuseAfter = 350ms, .minConfidence = 0.3});
  LightEstimate sun = lightFrom(0.4);
  sun.lights.front().confidence = 0.9;
  h.push(at(1000ms), true, sun, std::nullopt);
  LightEstimate diffuse = lightFrom(0);
  diffuse.overcast = true;
  LightEstimate unsure = lightFrom(-0.4);
  unsure.lights.front().confidence = 0.1;
  for (int k = 1; k <= 10; ++k) h.push(at(1000ms + k * 33ms), true, k % 2 ? diffuse : unsure, std::nullopt);
  const LightHold::Pick during = h.at(at(1330ms));  // 300 ms of diffuse readings: not yet
  ASSERT_NE(during.held, nullptr);
  EXPECT_FALSE(during.held->light.overcast);
  EXPECT_DOUBLE_EQ(xOf(during), sun.lights.front().direction.x());
  EXPECT_EQ(during.age, 330ms);
  h.push(at(1033ms + 350ms), true, diffuse, std::nullopt);  // 350 ms after the first diffuse one: held
  const LightHold::Pick after = h.at(at(1400ms));
  ASSERT_NE(after.held, nullptr);
  EXPECT_TRUE(after.held->light.overcast);
  h.push(at(1420ms), true, unsure, std::nullopt);  // diffuse after diffuse: at once
  EXPECT_EQ(h.at(at(1420ms)).held->stamp, at(1420ms));
  // A directional reading ends the run; the next diffuse one starts a new wait.
  h.push(at(1450ms), true, sun, std::nullopt);
  h.push(at(1480ms), true, diffuse, std::nullopt);
  EXPECT_EQ(h.at(at(1480ms)).held->stamp, at(1450ms));
  // diffuseAfter 0: every reading at once (the behaviour before the rule).
  LightHold now({.hold = 2s, .tolerance = 0ms, .capacity = 300, .diffuseAfter = 0ms, .minConfidence = 0.3});
  now.push(at(1000ms), true, sun, std::nullopt);
  now.push(at(1033ms), true, diffuse, std::nullopt);
  EXPECT_TRUE(now.at(at(1033ms)).held->light.overcast);
}

// The ephemeris's sun offered with a face reading (FrontResult::ephemerisSunFront) is held with a diffuse reading
// only: under a tarp the back path may draw it (BackFrame::shadedSunFront); a directional reading's own light is drawn.
TEST(LightHold, TheEphemerisSunIsHeldWithADiffuseReadingOnly) {
  LightHold h({.hold = 2s, .tolerance = 0ms, .capacity = 300, .diffuseAfter = 0ms});
  FrontResult r;
  r.faceFound = true;
  r.stamp = at(1000ms);
  r.front = lightFrom(0.1);
  r.front.lights.front().confidence = 0.9;  // directional
  r.ephemerisSunFront = Vec3(0, -0.5, 1).normalized();
  h.push(r);
  ASSERT_NE(h.at(at(1000ms)).held, nullptr);
  EXPECT_FALSE(h.at(at(1000ms)).held->shadedSun.has_value());
  r.stamp = at(1033ms);
  r.front.overcast = true;
  h.push(r);
  const LightHold::Pick p = h.at(at(1033ms));
  ASSERT_NE(p.held, nullptr);
  ASSERT_TRUE(p.held->shadedSun.has_value());
  EXPECT_LT((*p.held->shadedSun - *r.ephemerisSunFront).norm(), 1e-12);
}
