#include "facelight/tracking/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace facelight::tracking {

ImageView viewOf(const cv::Mat& m) {
  ImageView v;
  v.data = m.data;
  v.width = m.cols;
  v.height = m.rows;
  v.stride = m.step[0];
  v.format = m.channels() == 3 ? PixelFormat::Bgr8 : PixelFormat::Gray8;
  return v;
}

Result<cv::Mat> tagBitmap(const TagFamilyInfo& f, int id) {
  if (id < 0 || static_cast<std::size_t>(id) >= f.codes.size())
    return makeError("tag bitmap: id " + std::to_string(id) + " is outside " + f.name + "'s " +
                     std::to_string(f.codes.size()) + " codes");
  if (f.reversedBorder) return makeError("tag bitmap: family " + f.name + " has a reversed border (not rendered)");
  // Layout (Olson 2011 §II): a black square of widthAtBorder cells holding the data bits, inside a one-cell white
  // ring; cells further out (if totalWidth is larger) are white paper too.
  cv::Mat bmp(f.totalWidth, f.totalWidth, CV_8UC1, cv::Scalar(255));
  const int borderStart = (f.totalWidth - f.widthAtBorder) / 2;
  bmp(cv::Rect(borderStart, borderStart, f.widthAtBorder, f.widthAtBorder)).setTo(0);
  const std::uint64_t code = f.codes[static_cast<std::size_t>(id)];
  for (int i = 0; i < f.nbits; ++i) {
    const bool white = ((code >> (f.nbits - 1 - i)) & 1u) != 0;
    if (white) {
      const auto& xy = f.bitXY[static_cast<std::size_t>(i)];
      bmp.at<std::uint8_t>(borderStart + xy[1], borderStart + xy[0]) = 255;
    }
  }
  return bmp;
}

Result<PlanarTarget> tagTarget(const TagFamilyInfo& family, int id, double tagSize_m, const Iso3& T_cam_tag) {
  Result<cv::Mat> bmp = tagBitmap(family, id);
  if (!bmp) return bmp.error();
  PlanarTarget t;
  t.texture = std::move(bmp).value();
  t.width_m = t.height_m = tagSize_m * family.totalWidth / family.widthAtBorder;
  t.T_cam_target = T_cam_tag;
  return t;
}

PlanarTarget chessboardTarget(int cols, int rows, double square_m, const Iso3& T_cam_board) {
  // (cols + 1) x (rows + 1) squares plus a one-square white margin; top-left square black. 8 texels per square
  // keeps the texture exact (square edges fall on texel edges).
  constexpr int kTexels = 8;
  const int sqX = cols + 3, sqY = rows + 3;
  cv::Mat tex(sqY * kTexels, sqX * kTexels, CV_8UC1, cv::Scalar(255));
  for (int j = 1; j < sqY - 1; ++j)
    for (int i = 1; i < sqX - 1; ++i)
      if (((i + j) % 2) == 0) tex(cv::Rect(i * kTexels, j * kTexels, kTexels, kTexels)).setTo(0);
  PlanarTarget t;
  t.texture = tex;
  t.width_m = sqX * square_m;
  t.height_m = sqY * square_m;
  t.T_cam_target = T_cam_board;
  return t;
}

std::vector<Vec3> chessboardCornerPoints(int cols, int rows, double square_m) {
  std::vector<Vec3> pts;
  pts.reserve(static_cast<std::size_t>(cols * rows));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      pts.emplace_back((c - 0.5 * (cols - 1)) * square_m, (0.5 * (rows - 1) - r) * square_m, 0.0);
  return pts;
}

