#pragma once
// The front path, one frame at a time (DESIGN.md §1): the face found (dlib HOG every N frames, its 68 landmarks
// tracked between, head pose by weak perspective against the face model's landmark template), the light read from
// its shading (light::ShadingEstimator), turned into the world with the device orientation interpolated to the
// frame's own stamp (geo::FrameChain), and fused with the astronomical sun when the site and the clock are known
// (geo::fuseEstimateWithSite), and the compass checked against the sun over many frames (the unit's light: below).
// No threads, no clocks of its own: the daemon's estimation thread calls process().
//
// Threads: one FrontPath per front stream, called from one thread.
#include <memory>
#include <optional>
#include <string>

#include "facelight/core/image.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/daemon/camera_photometry.hpp"
#include "facelight/daemon/user_learner.hpp"
#include "facelight/face/detector.hpp"
#include "facelight/face/tracker.hpp"
#include "facelight/geo/frames.hpp"
#include "facelight/geo/spa.hpp"
#include "facelight/geo/sun_calibration.hpp"
#include "facelight/geo/sun_fusion.hpp"
#include "facelight/light/face_model.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "facelight/photometry/face_light.hpp"
#include "facelight/scene/scene_policy.hpp"

namespace facelight::daemon {

/// The absolute light of a frame: the values, or why there are none.
struct FrontAbsoluteLight {
  std::optional<photometry::AbsoluteFaceLight> light;
  std::string unknownWhy;  ///< when !light
  /// More than kClippedShare of the face's samples were saturated (an exposure that has not caught up with a
  /// brighter light: the sunlit samples are the ones lost): the lux are a lower bound, said in the log.
  bool clipped = false;
};
inline constexpr double kClippedShare = 0.05;

/// photometry::absoluteFaceLight on one estimate: the shading fit's first light and grey ambient through the frame's
/// exposure. Pure (front_path_test pins it).
[[nodiscard]] FrontAbsoluteLight absoluteFrontLight(const LightEstimate& e, const FrameExposure& x,
                                                    const CameraPhotometry& p);

struct FrontPathSettings {
  face::TrackerOptions tracker;  ///< detect every 10th frame, landmark refit between (facelight-faceeval track)
  /// Detector pre-processing: facelight-faceeval's best on harshly lit faces (99.3 % found on yaleb-dev's padded
  /// crops against ~50 % plain): gamma 0.5, CLAHE 2, SVM threshold −1.
  face::PreprocessOptions preprocess{0.5, false, 2.0, 1.0};
  double adjustThreshold = -1.0;
  /// Head pose: weak perspective (no intrinsics needed), yaw and pitch shrunk by facelight-eval's measured gains
  /// (`--pose wp`: 6.39° median against 7.13° without the pose on yaleb-dev).
  face::HeadPoseOptions pose{true, 0.5, 0.75};
  light::ShadingSettings shading;
  /// The camera's encoding: 2.2 for an sRGB-encoded stream (a webcam), 1 for linear sensor data (Yale B).
  double inputGamma = 2.2;
  CameraPhotometry photometry;
  Iso3 T_device_front = Iso3::Identity();  ///< board mounts (BoardConfig::front/back.T_device_camera)
  Iso3 T_device_back = Iso3::Identity();
  geo::SunFusionSettings fusion;
  /// While the sun lights the face (site and clock known), learn the user's face pitch from the astronomical sun's
  /// elevation (geo::SunPitchCalibration) and correct every estimate with it.
  bool calibrateWithSun = true;
  geo::SunCalibrationSettings sunCalibration;
  /// The compass check (geo::HeadingOffsetEstimator): the heading offsets of the frames whose face sun agrees with
  /// the ephemeris, averaged with forgetting. Once `headingMinUpdates` offsets are in and their σ is below
  /// `headingMaxSigma_deg`, the unit's sun is the ephemeris's, turned into the device frame by the corrected heading.
  bool useHeadingCheck = true;
  double headingRetain = 0.995;  ///< per update: ~200 frames (7 s at 30 fps) of memory
  std::size_t headingMinUpdates = 30;
  double headingMaxSigma_deg = 1.5;
  UserLearningSettings user;  ///< the user's shape and face, learnt from the frames (user_learner.hpp)
  /// What a frame leaves out (scene/scene_policy.hpp): here the face detection cadence by the unit's turn rate.
  scene::ScenePolicySettings scenePolicy;
  /// Milliseconds of the caller's clock (facelightd: the estimation thread's CPU time): each frame's timings get the
  /// stages face (detect or track), the estimator's own, and world (frames, sun, compass check). None: zeros.
  light::Clock clock;
};

struct FrontResult {
  Timestamp stamp;  ///< the frame's own stamp (CLOCK_MONOTONIC)
  std::uint32_t sequence = 0;
  bool faceFound = false;
  bool detected = false;               ///< this frame ran the detector (else the landmarks were tracked)
  scene::FrontPlan plan;               ///< the scene policy's for this frame (its detection cadence, what it left out)
  std::optional<double> turnRate_dps;  ///< the unit's since the last frame with an orientation
  std::optional<FaceObservation> face;
  LightEstimate front;                               ///< front-camera frame; valid false without a face
  std::optional<geo::ProjectedLightEstimate> world;  ///< ENU, when the orientation at `stamp` was known
  std::optional<geo::SunFusionResult> sun;           ///< when the site and wall-clock time were known
  std::string note;                                  ///< why `world` or `sun` is missing, if one is
  /// The sun calibration: the pitch `front` (and so `world`, `sun`) was corrected by, from how many pairs, and what
  /// became of this frame's pair (geo::sunCalibrationOutcomeName; empty: none offered, no site or orientation).
  double sunPitch_deg = 0;
  std::size_t sunPairs = 0;
  std::string sunPair;
  /// The light the unit draws the find under (UnitSun): its state, and its direction in the front camera at `stamp`.
  enum class UnitState { None, Sun, OtherLight, Overcast, Night };
  UnitState unitState = UnitState::None;
  std::optional<Vec3> unitLightFront;   ///< unit, towards the light, front camera frame (with Sun and OtherLight)
  std::optional<Vec3> unitLightDevice;  ///< the same in the device frame (the board's front mount)
  std::optional<Vec3> unitLightEnu;     ///< the same in ENU through the AHRS's orientation at `stamp`, when known
  /// How the unit's light was made: the face's own, the face's azimuth with the ephemeris's elevation, or the
  /// ephemeris's sun through the compass checked against it (unitSourceName gives the log's words).
  enum class UnitSource { None, Face, FaceEphemerisElevation, EphemerisHeading };
  UnitSource unitSource = UnitSource::None;
  /// The ephemeris's sun in the front camera at `stamp` through the compass once checked against the sun (its σ
  /// small enough), while the sun is up — whatever the face reads: under a tarp the face reads diffuse light while
  /// the ground may be in the sun, which the back path tells from the marker (BackFrame::shadedSunFront).
  std::optional<Vec3> ephemerisSunFront;
  std::optional<double> headingOffset_deg;  ///< the compass check's estimate, once it has one
  double headingOffsetSigma_deg = 0;
  std::size_t headingUpdates = 0;
  FrontAbsoluteLight absolute;  ///< the light in lux and cd/m² (issue 28), or why not
};
[[nodiscard]] const char* unitStateName(FrontResult::UnitState s);
/// "face", "face+ephemeris-elevation", "ephemeris+heading" ("" for None).
[[nodiscard]] const char* unitSourceName(FrontResult::UnitSource s);

class FrontPath {
 public:
  [[nodiscard]] static Result<std::unique_ptr<FrontPath>> create(
      std::shared_ptr<const face::DlibLandmarkModel> landmarks, light::FaceModel model, FrontPathSettings settings);

