#include "session_plan.hpp"

#include <algorithm>
#include <cmath>

#include "facelight/motion/synthetic.hpp"

namespace facelight::sim {
namespace {

// 0 → 1 with zero first and second derivatives at both ends (Perlin's smootherstep), clamped outside [0, 1].
double ease(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (u * (u * 6 - 15) + 10);
}
Vec3 forward(double heading) { return {std::sin(heading), std::cos(heading), 0}; }
Vec3 right(double heading) { return {std::cos(heading), -std::sin(heading), 0}; }

constexpr double kTilt = degToRad(35);
constexpr double kDeviceHeight_m = 1.3;
constexpr double kArm_m = 0.35;   // the device held this far in front of the body's axis
constexpr double kHead_m = 0.40;  // the face this far from the screen

// Where the device stands at the start, horizontally: its back camera's axis meets the ground at the marker.
Vec3 startDevice(double heading0) { return -(kDeviceHeight_m / std::tan(kTilt)) * forward(heading0); }

}  // namespace

const char* scenarioName(Scenario s) {
  switch (s) {
    case Scenario::Clear: return "clear";
    case Scenario::PassingCloud: return "passing-cloud";
    case Scenario::LowSun: return "low-sun";
    case Scenario::Shade: return "shade";
    case Scenario::Lamp: return "lamp";
    case Scenario::Night: return "night";
  }
  return "?";
}

Result<Scenario> parseScenario(const std::string& name) {
  for (Scenario s :
       {Scenario::Clear, Scenario::PassingCloud, Scenario::LowSun, Scenario::Shade, Scenario::Lamp, Scenario::Night})
    if (name == scenarioName(s)) return s;
  return Error{"unknown scenario '" + name + "' (clear, passing-cloud, low-sun, shade, lamp, night)"};
}

geo::CivilTime defaultUtc(Scenario s, double longitude_deg) {
  // Hours after the local solar noon (≈ 12 h − longitude/15 h UTC) on 2026-09-15: at 38° N the sun is then at about
  // 41° (clear: 2.5 h before noon), 8° (low-sun: 5.45 h after), 2° (lamp: 6 h after) and below the horizon (night).
  double offset_h = -2.5;
  if (s == Scenario::LowSun) offset_h = 5.45;
  if (s == Scenario::Lamp) offset_h = 6.0;
  if (s == Scenario::Night) offset_h = 9.0;
  double h = 12.0 - longitude_deg / 15.0 + offset_h;
  int day = 15;
  while (h < 0) h += 24, --day;
  while (h >= 24) h -= 24, ++day;
  const int secs = static_cast<int>(std::lround(h * 3600.0));
  return geo::CivilTime{2026, 9, day, secs / 3600, (secs / 60) % 60, static_cast<double>(secs % 60)};
}

SessionPlan::SessionPlan(const SessionOptions& options, Timestamp start) : o_(options), start_(start) {
  auto seg = [&](std::vector<Segment>& v, const char* name, double a, double b) {
    v.push_back({name, scaled(a), scaled(b)});
  };
  seg(motion_, "still", 0, 4);
  seg(motion_, "turning", 4, 14);
  seg(motion_, "tilting", 14, 18);
  seg(motion_, "walking", 18, 23);
  seg(motion_, "still", 23, 26);
  seg(motion_, "shake", 26, 27.5);
  seg(motion_, "still", 27.5, 30);
  events_.push_back({"face-lost", scaled(23.5)});
  events_.push_back({"face-back", scaled(25.5)});
  if (o_.scenario == Scenario::PassingCloud) {
    seg(weather_, "cloud", 10, 18);
    events_.push_back({"cloud-start", scaled(10)});
    events_.push_back({"cloud-end", scaled(18)});
  } else if (o_.scenario == Scenario::Shade) {
    seg(weather_, "shade", 12, 20);
    events_.push_back({"shade-start", scaled(12)});
    events_.push_back({"shade-end", scaled(20)});
  }
  std::sort(events_.begin(), events_.end(), [](const SessionEvent& a, const SessionEvent& b) { return a.t_s < b.t_s; });
}

Timestamp SessionPlan::end() const {
  return start_ + Duration(static_cast<std::int64_t>(std::llround(o_.seconds * 1e9)));
}

Quat SessionPlan::deviceOrientation(double heading, double tilt, double roll) {
  Mat3 r0;
  r0.col(0) = Vec3(1, 0, 0);   // device x: east
  r0.col(1) = Vec3(0, 0, 1);   // device y: up
  r0.col(2) = Vec3(0, -1, 0);  // device z: towards the user, south (the back camera, −z, looks north)
  const Quat q = Quat(Eigen::AngleAxisd(-heading, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(-tilt, Vec3::UnitX())) *
                 Quat(r0) * Quat(Eigen::AngleAxisd(roll, Vec3::UnitZ()));
  return q.normalized();
}

SessionPlan::Pose SessionPlan::poseAt(double t) const {
  const double u = t * 30.0 / o_.seconds;  // the 30-s timeline
  double heading = heading0_ + 2 * kPi * ease((u - 4) / 10);
  double tilt = kTilt, roll = degToRad(2) * std::sin(2 * kPi * t / 7.3);
  // Tilting: down at the trench, up, back.
  if (u >= 14 && u < 18) {
    const double a = (u - 14) / 4;
    const double keys[] = {kTilt, degToRad(70), degToRad(20), kTilt};
    const double k = a * 3;
    const int i = std::min(2, static_cast<int>(k));
    tilt = keys[i] + (keys[i + 1] - keys[i]) * ease(k - i);
  }
  Vec3 p = startDevice(heading0_) - kArm_m * forward(heading0_);  // the body's axis
  double lateral = 0, bounce = 0;
  if (u >= 18 && u < 23) {
    const double w = std::sin(kPi * (u - 18) / 5);
    lateral = 0.6 * w * w;                                     // a step aside along the trench and back
    bounce = 0.02 * w * std::sin(2 * kPi * 2.0 * t);           // 2 Hz
    heading += degToRad(8) * w * std::sin(2 * kPi * 0.4 * t);  // wander
    roll += degToRad(3) * w * std::sin(2 * kPi * 1.0 * t);     // sway
  }
  Quat shake = Quat::Identity();
  if (u >= 26 && u < 27.5) {
    const double w = std::sin(kPi * (u - 26) / 1.5);
    shake = Quat(Eigen::AngleAxisd(degToRad(15) * w * std::sin(2 * kPi * 3.0 * t), Vec3::UnitY()));
  }
  p += kArm_m * forward(heading) + lateral * right(heading0_) + Vec3(0, 0, kDeviceHeight_m + bounce);
  return {(deviceOrientation(heading, tilt, roll) * shake).normalized(), p};
}

PlanState SessionPlan::at(double t) const {
  PlanState s;
  const Pose pose = poseAt(t);
  s.motion.q_world_device = pose.q;
  s.position_world = pose.p;
  // Body rate from the orientation's derivative (central difference, h = 10 µs: error ~1e-7 rad/s), as FieldWalk.
  constexpr double h = 1e-5;
  const Quat qm = poseAt(t - h).q, qp = poseAt(t + h).q;
  Quat dq = qm.conjugate() * qp;
  if (dq.w() < 0) dq.coeffs() = -dq.coeffs();
  const Eigen::AngleAxisd aa(dq);
  s.motion.omega_device_radps = aa.axis() * (aa.angle() / (2 * h));
  // Linear acceleration from the position's second difference (h = 1 ms: truncation ~1e-6 m/s², rounding ~1e-9).
  constexpr double ha = 1e-3;
  s.motion.accel_world_mps2 = (poseAt(t + ha).p - 2 * pose.p + poseAt(t - ha).p) / (ha * ha);
  // The Earth's field (Athens: 45 µT, dip 53°) and a steel tool passing close to the unit at t ≈ 20 s (of 30).
  const double u = t * 30.0 / o_.seconds;
  const Vec3 tool = Vec3(0.5, -0.3, 0.8).normalized() * 25.0 * std::exp(-std::pow((u - 20) / 0.6, 2));
  s.motion.mag_world_uT = motion::earthField_uT(45, degToRad(53), degToRad(o_.magneticDeclination_deg)) + tool;

  // The head against the device: small slow movements, and the face out of the picture while the user looks away.
  s.R_cam_head = (Quat(Eigen::AngleAxisd(degToRad(8) * std::sin(2 * kPi * t / 6.1), Vec3::UnitY())) *
                  Quat(Eigen::AngleAxisd(degToRad(6) * std::sin(2 * kPi * t / 4.3 + 1), Vec3::UnitX())) *
                  Quat(Eigen::AngleAxisd(degToRad(4) * std::sin(2 * kPi * t / 7.7 + 2), Vec3::UnitZ())))
                     .normalized();
  s.faceOffset_px = Vec2(25 * std::sin(2 * kPi * t / 5.3), 15 * std::sin(2 * kPi * t / 3.7 + 0.5));
  s.faceInView = !(u >= 23.5 && u < 25.5);

  for (const Segment& m : motion_)
    if (t >= m.start_s && t < m.end_s) s.motionSegment = m.name;
  if (s.motionSegment.empty()) s.motionSegment = motion_.back().name;
  s.weather = o_.scenario == Scenario::Night ? "night" : "clear";
  for (const Segment& w : weather_)
    if (t >= w.start_s && t < w.end_s) s.weather = w.name;
  s.cloud = s.weather == "cloud" ? 1.0 : 0.0;
  s.shaded = s.weather == "shade";
  return s;
}

std::optional<Vec3> SessionPlan::lampPosition() const {
  if (o_.scenario != Scenario::Lamp) return std::nullopt;
  // On a stand 1.8 m high, beside the trench: 1.4 m to the user's right and 0.6 m ahead of the device.
  return startDevice(heading0_) + 1.4 * right(heading0_) + 0.6 * forward(heading0_) + Vec3(0, 0, 1.8);
}

Vec3 SessionPlan::headPosition(const PlanState& s) const {
  return s.position_world + s.motion.q_world_device * Vec3(0, 0, kHead_m);
}

}  // namespace facelight::sim
