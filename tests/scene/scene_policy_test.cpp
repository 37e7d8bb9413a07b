// The scene policy's decisions, one test per kind of scene (docs/scene-policy.md's rows): what each leaves out, and
// that the policy off leaves out nothing.
#include "facelight/scene/scene_policy.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

using namespace facelight::scene;

namespace {

bool leaves(const std::vector<std::string>& out, const std::string& what) {
  return std::any_of(out.begin(), out.end(), [&](const std::string& s) { return s.rfind(what, 0) == 0; });
}

BackFacts sunny() {
  BackFacts f;
  f.marker = true;
  f.light = BackLight::Sun;
  f.lightKindChanged = false;
  f.lightMoved_deg = 2.0;
  return f;
}

}  // namespace

TEST(ScenePolicy, ClearSunMovingDrawsEverything) {
  const BackPlan p = planBack(sunny(), {});
  EXPECT_TRUE(p.drawFind && p.sun && p.sunShadow && p.reprojectSky && p.reuseShadowMap);
  EXPECT_TRUE(p.leftOut.empty());
}

TEST(ScenePolicy, ASteadySunLeavesOutTheSkyProjectionAndTheShadowRedraw) {
  BackFacts f = sunny();
  f.lightMoved_deg = 0.3;
  const BackPlan p = planBack(f, {});
  EXPECT_FALSE(p.reprojectSky);
  EXPECT_TRUE(p.sun && p.sunShadow && p.reuseShadowMap);
  EXPECT_TRUE(leaves(p.leftOut, "sky projection"));
  EXPECT_TRUE(leaves(p.leftOut, "shadow map redraw"));
  // At the threshold it is still steady; past it, or a NaN angle, re-projects.
  f.lightMoved_deg = 0.5;
  EXPECT_FALSE(planBack(f, {}).reprojectSky);
  f.lightMoved_deg = 0.51;
  EXPECT_TRUE(planBack(f, {}).reprojectSky);
  f.lightMoved_deg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(planBack(f, {}).reprojectSky);
}

TEST(ScenePolicy, OvercastShadeAndNightLeaveOutTheSunAndItsShadowPass) {
  BackFacts f = sunny();
  f.light = BackLight::Diffuse;
  f.lightKindChanged = true;  // the cloud came: re-project once
  BackPlan p = planBack(f, {});
  EXPECT_FALSE(p.sun || p.sunShadow);
  EXPECT_TRUE(p.reprojectSky);
  EXPECT_TRUE(leaves(p.leftOut, "sun") && leaves(p.leftOut, "shadow pass"));
  f.lightKindChanged = false;  // still overcast: nothing to re-project
  p = planBack(f, {});
  EXPECT_FALSE(p.reprojectSky);
  EXPECT_TRUE(leaves(p.leftOut, "sky projection"));
  EXPECT_FALSE(leaves(p.leftOut, "shadow map redraw"));  // there is no shadow map to keep
}

TEST(ScenePolicy, NoMarkerLeavesOutTheFindTheSkyAndTheShadows) {
  BackFacts f = sunny();
  f.marker = false;
  const BackPlan p = planBack(f, {});
  EXPECT_FALSE(p.drawFind || p.sun || p.sunShadow || p.reprojectSky);
  EXPECT_TRUE(leaves(p.leftOut, "find") && leaves(p.leftOut, "shadow pass") && leaves(p.leftOut, "sky projection"));
}

TEST(ScenePolicy, NoFaceLightIsTheOvercastSky) {
  BackFacts f = sunny();
  f.light = BackLight::None;
  const BackPlan p = planBack(f, {});
  EXPECT_TRUE(p.drawFind);
  EXPECT_FALSE(p.sun || p.sunShadow);
}

TEST(ScenePolicy, HeldStillDetectsTheFaceLessOftenTurningFastMoreOften) {
  FrontFacts f;
  f.faceTracked = true;
  f.turnRate_dps = 1.0;
  FrontPlan p = planFront(f, {});
  EXPECT_EQ(p.detectEvery, 30);
  EXPECT_TRUE(leaves(p.leftOut, "face detection"));
  f.faceTracked = false;  // no face to track: keep looking at the usual cadence
  EXPECT_EQ(planFront(f, {}).detectEvery, 10);
  f.faceTracked = true;
  f.turnRate_dps = 40.0;
  EXPECT_EQ(planFront(f, {}).detectEvery, 10);
  f.turnRate_dps = 120.0;
  p = planFront(f, {});
  EXPECT_EQ(p.detectEvery, 5);
  EXPECT_TRUE(p.leftOut.empty());
  f.turnRate_dps.reset();  // no IMU: the usual cadence
  EXPECT_EQ(planFront(f, {}).detectEvery, 10);
  f.turnRate_dps = std::numeric_limits<double>::infinity();
  EXPECT_EQ(planFront(f, {}).detectEvery, 10);
}

TEST(ScenePolicy, OffKeepsEverythingInEveryScene) {
  ScenePolicySettings off;
  off.enabled = false;
  for (bool marker : {false, true})
    for (BackLight l : {BackLight::None, BackLight::Diffuse, BackLight::Sun}) {
      BackFacts f;
      f.marker = marker;
      f.light = l;
      f.lightKindChanged = false;
      f.lightMoved_deg = 0;
      const BackPlan p = planBack(f, off);
      EXPECT_TRUE(p.drawFind && p.reprojectSky);
      EXPECT_FALSE(p.reuseShadowMap);
      EXPECT_TRUE(p.leftOut.empty());
    }
  FrontFacts still;
  still.turnRate_dps = 0.0;
  still.faceTracked = true;
  EXPECT_EQ(planFront(still, off).detectEvery, 10);
}

TEST(ScenePolicy, SettingsAreChecked) {
  EXPECT_FALSE(validate({}));
  ScenePolicySettings s;
  s.relightAbove_deg = std::nan("");
  EXPECT_TRUE(validate(s));
  s = {};
  s.still_dps = 100;
  EXPECT_TRUE(validate(s));
  s = {};
  s.detectEveryStill = 0;
  EXPECT_TRUE(validate(s));
}
