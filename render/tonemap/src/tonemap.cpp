#include "facelight/render/tonemap.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace facelight::tonemap {
namespace {

float srgb(float c) { return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f; }

}  // namespace

Status HdrImageView::validate() const {
  if (data == nullptr) return makeError("tonemap: image data is null");
  if (width <= 0 || height <= 0) {
    return makeError("tonemap: image size " + std::to_string(width) + "x" + std::to_string(height) + " is empty");
  }
  if (strideFloats < 3 * static_cast<std::size_t>(width)) {
    return makeError("tonemap: stride " + std::to_string(strideFloats) + " floats is shorter than a row of " +
                     std::to_string(width) + " RGB pixels");
  }
  return {};
}

double luminance(const Vec3& rgb) { return 0.2126 * rgb.x() + 0.7152 * rgb.y() + 0.0722 * rgb.z(); }

Result<FrameStats> measure(const HdrImageView& img, double delta, int stride) {
  if (auto s = img.validate(); !s) return s.error();
  if (!(delta > 0) || !std::isfinite(delta)) return makeError("tonemap: delta must be finite and > 0");
  if (stride < 1) return makeError("tonemap: stride " + std::to_string(stride) + " must be >= 1");
  FrameStats st;
  // Log sum in double with Kahan compensation (numerics.md §4: 1e-12 relative over 8.3 Mpx).
  double sum = 0, comp = 0;
  // Indices in size_t: y + stride cannot overflow for any int stride.
  const auto k = static_cast<std::size_t>(stride), w = static_cast<std::size_t>(img.width);
  for (std::size_t y = 0; y < static_cast<std::size_t>(img.height); y += k) {
    const float* row = img.data + y * img.strideFloats;
    for (std::size_t x = 0; x < w; x += k) {
      const float* p = row + 3 * x;
      if (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2])) {
        ++st.nanPixels;
        continue;
      }
      if (p[0] < 0 || p[1] < 0 || p[2] < 0) ++st.negativePixels;
      const Vec3 c = Vec3(p[0], p[1], p[2]).cwiseMax(0.0);
      if (!c.allFinite()) {
        ++st.infPixels;
        continue;
      }
      const double lw = luminance(c);
      st.maxLuminance = std::max(st.maxLuminance, lw);
      const double term = std::log(delta + lw) - comp;
      const double t = sum + term;
      comp = (t - sum) - term;
      sum = t;
      ++st.finitePixels;
    }
  }
  st.logAverage = st.finitePixels > 0 ? std::exp(sum / static_cast<double>(st.finitePixels)) : delta;
  return st;
}

Result<ReinhardUniforms> uniformsFor(const FrameStats& stats, const ReinhardParams& params) {
  if (!(params.key > 0) || !std::isfinite(params.key)) return makeError("tonemap: key must be finite and > 0");
  if (!(params.whitePoint >= 0)) return makeError("tonemap: white point must be >= 0 (0 = auto, inf = none)");
  if (!(stats.logAverage > 0) || !std::isfinite(stats.logAverage)) {
    return makeError("tonemap: log-average luminance " + std::to_string(stats.logAverage) + " is not positive");
  }
  ReinhardUniforms u;
  const double scale = params.key / stats.logAverage;
  // The uniforms are floats: a value beyond float's range is refused (the cast would be undefined), not wrapped.
  constexpr double kFloatMax = std::numeric_limits<float>::max();
  if (!(scale <= kFloatMax)) {
    return makeError("tonemap: scale a/Lw_avg = " + std::to_string(scale) +
                     " exceeds float's range (a black frame with a tiny delta?); raise delta");
  }
  u.scale = static_cast<float>(scale);
  double white = params.whitePoint == 0 ? scale * stats.maxLuminance : params.whitePoint;
  // An auto white of 0 (black frame) or any non-positive white would divide by zero: use eq. 3 instead. A white so
  // small that 1/white² passes float's range is held at float's largest value (every lit pixel then maps to 1).
  u.invWhite2 = (white > 0 && std::isfinite(white)) ? static_cast<float>(std::min(1 / white / white, kFloatMax)) : 0.0f;
  u.encodeSrgb = params.encodeSrgb;
  return u;
}

Vec3f applyPixel(const Vec3f& in, const ReinhardUniforms& u) {
  if (std::isnan(in.x()) || std::isnan(in.y()) || std::isnan(in.z())) return Vec3f::Zero();
  const Vec3f hdr = in.cwiseMax(0.0f);
  if (!hdr.allFinite()) return Vec3f::Ones();
  // Channels above 1e30 are normalised by the largest (h · sc = hdr) so that their weighted sum cannot overflow.
  const float m = hdr.maxCoeff();
  const bool huge = m > 1.0e30f;
  const Vec3f h = huge ? Vec3f(hdr / m) : hdr;
  const float sc = huge ? m : 1.0f;
  const float lw = 0.2126f * h.x() + 0.7152f * h.y() + 0.0722f * h.z();  // luminance / sc
  if (!(lw > 0.0f)) return Vec3f::Zero();
  // L = scale · sc · lw. Above 1e30 eq. 4 is 1 to float's precision (it is >= L/(1 + L)); computed, an L beyond
  // float's range (a huge finite luminance in a dark frame) would give ∞/∞ = NaN.
  const float t = u.scale * lw;
  float ld = 1.0f;
  if (!(t > 0.0f && sc > 1.0e30f / t)) {
    const float l = t * sc;
    ld = std::clamp(l * (1.0f + l * u.invWhite2) / (1.0f + l), 0.0f, 1.0f);
  }
  Vec3f c = (h * (ld / lw)).cwiseMin(1.0f);
  if (u.encodeSrgb) c = Vec3f(srgb(c.x()), srgb(c.y()), srgb(c.z()));
  return c;
}

Status apply(const HdrImageView& img, const ReinhardUniforms& u, std::span<float> out) {
  if (auto s = img.validate(); !s) return s;
  const std::size_t need = 3 * static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  if (out.size() < need) {
    return makeError("tonemap: output holds " + std::to_string(out.size()) + " floats, the frame needs " +
                     std::to_string(need));
  }
  for (int y = 0; y < img.height; ++y) {
    const float* row = img.data + static_cast<std::size_t>(y) * img.strideFloats;
    float* o = out.data() + 3 * static_cast<std::size_t>(y) * static_cast<std::size_t>(img.width);
    for (int x = 0; x < img.width; ++x) {
      const Vec3f c = applyPixel(Vec3f(row[3 * x], row[3 * x + 1], row[3 * x + 2]), u);
      o[3 * x] = c.x();
      o[3 * x + 1] = c.y();
      o[3 * x + 2] = c.z();
    }
  }
  return {};
}

Result<FrameStats> toneMap(const HdrImageView& img, const ReinhardParams& params, std::span<float> out) {
  auto st = measure(img, params.delta);
  if (!st) return st.error();
  auto u = uniformsFor(*st, params);
  if (!u) return u.error();
  if (auto s = apply(img, *u, out); !s) return s.error();
  return st;
}

}  // namespace facelight::tonemap
