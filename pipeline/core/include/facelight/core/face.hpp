#pragma once
// A detected face and its head pose, in the front camera's image and frame.
#include <array>
#include <vector>

#include "facelight/core/conventions.hpp"

namespace facelight {

struct Rect {
  double x = 0, y = 0, width = 0, height = 0;  ///< pixels
};

struct FaceObservation {
  Rect box;                     ///< face bounding box, pixels
  std::vector<Vec2> landmarks;  ///< pixel positions (68 iBUG points for the dlib path; eye centres for Haar)
  /// Head rotation: maps directions in the head (face-model) frame into the camera frame. The head frame is the
  /// face model's: x towards the image's right for a frontal face, y down, z away from the camera (into the head).
  Quat R_cam_head = Quat::Identity();
  double roll = 0;  ///< radians, in the image plane (Eq. 3.1 for the Haar path)
  /// From model-crop pixels to image pixels. Roll only (poseFromLandmarks false): the similarity
  /// image = scale * Rot(roll) * model + offset. Full pose (true): the weak-perspective view of the turned head,
  /// image = scale * (R_cam_head * (x, y, z))_xy + offset, with (x, y) the crop pixel and z the face model's depth
  /// there in crop pixels (mean 0 over the face) — the same as the similarity when R_cam_head is a pure roll.
  double scale = 1;
  Vec2 offset{0, 0};
  bool poseFromLandmarks = false;  ///< full 3-D pose (dlib + PnP): scale and offset are the weak-perspective fit
  double confidence = 0;
};

}  // namespace facelight
