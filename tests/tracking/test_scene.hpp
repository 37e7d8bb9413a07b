#pragma once
// Shared helpers of the tracking tests: one detector per test binary (building the tag36h11 decode table takes
// ~0.5 s), and synthetic tag views with a known pose.
#include <gtest/gtest.h>

#include "facelight/tracking/synthetic.hpp"
#include "facelight/tracking/tag_detector.hpp"
#include "facelight/tracking/tag_pose.hpp"

namespace facelight::tracking::testing {

inline AprilTagDetector& sharedDetector(const TagDetectorSettings& s) {
  static AprilTagDetector det = std::move(AprilTagDetector::create({})).value();
  EXPECT_TRUE(det.retune(s).ok());
  return det;
}

inline const TagFamilyInfo& tag36h11() {
  static const TagFamilyInfo f = std::move(tagFamilyInfo("tag36h11")).value();
  return f;
}

inline cv::Mat renderTag(const CameraIntrinsics& cam, int id, double size_m, const Iso3& T_cam_tag,
                         int supersample = 4) {
  RenderSettings rs;
  rs.supersample = supersample;
  return renderScene(cam, {std::move(tagTarget(tag36h11(), id, size_m, T_cam_tag)).value()}, rs);
}

/// Exact (or noisy) corners of a tag at a pose, in the detector's order, as a detection.
inline TagDetection projectedDetection(const CameraIntrinsics& cam, int id, double size_m, const Iso3& T_cam_tag) {
  TagDetection d;
  d.id = id;
  d.family = "tag36h11";
  const std::array<Vec3, 4> c = tagCornerPoints(size_m);
  for (std::size_t i = 0; i < 4; ++i) d.corners[i] = cam.project(T_cam_tag * c[i]);
  d.center = cam.project(T_cam_tag.translation());
  return d;
}

inline double translationError(const Iso3& a, const Iso3& b) { return (a.translation() - b.translation()).norm(); }

}  // namespace facelight::tracking::testing
