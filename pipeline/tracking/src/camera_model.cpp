#include "facelight/tracking/camera_model.hpp"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace facelight::tracking {
namespace {

bool finite(double v) { return std::isfinite(v); }

std::string where(std::string_view source, std::string_view key) {
  return std::string(source) + ": key '" + std::string(key) + "'";
}

}  // namespace

Status CameraIntrinsics::validate() const {
  if (width <= 0 || height <= 0)
    return makeError("camera: image size " + std::to_string(width) + "x" + std::to_string(height) + " is not positive");
  if (!finite(fx) || !finite(fy) || fx <= 0 || fy <= 0)
    return makeError("camera: focal length (" + std::to_string(fx) + ", " + std::to_string(fy) +
                     ") px must be positive and finite");
  if (!finite(cx) || !finite(cy) || cx < 0 || cy < 0 || cx > width || cy > height)
    return makeError("camera: principal point (" + std::to_string(cx) + ", " + std::to_string(cy) +
                     ") px is outside the " + std::to_string(width) + "x" + std::to_string(height) + " image");
  if (!finite(skew)) return makeError("camera: skew is not finite");
  const std::size_t n = distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14)
    return makeError("camera: " + std::to_string(n) + " distortion coefficients; OpenCV takes 0, 4, 5, 8, 12 or 14");
  for (double d : distortion)
    if (!finite(d)) return makeError("camera: a distortion coefficient is not finite");
  return {};
}

Mat3 CameraIntrinsics::matrix() const {
  Mat3 k;
  k << fx, skew, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

CameraIntrinsics CameraIntrinsics::scaledTo(int newWidth, int newHeight) const {
  CameraIntrinsics c = *this;
  const double sx = static_cast<double>(newWidth) / width;
  const double sy = static_cast<double>(newHeight) / height;
  // Pixel centres: u' + 0.5 = sx (u + 0.5).
  c.width = newWidth;
  c.height = newHeight;
  c.fx = fx * sx;
  c.skew = skew * sx;
  c.cx = (cx + 0.5) * sx - 0.5;
  c.fy = fy * sy;
  c.cy = (cy + 0.5) * sy - 0.5;
  return c;
}

Vec2 CameraIntrinsics::project(const Vec3& p) const {
  const double x = p.x() / p.z();
  const double y = p.y() / p.z();
  double xd = x;
  double yd = y;
  if (!distortion.empty()) {
    // OpenCV's model (docs of cv::projectPoints), radial k1..k6 and tangential p1, p2; thin-prism and tilt terms
    // (12/14 coefficients) are left to OpenCV.
    auto k = [&](std::size_t i) { return i < distortion.size() ? distortion[i] : 0.0; };
    const double r2 = x * x + y * y;
    const double radial =
        (1 + k(0) * r2 + k(1) * r2 * r2 + k(4) * r2 * r2 * r2) / (1 + k(5) * r2 + k(6) * r2 * r2 + k(7) * r2 * r2 * r2);
    xd = x * radial + 2 * k(2) * x * y + k(3) * (r2 + 2 * x * x);
    yd = y * radial + k(2) * (r2 + 2 * y * y) + 2 * k(3) * x * y;
  }
  return {fx * xd + skew * yd + cx, fy * yd + cy};
}

CameraIntrinsics pinholeFromFov(int width, int height, double horizontalFov) {
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * horizontalFov);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

Result<CameraIntrinsics> parseCalibrationYaml(std::string_view text, std::string_view source) {
  CameraIntrinsics c;
  try {
    cv::FileStorage fs(std::string(text),
                       cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return makeError(std::string(source) + ": not an OpenCV YAML/FileStorage document");
    for (const char* key : {"image_width", "image_height", "camera_matrix"})
      if (fs[key].empty()) return makeError(where(source, key) + " is missing");
    if (!fs["image_width"].isInt()) return makeError(where(source, "image_width") + " is not an integer");
    if (!fs["image_height"].isInt()) return makeError(where(source, "image_height") + " is not an integer");
    fs["image_width"] >> c.width;
    fs["image_height"] >> c.height;
    cv::Mat k;
    fs["camera_matrix"] >> k;
    if (k.rows != 3 || k.cols != 3)
      return makeError(where(source, "camera_matrix") + " must be a 3x3 opencv-matrix, got " + std::to_string(k.rows) +
                       "x" + std::to_string(k.cols));
    k.convertTo(k, CV_64F);
    if (std::abs(k.at<double>(1, 0)) > 1e-12 || std::abs(k.at<double>(2, 0)) > 1e-12 ||
        std::abs(k.at<double>(2, 1)) > 1e-12 || std::abs(k.at<double>(2, 2) - 1) > 1e-9)
      return makeError(where(source, "camera_matrix") + " is not upper triangular with K(2,2) = 1");
    c.fx = k.at<double>(0, 0);
    c.skew = k.at<double>(0, 1);
    c.cx = k.at<double>(0, 2);
    c.fy = k.at<double>(1, 1);
    c.cy = k.at<double>(1, 2);
    if (!fs["distortion_coefficients"].empty()) {
      cv::Mat d;
      fs["distortion_coefficients"] >> d;
      if (!d.empty()) {
        if (d.rows != 1 && d.cols != 1)
          return makeError(where(source, "distortion_coefficients") + " must be a row or column vector");
        d.convertTo(d, CV_64F);
        d = d.reshape(1, 1);
        c.distortion.assign(d.ptr<double>(), d.ptr<double>() + d.cols);
      }
    }
  } catch (const cv::Exception& e) {
    return makeError(std::string(source) + ": cannot parse: " + e.msg);
  }
  if (Status s = c.validate(); !s) return makeError(std::string(source) + ": " + s.error().message);
  return c;
}

Result<std::string> writeCalibrationYaml(const CameraIntrinsics& camera, const CalibrationMetadata& meta) {
  if (Status s = camera.validate(); !s) return s.error();
  try {
    cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!meta.calibrationTime.empty()) fs << "calibration_time" << meta.calibrationTime;
    if (!meta.board.empty()) fs << "board" << meta.board;
    if (meta.viewCount > 0) fs << "nr_of_frames" << meta.viewCount;
    fs << "image_width" << camera.width << "image_height" << camera.height;
    cv::Mat k(3, 3, CV_64F);
    const Mat3 m = camera.matrix();
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) k.at<double>(r, col) = m(r, col);
    fs << "camera_matrix" << k;
    cv::Mat d(1, static_cast<int>(camera.distortion.size()), CV_64F);
    for (std::size_t i = 0; i < camera.distortion.size(); ++i)
      d.at<double>(0, static_cast<int>(i)) = camera.distortion[i];
    if (!camera.distortion.empty()) fs << "distortion_coefficients" << d;
    if (meta.rmsReprojection_px >= 0) fs << "avg_reprojection_error" << meta.rmsReprojection_px;
    return fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return makeError("camera: cannot write calibration YAML: " + e.msg);
  }
}

}  // namespace facelight::tracking
