#pragma once
// The back camera as the renderer sees it: OpenCV pinhole intrinsics (pixels; origin at the centre of the top-left
// pixel, conventions.hpp) and the pose of the world (the marker frame, z up) in the camera frame.
#include <Eigen/Core>

#include "facelight/core/conventions.hpp"

namespace facelight::gl {

struct Camera {
  double fx = 1000, fy = 1000;     ///< focal lengths, pixels
  double cx = 639.5, cy = 359.5;   ///< principal point, pixels
  int width = 1280, height = 720;  ///< image size, pixels
  double near_m = 0.05, far_m = 200.0;
  Iso3 T_camera_world = Iso3::Identity();  ///< world (marker, z up) → camera (OpenCV: x right, y down, z forward)
};

/// GL clip-space projection for the OpenCV intrinsics: a world point that projects to pixel (u, v) lands at
/// NDC x = (2(u + ½)/W − 1), y = 1 − 2(v + ½)/H (the top image row at the top of the viewport).
[[nodiscard]] Eigen::Matrix4d glProjection(const Camera& c);
/// GL eye space (x right, y up, looking down −z) from world: diag(1, −1, −1) · T_camera_world.
[[nodiscard]] Eigen::Matrix4d glView(const Camera& c);

/// A camera at `eye` looking at `target` with world +z up in the image (for demos and tests).
[[nodiscard]] Camera lookAt(const Vec3& eye, const Vec3& target, int width, int height, double horizontalFov_rad);

}  // namespace facelight::gl
