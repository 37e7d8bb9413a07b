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
  /// Similarity from model-crop pixels to image pixels: image = scale * Rot(roll) * model + offset (the in-plane
  /// fit; how a roll-only face is read).
  double scale = 1;
  Vec2 offset{0, 0};
  /// Full 3-D pose (dlib + PnP). The face is then read through the weak-perspective view of the turned head,
  /// image = viewScale * (R_cam_head * (x, y, z))_xy + viewOffset, with (x, y) the crop pixel and z the face model's
  /// depth there in crop pixels (mean 0 over the face) — the similarity again when R_cam_head is a pure roll.
  bool poseFromLandmarks = false;
  double viewScale = 1;
  Vec2 viewOffset{0, 0};
  double confidence = 0;
};

/// The same face, read roll-only: R_cam_head the in-plane roll, the similarity mapping (landmark pitch and yaw,
/// noisy on harshly lit faces, dropped).
[[nodiscard]] inline FaceObservation rollOnly(FaceObservation f) {
  f.R_cam_head = Quat(Eigen::AngleAxisd(f.roll, Vec3::UnitZ()));
  f.poseFromLandmarks = false;
  return f;
}

}  // namespace facelight
