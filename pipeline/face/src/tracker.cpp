#include "facelight/face/tracker.hpp"

#include <opencv2/video/tracking.hpp>

#include "facelight/face/image_convert.hpp"

namespace facelight::face {

Result<FaceTracker> FaceTracker::create(DlibFaceDetector& detector, const TrackerOptions& options) {
  if (options.detectEvery < 1)
    return makeError("face: tracker detectEvery must be >= 1, got " + std::to_string(options.detectEvery));
  if (!(options.maxResidual_px > 0)) return makeError("face: tracker maxResidual_px must be positive");
  if (!(options.minContrast >= 0)) return makeError("face: tracker minContrast must be ≥ 0");
  return FaceTracker(detector, options);
}

void FaceTracker::reset() {
  last_.reset();
  sinceDetection_ = 0;
  lastWasDetection_ = false;
  prevGray_.release();
}

Result<std::optional<FaceObservation>> FaceTracker::update(const ImageView& frame) {
  auto gray = grayView(frame, scratch_);
  if (!gray) return gray.error();
  std::optional<FaceObservation> out;
  const bool detectNow = !last_ || sinceDetection_ + 1 >= options_.detectEvery;
  if (detectNow) {
    auto faces = detector_->detect(frame);
    if (!faces) return faces.error();
    if (!faces->empty()) out = std::move(faces->front());
    sinceDetection_ = 0;
    lastWasDetection_ = true;
  } else {
    auto t = track(frame, *gray);
    if (!t) return t.error();
    out = std::move(*t);
    ++sinceDetection_;
    lastWasDetection_ = false;
  }
  last_ = out;
  if (options_.method == TrackMethod::OpticalFlow) gray->copyTo(prevGray_);
  return out;
}

Result<std::optional<FaceObservation>> FaceTracker::track(const ImageView& frame, const cv::Mat& gray) {
  const FaceObservation& prev = *last_;
  const DlibOptions& dopt = detector_->options();
  const LandmarkTemplate& model = dopt.model.points.empty() ? genericLandmarkTemplate() : dopt.model;
  FaceObservation obs;
  if (options_.method == TrackMethod::LandmarkRefit) {
    auto box = boxFromLandmarks(prev.landmarks, model, dopt.similarity);
    if (!box) return box.error();
    auto fit = detector_->fitLandmarks(frame, *box);
    if (!fit) return fit.error();
    obs = std::move(*fit);
  } else {
    if (prevGray_.empty() || prevGray_.size() != gray.size()) return std::optional<FaceObservation>{};
    std::vector<cv::Point2f> p0, p1;
    p0.reserve(prev.landmarks.size());
    for (const Vec2& p : prev.landmarks) p0.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    std::vector<std::uint8_t> status;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(prevGray_, gray, p0, p1, status, err, cv::Size(15, 15), 3);
    int lostPoints = 0;
    obs.landmarks.resize(p0.size());
    for (std::size_t i = 0; i < p0.size(); ++i) {
      if (!status[i]) {
        ++lostPoints;
        obs.landmarks[i] = prev.landmarks[i];
      } else {
        obs.landmarks[i] = Vec2(p1[i].x, p1[i].y);
      }
    }
    if (4 * lostPoints > static_cast<int>(p0.size())) return std::optional<FaceObservation>{};
    const std::optional<PinholeIntrinsics> cam =
        dopt.camera.value_or(PinholeIntrinsics::assumed(frame.width, frame.height));
    if (Status s = completeFromLandmarks(obs, dopt.model, cam, dopt.similarity, dopt.pose); !s) return s.error();
    auto box = boxFromLandmarks(obs.landmarks, model, dopt.similarity);
    if (!box) return box.error();
    obs.box = *box;
  }
  // The loss test weighs all 68 points equally (the threshold's unit), whatever the alignment's weights.
  auto sim = fitLandmarkSimilarity(obs.landmarks, model);
  if (!sim) return sim.error();
  if (sim->rms_px / sim->scale > options_.maxResidual_px) return std::optional<FaceObservation>{};  // lost
  if (options_.minContrast > 0) {
    const cv::Rect box = cv::Rect(static_cast<int>(obs.box.x), static_cast<int>(obs.box.y),
                                  static_cast<int>(obs.box.width), static_cast<int>(obs.box.height)) &
                         cv::Rect(0, 0, gray.cols, gray.rows);
    if (box.area() == 0) return std::optional<FaceObservation>{};  // tracked out of the frame
    cv::Scalar mean, sd;
    cv::meanStdDev(gray(box), mean, sd);
    if (sd[0] < options_.minContrast) return std::optional<FaceObservation>{};  // featureless: no face there
  }
  obs.confidence = prev.confidence;
  return std::optional<FaceObservation>(std::move(obs));
}

}  // namespace facelight::face
