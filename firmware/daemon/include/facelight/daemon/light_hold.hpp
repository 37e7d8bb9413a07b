#pragma once
// Which front estimate a back frame is drawn under, paired by stamp (DESIGN.md §4: pair by stamp, never by
// "latest"). The two cameras run unsynchronised on their own threads, so the render thread asks for the light *at
// the back frame's stamp*: the newest front frame whose face gave an estimate, stamped no later than the back frame
// (plus a small tolerance: the cameras' exposures are not aligned), and no older than the hold. A face missed for a
// moment (a blink of the detector, a hand in front of the lens, a frame the estimator could not read) keeps the sun
// where it was; an estimate that reads the light as diffuse or unsure is a reading, and is held like any other once it
// has lasted LightHoldSettings::diffuseAfter (a face just gone, still tracked, reads diffuse for a few frames); a user
// gone for longer than the hold leaves the overcast sky, never a light from minutes ago. In a replay the pairing makes
// the picture independent of how fast each thread happened to run (the daemon also waits for the front to pass the back
// frame's stamp). The light is held in the front camera's frame, so when the IMU knows the device's orientation at both
// stamps the daemon turns it by the device's own rotation in between (cameraTurnBetween): a user turning the unit at
// 90°/s would otherwise carry a 33 ms old light 3° off, and a light held for the whole 2 s anywhere.
//
// Pure: no clocks, no threads (the daemon holds one under its state mutex).
#include <cstddef>
#include <deque>
#include <optional>

#include "facelight/core/conventions.hpp"
#include "facelight/core/light_estimate.hpp"

namespace facelight::daemon {

struct FrontResult;

struct LightHoldSettings {
  /// How long the last face light lights the back frames after the face was last seen.
  Duration hold = std::chrono::seconds(2);
  /// A front frame this much younger than the back frame still counts as its light (unaligned exposures).
  Duration tolerance = std::chrono::milliseconds(20);
  /// Face estimates kept (the oldest go first); 10 s at 30 fps covers a back camera lagging the front.
  std::size_t capacity = 300;
  /// A diffuse reading (overcast, no light, or its strongest below minConfidence: what the back path draws under the
  /// overcast sky) after a directional one is held only once the readings have stayed diffuse this long. The frames
  /// a tracker still "tracks" after the face has gone (until its next detection: up to detectEvery − 1 = 9 frames,
  /// 0.3 s) read the background as diffuse and would otherwise put out the sun the user just had, 2 s before the
  /// hold would; a cloud or a tarp still shows within this. 0: every reading at once.
  Duration diffuseAfter = std::chrono::milliseconds(350);
  double minConfidence = 0.3;  ///< as BackPathSettings::minConfidence
};

/// One front frame whose face gave an estimate: its light (front-camera frame, `valid`) and, when the sun fusion
/// found that light to be the sun, the ephemeris's elevation (radians).
struct HeldLight {
  Timestamp stamp;
  LightEstimate light;
  std::optional<double> sunElevation;
  /// A diffuse reading's ephemeris sun (FrontResult::ephemerisSunFront, front camera): the face may be shaded while
  /// the ground is not.
  std::optional<Vec3> shadedSun;
};

/// The turn a light fixed in the world makes in a camera rigidly mounted on the device, from the device's
/// orientation `then` (the held light's stamp) to `now` (the back frame's): d_cam(now) = M·d_cam(then) with
/// M = R_dcᵀ·R_wd(now)ᵀ·R_wd(then)·R_dc (R_dc = R_device_camera, R_wd = R_world_device). Only the relative
/// rotation enters, so the AHRS's slow heading drift cancels over a hold of seconds.
[[nodiscard]] Mat3 cameraTurnBetween(const Quat& R_world_device_then, const Quat& R_world_device_now,
                                     const Mat3& R_device_camera);

class LightHold {
 public:
  explicit LightHold(LightHoldSettings s = {}) : s_(s) {}

  /// Every front result, in stamp order; only a face with a valid estimate is held. A stamp earlier than the newest (a
  /// replay restarted, a clock stepped) forgets what was held: pairing across the jump would be meaningless.
  void push(const FrontResult& r);
  /// `shadedSun`: kept with a diffuse reading only (HeldLight::shadedSun).
  void push(Timestamp stamp, bool faceFound, const LightEstimate& light, std::optional<double> sunElevation,
            std::optional<Vec3> shadedSun = std::nullopt);

  struct Pick {
    const HeldLight* held = nullptr;  ///< null: no face light for this frame (see `why`); valid until the next push
    Duration age{0};                  ///< back frame stamp − the held light's stamp (negative within the tolerance)
    const char* why = "";             ///< why there is none (a static string)
  };
  /// The light for a back frame stamped `t`.
  [[nodiscard]] Pick at(Timestamp t) const;

  /// The newest front frame's stamp (with or without a face): the front has been read up to here.
  [[nodiscard]] std::optional<Timestamp> newest() const { return newest_; }
  /// True once the front has read past `t` by the tolerance, so no later front frame can change at(t).
  [[nodiscard]] bool covers(Timestamp t) const { return newest_ && *newest_ > t + s_.tolerance; }
  [[nodiscard]] std::size_t size() const { return held_.size(); }
  [[nodiscard]] const LightHoldSettings& settings() const { return s_; }

 private:
  LightHoldSettings s_;
  std::deque<HeldLight> held_;  // stamp order, valid face estimates only
  std::optional<Timestamp> newest_;
  std::optional<Timestamp> diffuseSince_;  // the first of the diffuse readings since the last directional one
};

}  // namespace facelight::daemon
