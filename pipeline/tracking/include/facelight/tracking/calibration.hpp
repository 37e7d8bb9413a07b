#pragma once
// Camera calibration from chessboard views: OpenCV's implementation of Zhang's method (Z. Zhang, "A flexible new
// technique for camera calibration", PAMI 2000: closed-form init from plane homographies, then LM on the
// reprojection error over intrinsics, distortion and every view's pose), corners by cv::findChessboardCorners +
// cornerSubPix. Pure: images come in as ImageViews, results go out as values.
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"
#include "facelight/tracking/camera_model.hpp"

namespace facelight::tracking {

struct ChessboardSpec {
  int cols = 9;  ///< inner corners along a row
  int rows = 6;  ///< inner corners along a column (cols != rows keeps the order unambiguous)
  double square_m = 0.025;
  [[nodiscard]] Status validate() const;
};

struct BoardView {
  std::string name;           ///< e.g. the image file, for the report
  std::vector<Vec2> corners;  ///< in cv::findChessboardCorners order, pixels
};

/// Find the board's inner corners (sub-pixel) in a Gray8 (or Bgr8/Rgb8) view; an error when the board is not seen.
[[nodiscard]] Result<std::vector<Vec2>> findChessboard(const ImageView& image, const ChessboardSpec& board);

/// Mean distance (pixels) between corresponding corners of two views of the same board; +inf when the corner
/// counts differ or are zero. The board's corner order may come out reversed (a 180-degree turn of the view): the
/// smaller of the straight and the reversed pairing is returned, so a turned copy of a view is still a copy.
[[nodiscard]] double meanCornerDistance(const std::vector<Vec2>& a, const std::vector<Vec2>& b);

/// Keeps the views a calibration learns from: a view is a near-duplicate (skipped) when its mean corner distance
/// to some accepted view is below `minMeanShift_px` (a camera held still, or a recording of a still board, yields
/// hundreds of identical views that only weight one pose).
class ViewSelector {
 public:
  explicit ViewSelector(double minMeanShift_px, std::size_t maxViews) : minShift_(minMeanShift_px), max_(maxViews) {}
  /// The smallest mean corner distance to an accepted view (+inf if none yet).
  [[nodiscard]] double nearestDistance(const std::vector<Vec2>& corners) const;
  /// Accepts the view unless it is a near-duplicate or the selector is full; returns whether it was accepted.
  bool offer(BoardView view);
  [[nodiscard]] bool full() const { return views_.size() >= max_; }
  [[nodiscard]] const std::vector<BoardView>& views() const { return views_; }

 private:
  double minShift_;
  std::size_t max_;
  std::vector<BoardView> views_;
};

struct CalibrationSettings {
  bool fixPrincipalPoint = false;
  bool fixAspectRatio = false;
  bool zeroTangentDist = false;
  bool fixK3 = true;  ///< k3 is poorly constrained by a few views of a small board; free it for wide lenses
  [[nodiscard]] int opencvFlags() const;
};

struct ViewResidual {
  std::string name;
  double rms_px = 0;
  Iso3 T_cam_board = Iso3::Identity();
};

struct CalibrationResult {
  CameraIntrinsics camera;
  double rms_px = 0;  ///< over all corners of all views (OpenCV's return value)
  std::vector<ViewResidual> views;
};

/// Calibrate from at least 3 views of the board. Errors name the view whose corners are wrong in count.
[[nodiscard]] Result<CalibrationResult> calibrateCamera(const std::vector<BoardView>& views,
                                                        const ChessboardSpec& board, int width, int height,
                                                        const CalibrationSettings& settings = {});

}  // namespace facelight::tracking
