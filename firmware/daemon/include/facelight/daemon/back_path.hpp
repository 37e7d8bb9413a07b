#pragma once
// The back path, one frame at a time (DESIGN.md §1, thesis ch. 4): the marker found in the back camera's frame
// (AprilTag + layout pose, smoothed: tracking::MarkerTracker), the face's light carried into the marker's frame, and
// the virtual find drawn over the frame under that sun and sky (gl::Renderer: SH transfer with self-shadowing, the
// Preetham or CIE overcast sky, its shadow on the real ground), exposed as the back camera exposed the ground, then
// shown (output::Output: KMS on the unit, EGL surfaceless headless and in the tests).
//
// Exposure (issue 28; docs/photometry.md §9): with the back camera's response known (board keys cameras.back.response,
// f_number, calibration_cds_m2) and the frame's exposure recorded, the find is drawn through the camera's own mapping
// (gl::CameraMapping: the frame's t·g/(N²·C), its white balance, its encoding), so an auto-exposure step moves the
// find's pixels with the ground's in the same frame. The light's level: the sky model's sun and sky (render/sky, klux
// and kcd/m²) scaled per channel so that they light the marker's plane with the illuminance its printed cells read in
// this frame (photometry::markerIlluminance through the same exposure — so the sensor constant C cancels, and the
// level follows a cloud), the median of the last few readings (levelWindow); before any cells are read, the model's own
// clear-sky level. Without a known response or exposure the find is tone mapped alone (Reinhard, as the seed does)
// and the log says why. The shadow catcher's ratio is the drawn light's sky-only over sun-plus-sky on the ground.
//
// The light: the strongest light of the face estimate given (the daemon pairs it by stamp: light_hold.hpp), camera →
// back camera through the board's mounts alone (R_back_front = R_device_backᵀ R_device_front: rigid, so no IMU is
// needed), then into the marker frame by the marker's pose, R_marker_back = R_back_markerᵀ. The marker frame is the
// site's ground frame: the marker lies on the ground, z up (the renderer's world). A frame without a confident light,
// or one the face estimator calls diffuse, is drawn under the overcast sky; without one (none yet, or none within the
// hold) the same. When the sun fusion says the face's light is the sun, its elevation is replaced by the ephemeris's
// (gravity-referenced, 0.27°) and its azimuth kept (the face's: no compass in it), which needs the marker level — it is
// the ground. No marker: the camera's picture is shown alone (the find hidden), never a stale pose.
//
// Threads: create() and process() on ONE thread (the render thread): the output's EGL context is current there.
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facelight/daemon/back_stage.hpp"
#include "facelight/daemon/camera_photometry.hpp"
#include "facelight/daemon/marker_light.hpp"
#include "facelight/render/output.hpp"
#include "facelight/render/prt_asset.hpp"
#include "facelight/render/renderer.hpp"
#include "facelight/scene/scene_policy.hpp"
#include "facelight/tracking/marker_tracker.hpp"

