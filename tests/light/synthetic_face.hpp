#pragma once
// A synthetic "face" for oracle tests: a sphere cap of radius r (model pixels) seen from the camera, with a bump
// (a nose) that casts shadows, uniform albedo. Rendering with the estimator's own image model gives images whose
// light is known exactly.
#include <cmath>
#include <cstdint>
#include <vector>

#include "facelight/core/image.hpp"
#include "facelight/light/face_model.hpp"
#include "facelight/light/photometric_stereo.hpp"

namespace facelight::light::testing {

inline FaceModel sphereFace(int w = 84, int h = 96, bool nose = true) {
  FaceModel m;
  m.width = w;
  m.height = h;
  m.scale = 1.0;
  m.cropWidth = w;
  m.cropHeight = h;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  m.normal.assign(n, Vec3f::Zero());
  m.albedo.assign(n, 0.f);
  m.depth.assign(n, 0.f);
  m.valid.assign(n, 0);
  m.reliability.assign(n, 1.f);
  const double cx = (w - 1) / 2.0, cy = (h - 1) / 2.0, r = 0.48 * std::min(w, h) / 0.95;
  std::vector<double> z(n, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = x - cx, dy = y - cy;
      const double rr = r * r - dx * dx - dy * dy;
      if (rr < 0.1 * r * r) continue;
      double depth = -std::sqrt(rr);  // towards the camera is −z
      if (nose) depth -= 10.0 * std::exp(-(dx * dx + dy * dy) / (2 * 6.0 * 6.0));
      z[static_cast<std::size_t>(y) * w + x] = depth;
      m.valid[static_cast<std::size_t>(y) * w + x] = 1;
    }
  for (int y = 1; y < h - 1; ++y)
    for (int x = 1; x < w - 1; ++x) {
      const auto i = static_cast<std::size_t>(y) * w + x;
      if (!m.valid[i] || !m.valid[i - 1] || !m.valid[i + 1] || !m.valid[i - w] || !m.valid[i + w]) continue;
      const double zx = (z[i + 1] - z[i - 1]) / 2, zy = (z[i + w] - z[i - w]) / 2;
      m.normal[i] = Vec3(zx, zy, -1).normalized().cast<float>();
      m.albedo[i] = 1.0f;
      m.depth[i] = static_cast<float>(z[i]);
    }
  for (std::size_t i = 0; i < n; ++i)
    if (m.albedo[i] == 0.f) m.valid[i] = 0, m.normal[i] = Vec3f::Zero(), m.depth[i] = 0;
  return m;
}

/// Renders the model under a directional light (camera frame) plus constant ambient, 8-bit, cast shadows from
/// the horizon map. `R_cam_head` rotates the model's normals into the camera frame; `terminatorOffset` is the shading
/// estimator's τ (the direct term max(0, n·l − τ)/(1 − τ); 0: Lambert).
inline std::vector<std::uint8_t> render(const FaceModel& m, const Vec3& l, double sun, double ambient,
                                        const Mat3& R_cam_head = Mat3::Identity(), double terminatorOffset = 0) {
  const HorizonMap hz = computeHorizonMap(m, 32, std::max(m.width, m.height));
  const Vec3 lh = R_cam_head.transpose() * l;
  std::vector<std::uint8_t> img(m.normal.size(), 0);
  for (std::size_t i = 0; i < img.size(); ++i) {
    if (!m.valid[i]) continue;
    const double tau = terminatorOffset;
    const double d =
        std::max(0.0, (m.normal[i].cast<double>().dot(lh) - tau) / (1 - tau)) * (hz.visible(i, lh) ? 1.0 : 0.0);
    img[i] = static_cast<std::uint8_t>(std::clamp(std::lround(m.albedo[i] * (sun * d + ambient)), 0L, 255L));
  }
  return img;
}

inline ImageView grayView(const std::vector<std::uint8_t>& px, int w, int h) {
  return ImageView{px.data(), w, h, static_cast<std::size_t>(w), PixelFormat::Gray8};
}

}  // namespace facelight::light::testing
