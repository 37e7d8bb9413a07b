#include "facelight/daemon/user_learner.hpp"

namespace facelight::daemon {

const char* UserLearner::stageName(Stage s) {
  switch (s) {
    case Stage::Shape: return "learning-shape";
    case Stage::Face: return "learning-face";
    case Stage::Learnt: return "learnt";
    case Stage::Off: return "off";
  }
  return "?";
}

void UserLearner::reset(light::ShadingEstimator& estimator) {
  shape_.reset();
  frames_.clear();
  estimator.setUserShape({});
  (void)estimator.setUserFace({});  // the empty face always fits
  stage_ = !s_.enabled ? Stage::Off : s_.learnShape ? Stage::Shape : Stage::Face;
}

void UserLearner::observe(const ImageView& image, const FaceObservation& face, const LightEstimate& estimate,
                          light::ShadingEstimator& estimator) {
  if (stage_ == Stage::Shape) {
    shape_.add(face);  // a turned head or a failed fit is not kept
    const auto median = shape_.shape();
    if (!median) return;
    auto warp = light::makeShapeWarp(estimator.model(), *median, s_.shapeLambda);
    if (!warp) {
      lastError_ = "user shape: " + warp.error().message;
      shape_.reset();
      return;
    }
    estimator.setUserShape(std::move(*warp));
    stage_ = Stage::Face;
    return;  // this frame was read without the warp: the face starts with the next
  }
  if (stage_ != Stage::Face || !estimate.valid || estimate.lights.empty()) return;
  // The light first (in the head frame), the frame's samples only for a light not seen yet: under a steady sun most
  // frames repeat one, and resampling them would cost ~5 ms each for nothing.
  auto frame = light::userFaceFrame(estimate, face, {});
  if (!frame) return;
  const double minCos = std::cos(degToRad(s_.minSeparation_deg));
  for (const light::UserFaceFrame& f : frames_)
    if (f.light.dot(frame->light) > minCos) return;  // the same light again
  light::PrepareSettings prep = estimator.settings().prepare;
  prep.sampleStride = 1;
  auto samples = light::prepareFaceSamples(image, face, estimator.model(), prep,
                                           estimator.userShape().empty() ? nullptr : &estimator.userShape());
  if (!samples) return;
  frame->samples = std::move(*samples);
  frames_.push_back(std::move(*frame));
  if (static_cast<int>(frames_.size()) < s_.faceFrames) return;
  light::UserFaceSettings solve = s_.solve;
  solve.terminatorOffset = estimator.settings().terminatorOffset;
  solve.saturatedAt = estimator.settings().saturatedAt;
  auto solved = light::solveUserFace(estimator.model(), {}, frames_,
                                     estimator.settings().castShadows ? &estimator.horizon() : nullptr, solve);
  frames_.clear();
  if (!solved) {
    lastError_ = "user face: " + solved.error().message;
    return;  // collect again
  }
  if (Status st = estimator.setUserFace(std::move(*solved)); !st) {
    lastError_ = "user face: " + st.error().message;
    return;
  }
  stage_ = Stage::Learnt;
}

}  // namespace facelight::daemon
