#pragma once
// Pinhole camera with OpenCV's distortion model (Brown–Conrady radial k1..k3 + tangential p1, p2, optionally the
// rational k4..k6), stored in OpenCV's calibration YAML (cv::FileStorage: image_width, image_height, camera_matrix,
// distortion_coefficients) — the file `facelight-calibrate` writes and the board files reference.
//
// Pure: parsing and writing work on strings; the caller reads or writes the file and passes its name for messages.
#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::tracking {

struct CameraIntrinsics {
  int width = 0;   ///< pixels
  int height = 0;  ///< pixels
  double fx = 0;   ///< focal length along x, pixels
  double fy = 0;   ///< focal length along y, pixels
  double cx = 0;   ///< principal point, pixels (OpenCV: origin at the centre of the top-left pixel)
  double cy = 0;
  double skew = 0;                 ///< camera_matrix(0,1); 0 for every sensor we use
  std::vector<double> distortion;  ///< OpenCV order k1 k2 p1 p2 [k3 [k4 k5 k6]]; empty = none

  /// Rejects non-positive size or focal length, a principal point outside the image, NaN/Inf, and distortion
  /// vectors whose length OpenCV does not accept (0, 4, 5, 8, 12, 14).
  [[nodiscard]] Status validate() const;
  [[nodiscard]] Mat3 matrix() const;
  /// The same camera at another resolution (a sensor mode scaled, not cropped): fx, cx scale with width, fy, cy
  /// with height; distortion is unitless in normalised coordinates and stays.
  [[nodiscard]] CameraIntrinsics scaledTo(int newWidth, int newHeight) const;
  /// Project a point in the camera frame (OpenCV: x right, y down, z forward) to pixels, with distortion.
  [[nodiscard]] Vec2 project(const Vec3& p_cam) const;
};

/// A simple pinhole camera with a given horizontal field of view, principal point at the image centre.
[[nodiscard]] CameraIntrinsics pinholeFromFov(int width, int height, double horizontalFov);

/// Parse OpenCV calibration YAML text. `sourceName` (usually the path) is named in every error with the key.
[[nodiscard]] Result<CameraIntrinsics> parseCalibrationYaml(std::string_view text, std::string_view sourceName);

/// Extra fields written beside the intrinsics (what OpenCV's calibration sample writes too).
struct CalibrationMetadata {
  double rmsReprojection_px = -1;  ///< < 0: not written
  int viewCount = 0;
  std::string calibrationTime;  ///< free text, e.g. ISO 8601; empty: not written
  std::string board;            ///< e.g. "chessboard 9x6, 0.025 m"
};

/// OpenCV calibration YAML ("%YAML:1.0" header) that cv::FileStorage and parseCalibrationYaml read back.
[[nodiscard]] Result<std::string> writeCalibrationYaml(const CameraIntrinsics& camera,
                                                       const CalibrationMetadata& meta = {});

}  // namespace facelight::tracking