  /// One frame. `orientation`: the device's at the frame's stamp (nullopt: not known yet, e.g. the AHRS has not
  /// aligned); `site`: the observer and the frame's UTC (nullopt: no clock or no site configured).
  /// `exposure`: the frame's controls (absolute light needs them).
  [[nodiscard]] FrontResult process(const ImageView& image, Timestamp stamp, std::uint32_t sequence,
                                    const std::optional<geo::DeviceOrientation>& orientation,
                                    const std::optional<geo::SpaInput>& site, const FrameExposure& exposure = {});

  [[nodiscard]] const FrontPathSettings& settings() const { return settings_; }
  [[nodiscard]] const UserLearner& user() const { return *user_; }
  [[nodiscard]] const geo::SunPitchCalibration& sunCalibration() const { return sunCalibration_; }
  /// Forget the user (a new person holds the unit): the mean face and no sun calibration, learning from scratch.
  void resetUser();

 private:
  FrontPath() = default;
  [[nodiscard]] FrontResult readFrame(const ImageView& image, Timestamp stamp, std::uint32_t sequence,
                                      const std::optional<geo::DeviceOrientation>& orientation,
                                      const std::optional<geo::SpaInput>& site);
  void updateUnitLight(FrontResult& r, const geo::FrameChain* chain);
  void chooseUnitLight(FrontResult& r, const geo::FrameChain* chain);
  FrontPathSettings settings_;
  std::unique_ptr<light::FaceModel> model_;  // stable address: the estimator borrows it
  std::unique_ptr<face::DlibFaceDetector> detector_;
  std::optional<face::FaceTracker> tracker_;  // borrows detector_
  std::unique_ptr<light::ShadingEstimator> estimator_;
  std::optional<UserLearner> user_;
  geo::SunPitchCalibration sunCalibration_;
  geo::HeadingOffsetEstimator heading_;
  std::size_t headingUpdates_ = 0;
  std::optional<std::pair<Timestamp, Quat>> lastOrientation_;  // for the turn rate
  bool lastHadFace_ = false;
};

/// The daemon's face model file (FLFM, docs/face-model.md), with the file named in every error.
[[nodiscard]] Result<light::FaceModel> loadFaceModelFile(const std::string& path);

}  // namespace facelight::daemon
