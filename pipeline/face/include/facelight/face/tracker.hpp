#pragma once
// The live front path: detect every N frames, track in between. Detection (dlib HOG, ~25-100 ms per 640x480 frame
// on one core) is far over the 10 ms budget; landmark fitting in a known box is ~1 ms. The tracker's cost in error is
// measured by `facelight-faceeval track` and the amortised time by bench_face.
//
// Threads: one tracker per front-camera stream, called from the estimation thread only. It borrows its detector.
#include <opencv2/core.hpp>
#include <optional>

#include "facelight/core/face.hpp"
#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"
#include "facelight/face/detector.hpp"

namespace facelight::face {

enum class TrackMethod {
  LandmarkRefit,  ///< the shape predictor re-run in the box predicted from the previous landmarks
  OpticalFlow,    ///< pyramidal Lucas–Kanade (Bouguet 2000) of the 68 landmarks from the previous frame
};

struct TrackerOptions {
  int detectEvery = 10;  ///< full detection on every N-th frame (1: detect every frame, no tracking). ≥ 1.
  TrackMethod method = TrackMethod::LandmarkRefit;
  /// The track is lost (and the next frame detects) when the landmarks' similarity residual exceeds this, in
  /// model-crop pixels (interocular ≈ 97), or when optical flow loses more than a quarter of the points.
  double maxResidual_px = 8.0;
  /// The track is also lost when the gray levels inside the tracked box vary by less than this (standard deviation,
  /// 8-bit levels): a featureless patch — the face gone from a blank background, a covered lens — on which the
  /// shape predictor still returns its mean shape, so the residual test alone would keep the track until the next
  /// detection. A face under any light has eyes, nostrils and a mouth (far more). 0: off.
  double minContrast = 2.0;
};

class FaceTracker {
 public:
  [[nodiscard]] static Result<FaceTracker> create(DlibFaceDetector& detector, const TrackerOptions& options);
  /// The face in this frame (the best one on a detection frame), or nullopt when none is found / the track is lost.
  [[nodiscard]] Result<std::optional<FaceObservation>> update(const ImageView& frame);
  [[nodiscard]] bool lastWasDetection() const { return lastWasDetection_; }
  /// The detection cadence from the next frame on (the scene policy's; clamped to ≥ 1). A frame already past the new
  /// cadence since its last detection detects.
  void setDetectEvery(int n) { options_.detectEvery = n < 1 ? 1 : n; }
  [[nodiscard]] int detectEvery() const { return options_.detectEvery; }
  void reset();

 private:
  FaceTracker(DlibFaceDetector& detector, const TrackerOptions& options) : detector_(&detector), options_(options) {}
  Result<std::optional<FaceObservation>> track(const ImageView& frame, const cv::Mat& gray);

  DlibFaceDetector* detector_;  // borrowed
  TrackerOptions options_;
  std::optional<FaceObservation> last_;
  int sinceDetection_ = 0;
  bool lastWasDetection_ = false;
  cv::Mat prevGray_;  // optical flow only: a copy of the previous frame's luminance
  cv::Mat scratch_;
};

}  // namespace facelight::face
