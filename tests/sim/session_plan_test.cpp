// The field session's script (firmware/sim/session_plan.hpp) against oracles: the device's frames as the board
// defines them, rates and accelerations against finite differences of the pose, the segments scaled with the
// session, the weather per scenario, determinism.
#include "session_plan.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "session.hpp"

using namespace facelight;
using namespace facelight::sim;

namespace {

SessionPlan plan(Scenario s = Scenario::Clear, double seconds = 30) {
  SessionOptions o;
  o.scenario = s;
  o.seconds = seconds;
  SessionPlan p(o, Timestamp{std::chrono::seconds(1000)});
  p.setStartHeading(degToRad(70));
  return p;
}

}  // namespace

TEST(SessionPlan, DeviceOrientationPointsTheBackCameraAtTheHeadingAndBelowTheHorizon) {
  // Back camera looks along −z_device; screen up is +y_device.
  for (double heading : {0.0, 0.7, 2.5, -1.2})
    for (double tilt : {0.0, degToRad(35), degToRad(70)}) {
      const Quat q = SessionPlan::deviceOrientation(heading, tilt, 0.0);
      const Vec3 back = q * Vec3(0, 0, -1);
      EXPECT_NEAR(elevationFromEnu(back), -tilt, 1e-12);
      if (tilt < degToRad(80)) {
        double az = std::atan2(back.x(), back.y());
        EXPECT_NEAR(std::remainder(az - heading, 2 * kPi), 0.0, 1e-12);
      }
      // The screen's x stays level without roll.
      EXPECT_NEAR((q * Vec3::UnitX()).z(), 0.0, 1e-12);
      EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    }
}

TEST(SessionPlan, RateIsTheDerivativeOfTheOrientation) {
  const SessionPlan p = plan();
  for (double t : {1.0, 6.0, 9.5, 15.2, 20.1, 26.7}) {
    const PlanState s = p.at(t);
    // Integrate the body rate over a short step: q(t + dt) ≈ q(t) · exp(ω dt / 2).
    constexpr double dt = 1e-4;
    const Vec3 w = s.motion.omega_device_radps;
    const Quat step(Eigen::AngleAxisd(w.norm() * dt, w.norm() > 0 ? w.normalized() : Vec3::UnitX()));
    const Quat predicted = s.motion.q_world_device * step;
    const Quat actual = p.at(t + dt).motion.q_world_device;
    EXPECT_LT(predicted.angularDistance(actual), 1e-6) << "t = " << t;
  }
  // The slow turn is about world up at ≤ 60°/s peak (36°/s mean over 10 s).
  double peak = 0;
  for (double t = 4; t < 14; t += 0.05) peak = std::max(peak, p.at(t).motion.omega_device_radps.norm());
  EXPECT_GT(radToDeg(peak), 36);
  EXPECT_LT(radToDeg(peak), 90);
}

TEST(SessionPlan, AccelerationIsTheSecondDerivativeOfThePosition) {
  const SessionPlan p = plan();
  for (double t : {2.0, 19.3, 20.6, 22.0}) {
    constexpr double h = 1e-2;
    const Vec3 fd = (p.at(t + h).position_world - 2 * p.at(t).position_world + p.at(t - h).position_world) / (h * h);
    EXPECT_LT((fd - p.at(t).motion.accel_world_mps2).norm(), 0.02) << "t = " << t;
  }
  EXPECT_LT(p.at(2.0).motion.accel_world_mps2.norm(), 1e-6);  // standing still
  EXPECT_GT(p.at(20.4).motion.accel_world_mps2.norm(), 0.1);  // walking
}

