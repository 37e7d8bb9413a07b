#include "facelight/daemon/marker_light.hpp"

#include <algorithm>
#include <cmath>

#include "facelight/tracking/synthetic.hpp"

namespace facelight::daemon {

Result<MarkerCellTemplate> markerCellTemplate(const tracking::TagLayout& layout) {
  if (Status s = layout.validate(); !s) return makeError("marker cells: " + s.error().message);
  auto family = tracking::tagFamilyInfo(layout.family);
  if (!family) return makeError("marker cells: " + family.error().message);
  MarkerCellTemplate t;
  for (const tracking::LayoutTag& tag : layout.tags) {
    auto bitmap = tracking::tagBitmap(*family, tag.id);
    if (!bitmap) return makeError("marker cells: tag " + std::to_string(tag.id) + ": " + bitmap.error().message);
    const int W = bitmap->cols;
    const double cell = tag.size_m / family->widthAtBorder;
    const Mat3 R = tag.T_layout_tag.linear();
    for (int r = 0; r < W; ++r)
      for (int c = 0; c < W; ++c) {
        const bool w = bitmap->at<std::uint8_t>(r, c) > 127;
        MarkerCellTemplate::Cell k;
        const Vec3 p_tag((c + 0.5 - W / 2.0) * cell, (W / 2.0 - r - 0.5) * cell, 0);
        k.centre_marker = tag.T_layout_tag * p_tag;
        k.edgeU_marker = R * Vec3(0.5 * cell, 0, 0);
        k.edgeV_marker = R * Vec3(0, 0.5 * cell, 0);
        k.white = w;
        t.cells.push_back(k);
      }
  }
  return t;
}

namespace {

// R, G, B (0..255) of one pixel; the YUV formats as the renderer's background shader converts them.
std::array<double, 3> rgbAt(const ImageView& f, int x, int y) {
  const std::uint8_t* row = f.data + static_cast<std::size_t>(y) * f.stride;
  auto yuv = [](double Y, double U, double V) {
    Y = 1.164383 * (Y - 16);
    U -= 128;
    V -= 128;
    auto c = [](double v) { return std::clamp(v, 0.0, 255.0); };
    return std::array<double, 3>{c(Y + 1.596027 * V), c(Y - 0.391762 * U - 0.812968 * V), c(Y + 2.017232 * U)};
  };
  switch (f.format) {
    case PixelFormat::Gray8: return {double(row[x]), double(row[x]), double(row[x])};
    case PixelFormat::Rgb8: return {double(row[3 * x]), double(row[3 * x + 1]), double(row[3 * x + 2])};
    case PixelFormat::Bgr8: return {double(row[3 * x + 2]), double(row[3 * x + 1]), double(row[3 * x])};
    case PixelFormat::Yuyv: {
      const std::uint8_t* p = row + 4 * (x / 2);
      return yuv(x % 2 == 0 ? p[0] : p[2], p[1], p[3]);
    }
    case PixelFormat::Nv12: {
      const std::uint8_t* uv =
          f.data + static_cast<std::size_t>(f.height) * f.stride + static_cast<std::size_t>(y / 2) * f.stride;
      return yuv(row[x], uv[2 * (x / 2)], uv[2 * (x / 2) + 1]);
    }
  }
  return {0, 0, 0};
}

}  // namespace

std::vector<photometry::MarkerCellSample> sampleMarkerCells(const ImageView& frame,
                                                            const tracking::CameraIntrinsics& camera,
                                                            const Iso3& T_cam_marker, const MarkerCellTemplate& cells,
                                                            double minCell_px) {
  std::vector<photometry::MarkerCellSample> out;
  if (!frame.data || frame.width <= 0 || frame.height <= 0) return out;
  for (const auto& cell : cells.cells) {
    const Vec3 c = T_cam_marker * cell.centre_marker;
    const Vec3 u = T_cam_marker * (cell.centre_marker + cell.edgeU_marker);
    const Vec3 v = T_cam_marker * (cell.centre_marker + cell.edgeV_marker);
    if (c.z() <= 0.01 || u.z() <= 0.01 || v.z() <= 0.01) continue;
    const Vec2 pc = camera.project(c), pu = camera.project(u), pv = camera.project(v);
    const double half = std::min((pu - pc).norm(), (pv - pc).norm());  // half the cell's narrower side, pixels
    if (!(2 * half >= minCell_px)) continue;
    const int r = std::max(0, static_cast<int>(std::floor(half / 3)));  // the central third: (2r+1)² pixels
    const int x0 = static_cast<int>(std::lround(pc.x())), y0 = static_cast<int>(std::lround(pc.y()));
    if (x0 - r < 0 || y0 - r < 0 || x0 + r >= frame.width || y0 + r >= frame.height) continue;
    photometry::MarkerCellSample s;
    s.white = cell.white;
    for (int y = y0 - r; y <= y0 + r; ++y)
      for (int x = x0 - r; x <= x0 + r; ++x) {
        const auto px = rgbAt(frame, x, y);
        for (std::size_t ch = 0; ch < 3; ++ch) s.codes[ch] += px[ch];
      }
    const double n = (2.0 * r + 1) * (2.0 * r + 1);
    for (double& v2 : s.codes) v2 /= n;
    out.push_back(s);
  }
  return out;
}

}  // namespace facelight::daemon
