#include "facelight/tracking/camera_model.hpp"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace facelight::tracking {
namespace {

CameraIntrinsics sampleCamera() {
  CameraIntrinsics c;
  c.width = 1280;
  c.height = 720;
  c.fx = 1001.5;
  c.fy = 998.25;
  c.cx = 641.2;
  c.cy = 359.7;
  c.distortion = {-0.21, 0.07, 0.001, -0.0005, -0.012};
  return c;
}

TEST(CameraModel, YamlRoundTrip) {
  const CameraIntrinsics c = sampleCamera();
  CalibrationMetadata meta;
  meta.rmsReprojection_px = 0.21;
  meta.viewCount = 12;
  meta.board = "chessboard 9x6";
  Result<std::string> yaml = writeCalibrationYaml(c, meta);
  ASSERT_TRUE(yaml.ok()) << yaml.error().message;
  EXPECT_NE(yaml->find("camera_matrix"), std::string::npos);
  EXPECT_NE(yaml->find("distortion_coefficients"), std::string::npos);
  Result<CameraIntrinsics> back = parseCalibrationYaml(*yaml, "roundtrip.yaml");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->width, c.width);
  EXPECT_EQ(back->height, c.height);
  EXPECT_DOUBLE_EQ(back->fx, c.fx);
  EXPECT_DOUBLE_EQ(back->fy, c.fy);
  EXPECT_DOUBLE_EQ(back->cx, c.cx);
  EXPECT_DOUBLE_EQ(back->cy, c.cy);
  ASSERT_EQ(back->distortion.size(), c.distortion.size());
  for (std::size_t i = 0; i < c.distortion.size(); ++i) EXPECT_DOUBLE_EQ(back->distortion[i], c.distortion[i]);
}

TEST(CameraModel, ReadsWhatOpenCvWrites) {
  // The file layout OpenCV's own calibration sample writes, produced by cv::FileStorage directly (the oracle).
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << 640 << "image_height" << 480;
  fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 500, 0, 319.5, 0, 505, 239.5, 0, 0, 1);
  fs << "distortion_coefficients" << (cv::Mat_<double>(5, 1) << 0.1, -0.2, 0, 0, 0.05);
  const std::string text = fs.releaseAndGetString();
  Result<CameraIntrinsics> c = parseCalibrationYaml(text, "opencv.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_DOUBLE_EQ(c->fy, 505);
  EXPECT_DOUBLE_EQ(c->cx, 319.5);
  ASSERT_EQ(c->distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(c->distortion[1], -0.2);
}

TEST(CameraModel, ErrorsNameTheFileAndKey) {
  Result<CameraIntrinsics> missing = parseCalibrationYaml("%YAML:1.0\nimage_width: 640\nimage_height: 480\n", "a.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("a.yaml"), std::string::npos);
  EXPECT_NE(missing.error().message.find("camera_matrix"), std::string::npos);

  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fs << "image_width" << 640 << "image_height" << 480 << "camera_matrix" << cv::Mat::eye(2, 3, CV_64F);
  Result<CameraIntrinsics> bad = parseCalibrationYaml(fs.releaseAndGetString(), "b.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("3x3"), std::string::npos);

  Result<CameraIntrinsics> garbage = parseCalibrationYaml("{{{ not yaml", "c.yaml");
  ASSERT_FALSE(garbage.ok());
  EXPECT_NE(garbage.error().message.find("c.yaml"), std::string::npos);

  CameraIntrinsics c = sampleCamera();
  c.fx = -1;
  EXPECT_FALSE(c.validate().ok());
  c = sampleCamera();
  c.distortion = {0.1, 0.2, 0.3};
  EXPECT_FALSE(c.validate().ok());
  c = sampleCamera();
  c.cy = std::nan("");
  EXPECT_FALSE(c.validate().ok());
}

TEST(CameraModel, ProjectMatchesOpenCv) {
  for (const std::vector<double>& dist :
       {std::vector<double>{}, std::vector<double>{-0.21, 0.07, 0.001, -0.0005, -0.012},
        std::vector<double>{0.3, -0.1, 0.002, 0.001, 0.01, 0.2, -0.05, 0.01}}) {
    CameraIntrinsics c = sampleCamera();
    c.distortion = dist;
    const cv::Mat k = (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
    std::vector<cv::Point3d> pts{{0.1, -0.2, 1.5}, {-0.6, 0.3, 1.0}, {0.0, 0.0, 3.0}, {0.45, 0.25, 0.8}};
    std::vector<cv::Point2d> ref;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, cv::Mat(dist, true), ref);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Vec2 p = c.project(Vec3(pts[i].x, pts[i].y, pts[i].z));
      EXPECT_NEAR(p.x(), ref[i].x, 1e-9);
      EXPECT_NEAR(p.y(), ref[i].y, 1e-9);
    }
  }
}

TEST(CameraModel, ScaledKeepsPixelCentres) {
  const CameraIntrinsics c = sampleCamera();
  const CameraIntrinsics half = c.scaledTo(640, 360);
  // A point that lands on a full-res pixel's centre lands on the centre of the 2x2 block in the half-res image.
  const Vec3 p(0.3, -0.1, 2.0);
  CameraIntrinsics cNoDist = c, hNoDist = half;
  cNoDist.distortion.clear();
  hNoDist.distortion.clear();
  const Vec2 full = cNoDist.project(p), h = hNoDist.project(p);
  EXPECT_NEAR((full.x() + 0.5) / 2.0 - 0.5, h.x(), 1e-12);
  EXPECT_NEAR((full.y() + 0.5) / 2.0 - 0.5, h.y(), 1e-12);
}

}  // namespace
}  // namespace facelight::tracking