namespace {

// Resample an ideal pinhole image through the lens: distorted pixel (u, v) shows what the ideal camera saw at
// undistort(u, v) (cv::undistortPoints with P = K gives the ideal pixel).
cv::Mat distortImage(const cv::Mat& ideal, const CameraIntrinsics& cam) {
  const int w = ideal.cols, h = ideal.rows;
  std::vector<cv::Point2f> grid;
  grid.reserve(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) grid.emplace_back(static_cast<float>(x), static_cast<float>(y));
  cv::Mat k(3, 3, CV_64F);
  const Mat3 km = cam.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) k.at<double>(r, c) = km(r, c);
  const cv::Mat d(cam.distortion, true);
  std::vector<cv::Point2f> undist;
  cv::undistortPoints(grid, undist, k, d, cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-6));
  cv::Mat mapXY(h, w, CV_32FC2, undist.data());
  cv::Mat out;
  cv::remap(ideal, out, mapXY, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace

cv::Mat renderScene(const CameraIntrinsics& camera, const std::vector<PlanarTarget>& targets,
                    const RenderSettings& settings) {
  cv::Mat acc(camera.height, camera.width, CV_32FC1, cv::Scalar(static_cast<float>(settings.background)));
  const int ss = std::max(1, settings.supersample);
  const Mat3 k = camera.matrix();
  for (const PlanarTarget& t : targets) {
    const Mat3 r = t.T_cam_target.linear();
    const Vec3 p = t.T_cam_target.translation();
    // Homography plane (X, Y, 1) -> pixel: K [r1 r2 t] (Zhang 2000, eq. 2).
    Mat3 h;
    h.col(0) = r.col(0);
    h.col(1) = r.col(1);
    h.col(2) = p;
    h = k * h;
    const Mat3 hinv = h.inverse();
    const double hw = 0.5 * t.width_m, hh = 0.5 * t.height_m;
    double umin = 1e30, umax = -1e30, vmin = 1e30, vmax = -1e30;
    bool behind = false;
    for (const Vec2& c : {Vec2(-hw, -hh), Vec2(hw, -hh), Vec2(hw, hh), Vec2(-hw, hh)}) {
      const Vec3 pc = t.T_cam_target * Vec3(c.x(), c.y(), 0);
      if (pc.z() <= 1e-3) behind = true;
      const Vec3 q = k * pc;
      umin = std::min(umin, q.x() / q.z());
      umax = std::max(umax, q.x() / q.z());
      vmin = std::min(vmin, q.y() / q.z());
      vmax = std::max(vmax, q.y() / q.z());
    }
    if (behind) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
    const int x1 = std::min(camera.width - 1, static_cast<int>(std::ceil(umax)) + 1);
    const int y0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
    const int y1 = std::min(camera.height - 1, static_cast<int>(std::ceil(vmax)) + 1);
    const int tw = t.texture.cols, th = t.texture.rows;
    const double inv = 1.0 / (ss * ss);
    for (int y = y0; y <= y1; ++y) {
      float* row = acc.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
        double sum = 0;
        int covered = 0;
        for (int sy = 0; sy < ss; ++sy) {
          for (int sx = 0; sx < ss; ++sx) {
            // Pixel (x, y) covers [x - 0.5, x + 0.5] (OpenCV: integer coordinates at pixel centres).
            const double u = x - 0.5 + (sx + 0.5) / ss;
            const double v = y - 0.5 + (sy + 0.5) / ss;
            const Vec3 q = hinv * Vec3(u, v, 1.0);
            if (q.z() == 0) continue;
            const double px = q.x() / q.z(), py = q.y() / q.z();
            const double tx = (px / t.width_m + 0.5) * tw;
            const double ty = (0.5 - py / t.height_m) * th;
            if (tx < 0 || ty < 0 || tx >= tw || ty >= th) continue;
            sum += t.texture.at<std::uint8_t>(static_cast<int>(ty), static_cast<int>(tx));
            ++covered;
          }
        }
        if (covered > 0) row[x] = static_cast<float>(sum * inv + row[x] * (1.0 - covered * inv));
      }
    }
  }
  cv::Mat out;
  acc.convertTo(out, CV_8UC1);
  if (settings.applyDistortion && !camera.distortion.empty()) out = distortImage(out, camera);
  return out;
}

cv::Mat motionBlur(const cv::Mat& image, double length_px, double angle) {
  if (length_px <= 1.0) return image.clone();
  const int n = static_cast<int>(std::ceil(length_px)) | 1;
  cv::Mat kernel(n, n, CV_32FC1, cv::Scalar(0));
  const double c = 0.5 * (n - 1);
  constexpr int kSteps = 64;
  for (int i = 0; i < kSteps; ++i) {
    const double s = (static_cast<double>(i) / (kSteps - 1) - 0.5) * length_px;
    const int kx = static_cast<int>(std::lround(c + s * std::cos(angle)));
    const int ky = static_cast<int>(std::lround(c + s * std::sin(angle)));
    kernel.at<float>(ky, kx) += 1.0f;
  }
  kernel /= cv::sum(kernel)[0];
  cv::Mat out;
  cv::filter2D(image, out, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  return out;
}

cv::Mat addNoise(const cv::Mat& image, double sigma, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat noise(image.size(), CV_32FC(image.channels()));
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  cv::Mat f;
  image.convertTo(f, CV_32F);
  f += noise;
  cv::Mat out;
  f.convertTo(out, image.type());
  return out;
}

cv::Mat exposure(const cv::Mat& image, double gain, double offset) {
  cv::Mat out;
  image.convertTo(out, image.type(), gain, offset);
  return out;
}

Iso3 lookAtTarget(double distance_m, double viewAngle, double roll, const Vec2& offset_px,
                  const CameraIntrinsics* camera) {
  // Frontal: target x -> camera x, target y (up) -> camera -y, target z (towards viewer) -> camera -z.
  const Mat3 frontal = Vec3(1, -1, -1).asDiagonal();
  const Mat3 r = Eigen::AngleAxisd(roll, Vec3::UnitZ()).toRotationMatrix() * frontal *
                 Eigen::AngleAxisd(viewAngle, Vec3::UnitX()).toRotationMatrix();
  Iso3 t = Iso3::Identity();
  t.linear() = r;
  Vec3 p(0, 0, distance_m);
  if (camera != nullptr)
    p = Vec3(offset_px.x() / camera->fx * distance_m, offset_px.y() / camera->fy * distance_m, distance_m);
  t.translation() = p;
  return t;
}

}  // namespace facelight::tracking
