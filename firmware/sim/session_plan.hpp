#pragma once
// The script of a simulated field session (docs/field-session.md): a person standing at a trench holds the unit at
// chest height, screen to the face, back camera on the ground ahead where the marker lies. Pure and deterministic:
// every quantity is a function of the session time t (seconds since the first frame) and the options.
//
// Motion (on a 30-s timeline, scaled by seconds / 30 so a shorter session keeps every segment):
//   [0, 4)      still          (back camera 35° below the horizon, towards the marker)
//   [4, 14)     turning        a slow full turn on the spot (36°/s), the marker leaving and coming back
//   [14, 18)    tilting        down at the trench (70°), up (20°) and back (35°)
//   [18, 23)    walking        a step sideways along the trench and back: 2 Hz bounce, sway, a slow heading wander
//   [23, 26)    still          the face leaves the front camera in [23.5, 25.5) (the user looks away)
//   [26, 27.5)  shake          a quick ±15° shake at 3 Hz
//   [27.5, 30)  still
// A steel tool passes near the IMU in [19, 21] (a dipole disturbance of ~25 µT peak). The head moves a little against
// the device throughout (yaw ±8°, pitch ±6°, roll ±4°, and ±25 px in the picture).
//
// Weather per scenario: clear (none), passing-cloud (the sun covered in [10, 18): overcast sky, no shadows),
// shade (the user under a tarp in [12, 20): the sun hidden from the user, the sky and the sunlit ground not), lamp
// (dusk: a work lamp on a stand beside the trench, the low sun too), low-sun and night (the clock is moved).
//
// Frames: the world is ENU with its origin at the marker's centre (the marker frame is the world's, yaw 0). The device
// frame is the board's (x right, y up, z out of the screen towards the user); q_world_device as MotionState's.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/motion_truth.hpp"
#include "facelight/core/result.hpp"
#include "facelight/geo/time.hpp"

namespace facelight::sim {

/// The scenarios of the session (docs/field-session.md).
enum class Scenario { Clear, PassingCloud, LowSun, Shade, Lamp, Night };
[[nodiscard]] const char* scenarioName(Scenario s);
[[nodiscard]] Result<Scenario> parseScenario(const std::string& name);
/// The UTC a scenario uses when none is given (the site's local morning, late afternoon, dusk or night in September).
[[nodiscard]] geo::CivilTime defaultUtc(Scenario s, double longitude_deg);

struct SessionOptions {
  double seconds = 30;
  std::uint64_t seed = 1;
  double latitude_deg = 37.9747;  ///< the Athenian Agora
  double longitude_deg = 23.7223;
  double elevation_m = 70;
  std::optional<geo::CivilTime> utc;  ///< of the first frame; default: defaultUtc(scenario)
  Scenario scenario = Scenario::Clear;
  double magneticDeclination_deg = 5.3;  ///< the site's (the unit assumes 0 until it checks its compass)
  double fps = 30;
  double imuRate_Hz = 225;  ///< the board's
};

struct Segment {
  std::string name;
  double start_s = 0, end_s = 0;
};
struct SessionEvent {
  std::string event;  ///< cloud-start, cloud-end, shade-start, shade-end, face-lost, face-back
  double t_s = 0;
};

/// What the plan says at one instant.
struct PlanState {
  MotionState motion;                  ///< q_world_device, ω, linear acceleration, the magnetic field (world)
  Vec3 position_world{0, 0, 0};        ///< the device's origin, metres (ENU, marker at the origin)
  Quat R_cam_head = Quat::Identity();  ///< the head in the front camera (FaceObservation's convention)
  Vec2 faceOffset_px{0, 0};            ///< the face's centre in the front picture, from the picture's centre
  bool faceInView = true;
  std::string motionSegment;  ///< still, turning, tilting, walking, shake
  std::string weather;        ///< clear, cloud, shade, night
  double cloud = 0;           ///< 0 clear … 1 the sun fully covered (ramps over 1 s at the edges)
  bool shaded = false;        ///< the user under the tarp (the sun hidden from the face only)
};

/// The session's script.
class SessionPlan final : public MotionTrajectory {
 public:
  /// `start` is the stamp of the first frame (the recording's CLOCK_MONOTONIC); t = (stamp − start) in seconds.
  SessionPlan(const SessionOptions& options, Timestamp start);
  [[nodiscard]] PlanState at(double t_s) const;
  [[nodiscard]] MotionState at(Timestamp t) const override { return at(seconds(t)).motion; }
  [[nodiscard]] Timestamp begin() const override { return start_; }
  [[nodiscard]] Timestamp end() const override;
  [[nodiscard]] double seconds(Timestamp t) const { return (t - start_).count() * 1e-9; }
  [[nodiscard]] const std::vector<Segment>& motionSegments() const { return motion_; }
  [[nodiscard]] const std::vector<Segment>& weatherSegments() const { return weather_; }
  [[nodiscard]] const std::vector<SessionEvent>& events() const { return events_; }
  /// The work lamp's position (scenario lamp), ENU metres.
  [[nodiscard]] std::optional<Vec3> lampPosition() const;
  /// The user's head (its centre) in the world: the device's origin + 0.40 m along the device's +z.
  [[nodiscard]] Vec3 headPosition(const PlanState& s) const;
  /// The heading the person faces at the start (radians clockwise from north): chosen from the sun so the face is
  /// lit from the front-side at the start (given to the constructor through `sunAzimuth`).
  void setStartHeading(double heading) { heading0_ = heading; }
  [[nodiscard]] double startHeading() const { return heading0_; }
  [[nodiscard]] const SessionOptions& options() const { return o_; }

  /// The device orientation for a heading (the back camera's azimuth, clockwise from north), a tilt (the back camera
  /// below the horizon) and a roll about the device's z: R_world_device = Rz(−heading) · Rx(−tilt) · R0, R0 the
  /// upright device facing north (x east, y up, z south).
  [[nodiscard]] static Quat deviceOrientation(double heading, double tilt, double roll);

 private:
  struct Pose {
    Quat q;
    Vec3 p;
  };
  [[nodiscard]] Pose poseAt(double t) const;
  [[nodiscard]] double scaled(double t30) const { return t30 * o_.seconds / 30.0; }
  SessionOptions o_;
  Timestamp start_;
  double heading0_ = 0;
  std::vector<Segment> motion_, weather_;
  std::vector<SessionEvent> events_;
};

}  // namespace facelight::sim
