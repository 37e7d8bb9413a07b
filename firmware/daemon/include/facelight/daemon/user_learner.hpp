#pragma once
// Learning the user the unit is looking at, from frames whose light nobody knows (docs/face-model.md, "The user's
// face"): the user's own normals, albedo and depth from `faceFrames` frames (uncalibrated photometric stereo anchored
// by the mean face, light::solveUserFace), kept only when their light (head frame) is at least `minSeparation_deg`
// from every frame already kept: the same sun seen from the same head pose teaches nothing new, a turn of the head
// does. Optionally first the user's shape (`learnShape`): the median landmarks of `shapeFrames` frames with the head
// facing the camera (face::UserShape) as the warp the face is then read through (light::makeShapeWarp).
//
// Measured on the daemon's own front path (facelight-eval yaleb --daemon, docs/daemon.md): the learnt face reads
// the later frames at 6.76° / 15.16° against 7.09° / 18.01° with the mean face; with the shape first, 7.41° against
// 7.04° — the shape from tracked landmarks hurts (the crop evaluation's landmarks are fitted in the model's box
// convention, the tracker's sit ~1.7 px lower), so it is off by default. The evaluation's user pose (the median
// landmarks' pitch at gain 1) is not carried over: Yale B's subjects hold still, the unit's user moves, so each frame
// keeps its own landmark pose. The solve costs ~0.2 s once (73 ms from 30 frames + the new face's cast-shadow map),
// on the estimation thread: live, the frames that arrive meanwhile are dropped and counted by the mailbox.
//
// Pure: no threads, no clocks. Called from the estimation thread only.
#include <optional>
#include <string>
#include <vector>

#include "facelight/face/user_shape.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "facelight/light/shape_warp.hpp"
#include "facelight/light/user_face.hpp"

namespace facelight::daemon {

struct UserLearningSettings {
  bool enabled = true;
  /// The user shape first (the face then learnt through its warp). Off by default: measured on the daemon's own
  /// front path (facelight-eval yaleb --daemon), the shape from tracked landmarks costs what it gains in crop
  /// frames — the learnt face read with it 7.41° / 18.10° against 7.04° / 18.04° for the mean face on the same
  /// frames, without it 6.76° / 15.16° against 7.09° / 18.01°.
  bool learnShape = false;
  int shapeFrames = 10;       ///< with learnShape: facelight-eval --user-shape 10
  double shapeLambda = 1000;  ///< thin-plate regularisation (facelight-eval's)
  int faceFrames = 30;        ///< facelight-eval --user-face 30
  double minSeparation_deg = 5;
  light::UserFaceSettings solve;  ///< terminator and saturation are taken from the estimator's settings
};

class UserLearner {
 public:
  enum class Stage { Shape, Face, Learnt, Off };
  explicit UserLearner(UserLearningSettings s) : s_(std::move(s)), shape_({s_.shapeFrames, s_.shapeFrames, 15.0}) {
    stage_ = !s_.enabled ? Stage::Off : s_.learnShape ? Stage::Shape : Stage::Face;
  }
  /// One frame with its estimate (read by `estimator`). Moves the stages on; when the shape or the face is ready it
  /// is set on the estimator. Errors (a solve that failed) are kept in lastError() and the learner starts the face
  /// again; nothing here fails the frame.
  void observe(const ImageView& image, const FaceObservation& face, const LightEstimate& estimate,
               light::ShadingEstimator& estimator);
  [[nodiscard]] Stage stage() const { return stage_; }
  [[nodiscard]] static const char* stageName(Stage s);
  [[nodiscard]] int shapeFrames() const { return shape_.frames(); }
  [[nodiscard]] int faceFrames() const { return static_cast<int>(frames_.size()); }
  [[nodiscard]] const std::string& lastError() const { return lastError_; }
  /// Forget the user (a new user, a re-mounted camera): the estimator reads the mean face again.
  void reset(light::ShadingEstimator& estimator);

 private:
  UserLearningSettings s_;
  Stage stage_ = Stage::Shape;
  face::UserShape shape_;
  std::vector<light::UserFaceFrame> frames_;
  std::string lastError_;
};

}  // namespace facelight::daemon
