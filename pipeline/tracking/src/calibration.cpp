#include "facelight/tracking/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "facelight/tracking/synthetic.hpp"

namespace facelight::tracking {

Status ChessboardSpec::validate() const {
  if (cols < 3 || rows < 3)
    return makeError("chessboard: " + std::to_string(cols) + "x" + std::to_string(rows) +
                     " inner corners; need at least 3x3");
  if (cols == rows)
    return makeError("chessboard: a square board (" + std::to_string(cols) + "x" + std::to_string(rows) +
                     ") has an ambiguous corner order; use cols != rows");
  if (!(square_m > 0) || !std::isfinite(square_m))
    return makeError("chessboard: square size " + std::to_string(square_m) + " m must be positive");
  return {};
}

Result<std::vector<Vec2>> findChessboard(const ImageView& image, const ChessboardSpec& board) {
  if (Status s = board.validate(); !s) return s.error();
  if (Status s = image.validate(); !s) return makeError("chessboard: " + s.error().message);
  cv::Mat gray;
  // Gray8 is wrapped with its stride (no copy); colour is converted.
  switch (image.format) {
    case PixelFormat::Gray8:
    case PixelFormat::Nv12:
      gray = cv::Mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data), image.stride);
      break;
    case PixelFormat::Bgr8:
    case PixelFormat::Rgb8: {
      const cv::Mat c(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data), image.stride);
      cv::cvtColor(c, gray, image.format == PixelFormat::Bgr8 ? cv::COLOR_BGR2GRAY : cv::COLOR_RGB2GRAY);
      break;
    }
    case PixelFormat::Yuyv: {
      const cv::Mat c(image.height, image.width, CV_8UC2, const_cast<std::uint8_t*>(image.data), image.stride);
      cv::cvtColor(c, gray, cv::COLOR_YUV2GRAY_YUYV);
      break;
    }
  }
  std::vector<cv::Point2f> corners;
  const cv::Size size(board.cols, board.rows);
  if (!cv::findChessboardCorners(gray, size, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE))
    return makeError("chessboard: " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                     " board not found");
  // Sub-pixel window: about a third of the smallest corner spacing, at least 2 px.
  double spacing = 1e9;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c + 1 < board.cols; ++c) {
      const cv::Point2f d = corners[static_cast<std::size_t>(r * board.cols + c + 1)] -
                            corners[static_cast<std::size_t>(r * board.cols + c)];
      spacing = std::min(spacing, static_cast<double>(std::hypot(d.x, d.y)));
    }
  const int win = std::max(2, std::min(11, static_cast<int>(spacing / 3)));
  cv::cornerSubPix(gray, corners, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  std::vector<Vec2> out;
  out.reserve(corners.size());
  for (const cv::Point2f& p : corners) out.emplace_back(p.x, p.y);
  return out;
}

double meanCornerDistance(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  if (a.empty() || a.size() != b.size()) return std::numeric_limits<double>::infinity();
  double straight = 0, reversed = 0;
  const std::size_t n = a.size();
  for (std::size_t i = 0; i < n; ++i) {
    straight += (a[i] - b[i]).norm();
    reversed += (a[i] - b[n - 1 - i]).norm();
  }
  return std::min(straight, reversed) / static_cast<double>(n);
}

double ViewSelector::nearestDistance(const std::vector<Vec2>& corners) const {
  double best = std::numeric_limits<double>::infinity();
  for (const BoardView& v : views_) best = std::min(best, meanCornerDistance(corners, v.corners));
  return best;
}

bool ViewSelector::offer(BoardView view) {
  if (full() || nearestDistance(view.corners) < minShift_) return false;
  views_.push_back(std::move(view));
  return true;
}

int CalibrationSettings::opencvFlags() const {
  int f = 0;
  if (fixPrincipalPoint) f |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (fixAspectRatio) f |= cv::CALIB_FIX_ASPECT_RATIO;
  if (zeroTangentDist) f |= cv::CALIB_ZERO_TANGENT_DIST;
  if (fixK3) f |= cv::CALIB_FIX_K3;
  return f;
}

Result<CalibrationResult> calibrateCamera(const std::vector<BoardView>& views, const ChessboardSpec& board, int width,
                                          int height, const CalibrationSettings& settings) {
  if (Status s = board.validate(); !s) return s.error();
  if (width <= 0 || height <= 0) return makeError("calibration: image size must be positive");
  if (views.size() < 3)
    return makeError("calibration: " + std::to_string(views.size()) + " views with the board; need at least 3");
  const std::size_t n = static_cast<std::size_t>(board.cols * board.rows);
  std::vector<cv::Point3f> obj;
  for (const Vec3& p : chessboardCornerPoints(board.cols, board.rows, board.square_m))
    obj.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  std::vector<std::vector<cv::Point3f>> objectPoints;
  std::vector<std::vector<cv::Point2f>> imagePoints;
  for (const BoardView& v : views) {
    if (v.corners.size() != n)
      return makeError("calibration: view '" + v.name + "' has " + std::to_string(v.corners.size()) +
                       " corners, the board has " + std::to_string(n));
    std::vector<cv::Point2f> img;
    for (const Vec2& c : v.corners) img.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
    imagePoints.push_back(std::move(img));
    objectPoints.push_back(obj);
  }
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F), dist = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  CalibrationResult out;
  try {
    out.rms_px = cv::calibrateCamera(objectPoints, imagePoints, cv::Size(width, height), k, dist, rvecs, tvecs,
                                     settings.opencvFlags(),
                                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    return makeError("calibration: OpenCV failed: " + e.msg);
  }
  out.camera.width = width;
  out.camera.height = height;
  out.camera.fx = k.at<double>(0, 0);
  out.camera.fy = k.at<double>(1, 1);
  out.camera.cx = k.at<double>(0, 2);
  out.camera.cy = k.at<double>(1, 2);
  out.camera.skew = k.at<double>(0, 1);
  dist = dist.reshape(1, 1);
  out.camera.distortion.assign(dist.ptr<double>(), dist.ptr<double>() + dist.cols);
  if (Status s = out.camera.validate(); !s) return makeError("calibration: result rejected: " + s.error().message);
  for (std::size_t i = 0; i < views.size(); ++i) {
    std::vector<cv::Point2f> proj;
    cv::projectPoints(obj, rvecs[i], tvecs[i], k, dist, proj);
    double ss = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const cv::Point2f d = proj[j] - imagePoints[i][j];
      ss += static_cast<double>(d.dot(d));
    }
    ViewResidual vr;
    vr.name = views[i].name;
    vr.rms_px = std::sqrt(ss / static_cast<double>(n));
    cv::Mat r;
    cv::Rodrigues(rvecs[i], r);
    vr.T_cam_board = Iso3::Identity();
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) vr.T_cam_board.linear()(a, b) = r.at<double>(a, b);
      vr.T_cam_board.translation()(a) = tvecs[i].at<double>(a);
    }
    out.views.push_back(vr);
  }
  return out;
}

}  // namespace facelight::tracking