TEST(SessionPlan, TheMarkerIsAheadAtTheStartAndTheHeadBehindTheScreen) {
  const SessionPlan p = plan();
  const PlanState s = p.at(0.5);
  // The back camera's optical axis meets the ground near the marker (world origin).
  const Vec3 o = s.position_world, d = s.motion.q_world_device * Vec3(0, 0, -1);
  const Vec3 hit = o + d * (-o.z() / d.z());
  EXPECT_LT(hit.head<2>().norm(), 0.5);
  EXPECT_NEAR(o.z(), 1.3, 0.05);
  // The head is 0.4 m from the screen, towards the user.
  const Vec3 head = p.headPosition(s);
  EXPECT_NEAR((head - o).norm(), 0.40, 1e-12);
  EXPECT_GT((s.motion.q_world_device.conjugate() * (head - o)).z(), 0.39);
}

TEST(SessionPlan, SegmentsAndEventsScaleWithTheSession) {
  for (double seconds : {10.0, 30.0, 90.0}) {
    const SessionPlan p = plan(Scenario::PassingCloud, seconds);
    ASSERT_EQ(p.motionSegments().size(), 7u);
    EXPECT_DOUBLE_EQ(p.motionSegments().back().end_s, seconds);
    EXPECT_EQ(p.at(seconds * 9.0 / 30).motionSegment, "turning");
    EXPECT_EQ(p.at(seconds * 15.0 / 30).motionSegment, "tilting");
    EXPECT_EQ(p.at(seconds * 16.0 / 30).weather, "cloud");
    EXPECT_EQ(p.at(seconds * 9.0 / 30).weather, "clear");
    EXPECT_FALSE(p.at(seconds * 24.0 / 30).faceInView);
    EXPECT_TRUE(p.at(seconds * 26.0 / 30).faceInView);
    bool cloudStart = false;
    for (const auto& e : p.events()) cloudStart |= e.event == "cloud-start" && std::abs(e.t_s - seconds / 3) < 1e-9;
    EXPECT_TRUE(cloudStart);
  }
  EXPECT_TRUE(plan(Scenario::Shade).at(15).shaded);
  EXPECT_FALSE(plan(Scenario::Clear).at(15).shaded);
  EXPECT_EQ(plan(Scenario::Night).at(1).weather, "night");
  EXPECT_TRUE(plan(Scenario::Lamp).lampPosition().has_value());
  EXPECT_FALSE(plan(Scenario::Clear).lampPosition().has_value());
}

TEST(SessionPlan, IsAPureFunctionOfTime) {
  const SessionPlan a = plan(), b = plan();
  for (double t : {0.0, 7.77, 21.3, 29.9}) {
    const PlanState x = a.at(t), y = b.at(t);
    EXPECT_EQ(x.motion.q_world_device.coeffs(), y.motion.q_world_device.coeffs());
    EXPECT_EQ(x.position_world, y.position_world);
    EXPECT_EQ(x.R_cam_head.coeffs(), y.R_cam_head.coeffs());
    EXPECT_EQ(a.at(t).motion.mag_world_uT, x.motion.mag_world_uT);
  }
}

TEST(SessionPlan, ScenarioNamesRoundTripAndUnknownOnesAreRefused) {
  for (Scenario s :
       {Scenario::Clear, Scenario::PassingCloud, Scenario::LowSun, Scenario::Shade, Scenario::Lamp, Scenario::Night}) {
    auto p = parseScenario(scenarioName(s));
    ASSERT_TRUE(p);
    EXPECT_EQ(*p, s);
  }
  auto bad = parseScenario("fog");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("fog"), std::string::npos);
}

// The session's hash covers the skin's tilt (a different skin is a different session) and leaves the default's as it
// was without one (sessions kept by their hash stay valid).
TEST(SessionHash, TheSkinTiltIsPartOfTheSessionAndTheDefaultIsUnchanged) {
  GenerateOptions o;
  o.data = "data";
  o.subject = "yaleB01";
  const std::string plain = sessionHash(o, "board");
  o.skinTilt = 0.15;
  const std::string redder = sessionHash(o, "board");
  EXPECT_NE(plain, redder);
  o.skinTilt = -0.15;
  EXPECT_NE(sessionHash(o, "board"), redder);
  o.skinTilt = 0;
  EXPECT_EQ(sessionHash(o, "board"), plain);
}
