#include <cmath>

#include "facelight/render/gl_camera.hpp"

namespace facelight::gl {

Eigen::Matrix4d glProjection(const Camera& c) {
  const double w = c.width, h = c.height, n = c.near_m, f = c.far_m;
  const double cx = c.cx + 0.5, cy = c.cy + 0.5;  // pixel centres → pixel edges
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = 2.0 * c.fx / w;
  p(0, 2) = 1.0 - 2.0 * cx / w;
  p(1, 1) = 2.0 * c.fy / h;
  p(1, 2) = 2.0 * cy / h - 1.0;
  p(2, 2) = -(f + n) / (f - n);
  p(2, 3) = -2.0 * f * n / (f - n);
  p(3, 2) = -1.0;
  return p;
}

Eigen::Matrix4d glView(const Camera& c) {
  Eigen::Matrix4d flip = Eigen::Matrix4d::Identity();
  flip(1, 1) = -1;
  flip(2, 2) = -1;
  return flip * c.T_camera_world.matrix();
}

Camera lookAt(const Vec3& eye, const Vec3& target, int width, int height, double horizontalFov_rad) {
  Camera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * horizontalFov_rad);
  c.cx = 0.5 * width - 0.5;
  c.cy = 0.5 * height - 0.5;
  const Vec3 z = (target - eye).normalized();  // camera forward
  Vec3 x = z.cross(Vec3(0, 0, 1));             // camera right
  if (x.norm() < 1e-9) x = Vec3(1, 0, 0);
  x.normalize();
  const Vec3 y = z.cross(x);  // camera down
  Mat3 R_world_camera;
  R_world_camera.col(0) = x;
  R_world_camera.col(1) = y;
  R_world_camera.col(2) = z;
  Iso3 T_world_camera = Iso3::Identity();
  T_world_camera.linear() = R_world_camera;
  T_world_camera.translation() = eye;
  c.T_camera_world = T_world_camera.inverse();
  return c;
}

}  // namespace facelight::gl
