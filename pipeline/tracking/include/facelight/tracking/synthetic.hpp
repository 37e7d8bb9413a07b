#pragma once
// Synthetic camera views with known geometry, the oracle for the tracker and calibration tests and the
// facelight-tageval report: planar targets (a tag, a chessboard) rendered through a pinhole camera by inverse
// homography with box-filter supersampling, optionally re-sampled through the camera's lens distortion, plus the
// image degradations the tests need (motion blur, noise, exposure, occlusion). Deterministic: every random step
// takes an explicit seed.
#include <opencv2/core.hpp>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"
#include "facelight/tracking/camera_model.hpp"
#include "facelight/tracking/tag_detector.hpp"

namespace facelight::tracking {

/// Borrow a cv::Mat (CV_8UC1 or CV_8UC3 BGR) as an ImageView with the Mat's own stride.
[[nodiscard]] ImageView viewOf(const cv::Mat& m);

/// The printed tag, one pixel per cell (totalWidth x totalWidth, 0 black, 255 white), built from the family's
/// codes and bit layout (MSB of the code is bit 0). Families with a reversed border are not rendered.
[[nodiscard]] Result<cv::Mat> tagBitmap(const TagFamilyInfo& family, int id);

/// A textured rectangle in its own frame: x right, y up as printed, z out of the face towards the viewer; the
/// texture's row 0 is at y = +height/2, column 0 at x = -width/2.
struct PlanarTarget {
  cv::Mat texture;     ///< CV_8UC1
  double width_m = 0;  ///< physical size of the whole texture
  double height_m = 0;
  Iso3 T_cam_target = Iso3::Identity();
};

/// A tag as a PlanarTarget: `tagSize_m` is the black border's edge (AprilTag's "tag size"); the texture includes the
/// white border so the target is tagSize_m * totalWidth / widthAtBorder across.
[[nodiscard]] Result<PlanarTarget> tagTarget(const TagFamilyInfo& family, int id, double tagSize_m,
                                             const Iso3& T_cam_tag);

/// A chessboard of `cols` x `rows` INNER corners with `square_m` squares and a one-square white margin; its
/// origin at the board centre. `cornerPoints` gives the inner corners in the board frame, row by row from the top
/// left as printed (the order cv::findChessboardCorners reports for an upright, unrotated view).
[[nodiscard]] PlanarTarget chessboardTarget(int cols, int rows, double square_m, const Iso3& T_cam_board);
[[nodiscard]] std::vector<Vec3> chessboardCornerPoints(int cols, int rows, double square_m);

struct RenderSettings {
  int supersample = 4;          ///< samples per pixel along each axis (box filter)
  double background = 128;      ///< grey level where no target is
  bool applyDistortion = true;  ///< resample through camera.distortion (when non-empty)
};

/// Render the targets (painter's order: later ones cover earlier ones) into a CV_8UC1 image of the camera's size.
/// Targets with any corner behind the camera (z <= 1 mm) are skipped.
[[nodiscard]] cv::Mat renderScene(const CameraIntrinsics& camera, const std::vector<PlanarTarget>& targets,
                                  const RenderSettings& settings = {});

// ---- degradations ------------------------------------------------------------------------------------------------
/// Linear motion blur of `length_px` pixels along `angle` (radians from +x), box kernel.
[[nodiscard]] cv::Mat motionBlur(const cv::Mat& image, double length_px, double angle);
/// Additive Gaussian noise of `sigma` grey levels, saturated to 0..255, from `seed`.
[[nodiscard]] cv::Mat addNoise(const cv::Mat& image, double sigma, std::uint64_t seed);
/// out = saturate(gain * in + offset): gain < 1 darkens (underexposure), gain > 1 with clipping saturates.
[[nodiscard]] cv::Mat exposure(const cv::Mat& image, double gain, double offset);

/// Pose of a camera looking at a target's origin from `distance_m`, with the target's normal tilted by
/// `viewAngle` (radians; 0 = frontal) about the target's x axis, and rolled by `roll` about the view axis.
[[nodiscard]] Iso3 lookAtTarget(double distance_m, double viewAngle, double roll = 0.0, const Vec2& offset_px = {0, 0},
                                const CameraIntrinsics* camera = nullptr);

}  // namespace facelight::tracking
