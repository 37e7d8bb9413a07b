#pragma once
// The synthetic calibration session the calibration tests share: a known camera with strong barrel distortion and
// ten board poses with varied tilts (Zhang 2000 §3.3: views must not be parallel), pushed towards the image corners
// so the radial terms are seen where they are large.
#include <vector>

#include "facelight/tracking/camera_model.hpp"
#include "facelight/tracking/synthetic.hpp"

namespace facelight::tracking::testing {

inline CameraIntrinsics calibrationTruth(bool distorted = true) {
  CameraIntrinsics c;
  c.width = 640;
  c.height = 480;
  c.fx = 600;
  c.fy = 606;
  c.cx = 326.5;
  c.cy = 234.0;
  // Radial only: tangential terms trade off against cx, cy.
  c.distortion = distorted ? std::vector<double>{-0.22, 0.06, 0.0, 0.0, 0.0} : std::vector<double>{0, 0, 0, 0, 0};
  return c;
}

inline std::vector<Iso3> calibrationBoardPoses(const CameraIntrinsics& cam) {
  std::vector<Iso3> poses;
  const double tilts[][3] = {{0, 0, 0},   {25, 0, 5},    {-25, 0, -5},   {0, 25, 10},   {0, -25, -10},
                             {20, 20, 0}, {-20, 20, 15}, {20, -20, -15}, {-20, -20, 0}, {30, 10, 30}};
  const double offsets[][2] = {{0, 0},   {-120, -85}, {120, -85}, {-120, 85}, {120, 85},
                               {0, -90}, {0, 90},     {-125, 0},  {125, 0},   {40, 30}};
  for (int i = 0; i < 10; ++i) {
    Iso3 p = lookAtTarget(0.6, degToRad(tilts[i][0]), degToRad(tilts[i][2]), Vec2(offsets[i][0], offsets[i][1]), &cam);
    p.linear() = p.linear() * Eigen::AngleAxisd(degToRad(tilts[i][1]), Vec3::UnitY()).toRotationMatrix();
    poses.push_back(p);
  }
  return poses;
}

/// Worst projection difference (px) between two cameras over the field the boards cover (normalised |x| <= 0.3,
/// |y| <= 0.22; beyond it the polynomial extrapolates).
inline double fieldProjectionError(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  double worst = 0;
  for (double x : {-0.3, 0.0, 0.3})
    for (double y : {-0.22, 0.0, 0.22}) {
      const Vec3 p(x, y, 1.0);
      worst = std::max(worst, (a.project(p) - b.project(p)).norm());
    }
  return worst;
}

}  // namespace facelight::tracking::testing
