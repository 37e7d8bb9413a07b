#include "facelight/tracking/marker_tracker.hpp"

namespace facelight::tracking {

Result<MarkerTracker> MarkerTracker::create(TagLayout layout, CameraIntrinsics camera,
                                            const MarkerTrackerSettings& settings) {
  if (Status s = layout.validate(); !s) return s.error();
  if (Status s = camera.validate(); !s) return s.error();
  if (Status s = settings.solver.validate(); !s) return s.error();
  Result<PoseFilter> filter = PoseFilter::create(settings.filter);
  if (!filter) return filter.error();
  return MarkerTracker(std::move(layout), std::move(camera), settings, std::move(filter).value());
}

Result<MarkerPose> MarkerTracker::track(const TagDetections& detections) {
  // Continuity reference: the filter's prediction at this frame's time, else the last raw solve.
  std::optional<Iso3> reference = last_;
  if (settings_.smoothing)
    if (std::optional<FilteredPose> pred = filter_.predict(detections.stamp)) reference = pred->T_cam_layout;
  Result<PoseEstimate> est = solveLayoutPose(detections, layout_, camera_, settings_.solver, reference);
  if (!est) return est.error();
  MarkerPose out;
  out.stamp = est->stamp;
  out.T_backcam_marker_raw = est->T_cam_layout;
  out.reprojRms_px = est->reprojRms_px;
  out.ambiguityRatio = est->ambiguityRatio;
  out.ambiguous = est->ambiguous;
  out.tagsUsed = est->tagsUsed;
  out.T_backcam_marker = est->T_cam_layout;
  out.covariance = est->covariance;
  if (settings_.smoothing) {
    Result<FilteredPose> f = filter_.update(*est);
    if (!f) return f.error();
    out.T_backcam_marker = f->T_cam_layout;
    out.covariance = f->covariance;
    out.smoothed = true;
  }
  last_ = est->T_cam_layout;
  return out;
}

}  // namespace facelight::tracking
