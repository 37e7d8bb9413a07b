#pragma once
// This user's face shape, learnt from the frames the unit sees: each frame's 68 landmarks carried back into the crop
// frame (the face model's) by the inverse of the frame's similarity, crop = Rot(−roll)·(image − offset)/scale, and
// the per-point median over the last `window` kept frames. light::makeShapeWarp turns it into the warp the shading
// estimator reads the face through (light/shape_warp.hpp): no light needs to be known.
//
// One frame's landmarks are not a shape: dlib's jaw and nose points follow the shadow edges of harsh light, and a
// turned head's 2-D landmarks are mostly its pose. Hence the median over many frames (on yaleb-dev, 10 frames of
// varied light: 7.13° → 6.69° median, 15.00° → 14.04° p90; one frame: worse than none) and frames with a turned head
// (|yaw| or |pitch| above maxTurn) are not kept. The landmarks must come from the fit the model's template was
// measured with (dlib's predictor on the face's box, face::kDlibBoxInModel in the crop): measured only so, in crop
// frames (facelight-eval --user-shape); the detector's own boxes put the points ~1.7 px lower (eval::DetectSettings'
// template note), which a user shape learnt through them would carry as a misregistration. Pure: no I/O, no clocks.
#include <deque>
#include <optional>
#include <vector>

#include "facelight/core/face.hpp"

namespace facelight::face {

class UserShape {
 public:
  struct Settings {
    int window = 30;          ///< frames kept (the newest)
    int minFrames = 10;       ///< shape() answers from this many
    double maxTurn_deg = 15;  ///< frames whose landmark yaw or pitch exceeds this are not kept
  };
  UserShape() = default;
  explicit UserShape(Settings s) : s_(s) {}
  /// Keeps the frame's landmarks in the crop frame; false (and nothing kept) without 68 finite landmarks, with a
  /// non-finite or non-positive similarity, or with a turned head.
  bool add(const FaceObservation& face);
  /// The median landmarks (crop pixels), once minFrames are kept.
  [[nodiscard]] std::optional<std::vector<Vec2>> shape() const;
  [[nodiscard]] int frames() const { return static_cast<int>(kept_.size()); }
  void reset() { kept_.clear(); }

 private:
  Settings s_;
  std::deque<std::vector<Vec2>> kept_;
};

}  // namespace facelight::face
