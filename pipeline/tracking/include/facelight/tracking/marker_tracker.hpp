#pragma once
// The back camera's marker tracker: detections of one frame -> layout pose (both ambiguity candidates, continuity
// from the filter's prediction) -> constant-velocity smoothing -> T_backcam_marker stamped with that frame's time,
// which the renderer consumes. "marker" is the layout frame (for a one-tag layout, the tag's own frame:
// x right, y up as printed, z out of the tag).
//
// Threads: owned and called by the tracking thread only. Pure: no clock; time comes from the frame's stamp.
#include <optional>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/tracking/camera_model.hpp"
#include "facelight/tracking/pose_filter.hpp"
#include "facelight/tracking/tag_detector.hpp"
#include "facelight/tracking/tag_pose.hpp"

namespace facelight::tracking {

struct MarkerPose {
  Timestamp stamp;                               ///< the back frame's timestamp
  Iso3 T_backcam_marker = Iso3::Identity();      ///< smoothed (or raw when smoothing is off)
  Iso3 T_backcam_marker_raw = Iso3::Identity();  ///< this frame's solve alone
  Mat6 covariance = Mat6::Identity();  ///< of the smoothed pose, [delta_theta (rad), delta_t (m)], camera axes
  double reprojRms_px = 0;
  double ambiguityRatio = 0;
  bool ambiguous = false;
  int tagsUsed = 0;
  bool smoothed = false;
};

struct MarkerTrackerSettings {
  PoseSolverSettings solver;
  PoseFilterSettings filter;
  bool smoothing = true;  ///< the cheap path: raw per-frame solves (no filter)
};

class MarkerTracker {
 public:
  [[nodiscard]] static Result<MarkerTracker> create(TagLayout layout, CameraIntrinsics camera,
                                                    const MarkerTrackerSettings& settings = {});
  /// One frame. An error (no tag, bad solve) leaves the filter's state as it was.
  [[nodiscard]] Result<MarkerPose> track(const TagDetections& detections);
  [[nodiscard]] const TagLayout& layout() const { return layout_; }
  [[nodiscard]] const CameraIntrinsics& camera() const { return camera_; }

 private:
  MarkerTracker(TagLayout layout, CameraIntrinsics camera, MarkerTrackerSettings settings, PoseFilter filter)
      : layout_(std::move(layout)), camera_(std::move(camera)), settings_(settings), filter_(std::move(filter)) {}
  TagLayout layout_;
  CameraIntrinsics camera_;
  MarkerTrackerSettings settings_;
  PoseFilter filter_;
  std::optional<Iso3> last_;
};

}  // namespace facelight::tracking
