#pragma once
// Reinhard, Stark, Shirley & Ferwerda 2002, "Photographic Tone Reproduction for Digital Images" (SIGGRAPH), the
// global operator, with a CPU implementation and a GLSL ES 3.00 twin (tonemap_glsl.hpp) that agree:
//
//   L̄w = exp( (1/N) Σ log(δ + Lw) )        (eq. 1 — the paper prints the 1/N outside the exp, a known typo:
//                                            banterle/HDR_Toolbox #12; the thesis eq. 4.7 copies it)
//   L  = (a / L̄w) Lw                        (eq. 2, key a, default 0.18)
//   Ld = L (1 + L / L²white) / (1 + L)       (eq. 4; L_white = ∞ gives eq. 3, Ld = L / (1 + L))
//
// Applied to luminance and carried to colour by the ratio C_d = C_w · Ld / Lw (keeps hue; per-channel application
// shifts it, three.js #24011). Luminance: Rec.709 weights (0.2126, 0.7152, 0.0722); the paper used 0.27/0.67/0.06.
//
// Stiff frames, defined (tests/tonemap): a black frame maps to black (L̄w = δ, never log 0); NaN pixels are left
// out of the statistics and written black; +Inf pixels are left out and written white; negative channels (SH
// ringing, denoisers) clamp to 0 before anything else; a 1e6:1 frame is accumulated in double (float sums lose
// 1e-4 over a 4K frame, numerics.md §4). Ld is clamped to [0, 1]. An auto white point that would be 0 (black
// frame) becomes ∞ (eq. 3) instead of a division by zero. A huge finite luminance in a dark frame, whose scaled
// value L overflows float, maps to Ld = 1 (the operator's limit), not ∞/∞ = NaN; a scale beyond float's range is
// refused by uniformsFor (tests/stability, tonemap rows).
#include <cstddef>
#include <span>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::tonemap {

/// A borrowed linear-RGB float image, interleaved R G B, `strideFloats` floats from one row to the next.
struct HdrImageView {
  const float* data = nullptr;
  int width = 0;
  int height = 0;
  std::size_t strideFloats = 0;
  [[nodiscard]] Status validate() const;
};

struct ReinhardParams {
  double key = 0.18;        ///< a; low key 0.09/0.045, high key 0.36/0.72
  double delta = 1e-4;      ///< δ, keeps log finite for black pixels (> 0)
  double whitePoint = 0.0;  ///< L_white in *scaled* luminance; 0 = auto (largest scaled luminance); ∞ = eq. 3
  bool encodeSrgb = false;  ///< apply the sRGB transfer function (IEC 61966-2-1) to the output
};

struct FrameStats {
  double logAverage = 0;    ///< L̄w over the finite pixels
  double maxLuminance = 0;  ///< largest finite Lw
  std::size_t finitePixels = 0;
  std::size_t nanPixels = 0;
  std::size_t infPixels = 0;
  std::size_t negativePixels = 0;  ///< pixels with at least one negative channel (clamped)
};

/// The uniforms the shader needs: scale = a / L̄w and 1/L²white (0 for eq. 3).
struct ReinhardUniforms {
  float scale = 1;
  float invWhite2 = 0;
  bool encodeSrgb = false;
};

[[nodiscard]] double luminance(const Vec3& rgb);
/// Statistics of a frame. `stride` k > 1 measures every k-th pixel of every k-th row (from (0, 0)), about N/k²
/// samples: the log-average and the largest luminance are then estimates, and the counts are of the samples
/// (facelight-stageeval tonemap measures the error this costs). Errors: an invalid view, δ <= 0, stride < 1.
[[nodiscard]] Result<FrameStats> measure(const HdrImageView& img, double delta = 1e-4, int stride = 1);
/// Validates params (key > 0, δ > 0, white >= 0 or ∞) and turns stats into uniforms.
[[nodiscard]] Result<ReinhardUniforms> uniformsFor(const FrameStats& stats, const ReinhardParams& params);

/// The per-pixel operator in float, exactly what the shader computes (the CPU twin).
[[nodiscard]] Vec3f applyPixel(const Vec3f& rgb, const ReinhardUniforms& u);
/// Tone maps a whole frame into `out` (interleaved RGB float, width*height*3, tightly packed).
[[nodiscard]] Status apply(const HdrImageView& img, const ReinhardUniforms& u, std::span<float> out);
/// measure + uniformsFor + apply.
[[nodiscard]] Result<FrameStats> toneMap(const HdrImageView& img, const ReinhardParams& params, std::span<float> out);

}  // namespace facelight::tonemap