namespace facelight::daemon {

struct BackPathSettings {
  tracking::CameraIntrinsics camera;  ///< the back camera's, at the frames' size (board calibration)
  tracking::TagLayout layout = tracking::singleTagLayout(0, 0.16);
  tracking::TagDetectorSettings detector;
  tracking::MarkerTrackerSettings tracker;
  std::string model = "column_drum";        ///< a site model name (gl::siteModelNames) or a .flprt path
  Iso3 T_marker_object = Iso3::Identity();  ///< where the find stands in the marker (ground) frame
  /// Several finds at once, each a site model name or a .flprt (at T_marker_object) or a find.toml (prt::loadFind:
  /// its asset at its placement in the marker layout's frame); empty: `model` alone (the default).
  std::vector<std::string> finds;
  Iso3 T_device_front = Iso3::Identity();  ///< board mounts
  Iso3 T_device_back = Iso3::Identity();
  double turbidity = 3.0;      ///< Preetham's, for the clear sky
  double minConfidence = 0.3;  ///< as SunFusionSettings::minConfidence: below, the sky is overcast
  /// What a frame leaves out (scene/scene_policy.hpp: the sky re-projected only when the light moved more than
  /// relightAbove_deg or changed kind, the sun's shadow map kept while the sun and the find stand still; off: all).
  scene::ScenePolicySettings scenePolicy;
  int bakeBand = 3;  ///< a procedural model's transfer, baked at create()
  int bakeSamples = 256;
  /// The renderer's shadow map size and SH bands (the quality preset's: quality_preset.hpp). Its reuseShadowMap is
  /// the scene policy's, set per frame.
  gl::RendererOptions renderer;
  /// The back camera's photometry (board keys, or a replay's metadata); unknown (the default): Reinhard.
  CameraPhotometry photometry;
  photometry::MarkerPrint print;               ///< the marker's printed reflectances
  photometry::WhiteBalanceGains whiteBalance;  ///< the back camera's WB gains (its fixed ColourGains; else unity)
  /// The ground's light is the median of the marker's last `levelWindow` readings (per channel): 5 frames keep two
  /// outliers out and follow a step of the light after 3 (0.1 s at 30 fps); 1: each frame's own.
  int levelWindow = 5;
};

class BackPath final : public BackStage {
 public:
  [[nodiscard]] static Result<std::unique_ptr<BackPath>> create(BackPathSettings settings,
                                                                std::unique_ptr<output::Output> output);
  ~BackPath() override;
  BackPath(const BackPath&) = delete;
  BackPath& operator=(const BackPath&) = delete;

  /// One back frame, drawn under `front` (the face light at its stamp, front-camera frame; null: none).
  [[nodiscard]] BackResult process(const BackFrame& frame, const LightEstimate* front,
                                   std::optional<double> sunElevation) override;
  [[nodiscard]] std::string outputName() const override { return std::string(output_->name()); }
  void captureNext() override { captureNext_ = true; }

  [[nodiscard]] const output::Output& output() const { return *output_; }
  [[nodiscard]] const gl::RenderStats& renderStats() const { return renderer_->stats(); }

 private:
  BackPath() = default;
  BackPathSettings settings_;
  std::unique_ptr<output::Output> output_;
  std::unique_ptr<tracking::AprilTagDetector> detector_;
  std::optional<tracking::MarkerTracker> tracker_;
  std::unique_ptr<gl::Renderer> renderer_;
  struct Find {
    prt::PrtAsset asset;
    Iso3 T_marker_object = Iso3::Identity();
    gl::ObjectId object = 0;
  };
  std::vector<Find> finds_;
  [[nodiscard]] gl::ToneMapping toneMapping(const gl::SceneLight& light) const;
  /// The frame's exposure and the marker's ground light (this frame's reading into r.photometry and recentLogE_,
  /// the median of the recent ones).
  struct MarkerReading {
    std::optional<photometry::Exposure> exposure;
    double k = 0;                      // signal per cd/m²
    std::string why;                   // without an exposure: why
    std::optional<Vec3> measured_lux;  // the median of the recent readings per channel
  };
  [[nodiscard]] MarkerReading readMarker(const BackFrame& frame, BackResult& r);
  /// The drawn light's level and shadow ratio (BackPhotometry) and the tone mapping that goes with the frame's
  /// exposure, set on the renderer.
  void expose(const MarkerReading& reading, BackResult& r);
  MarkerCellTemplate cells_;
  gl::SceneLight light_;         // the sky model's light as last set (its own level)
  gl::ToneMapping reinhard_;     // its Reinhard mapping, for a frame whose exposure is unknown
  std::deque<Vec3> recentLogE_;  // the marker's last readings, log lux per channel (levelWindow)
  std::optional<Vec3> lastSun_;  // the light last set (nullopt: overcast), so an unchanged one is not re-projected
  // The shaded-sun test's clear sky (process): its sun in the marker frame, the ground's sky-only and sun-plus-sky
  // illuminance (klux) there.
  struct ShadedSunModel {
    Vec3 sun;
    double skyOnly = 0, withSun = 0;
  };
  std::optional<ShadedSunModel> shadedModel_;
  bool lightSet_ = false;
  bool captureNext_ = false;
};

}  // namespace facelight::daemon
