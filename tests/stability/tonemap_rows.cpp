// Reinhard tone mapping (render/tonemap) at its stiff frames: a huge finite luminance in a dark frame (its scaled
// value overflows float), channels at float's largest value, black, NaN/Inf/negative pixels, numerics.md §4's
// reference numbers, a 1e6:1 frame's statistics, a scale beyond float's range. The CPU path is float per pixel
// (applyPixel, the shader's twin) over double statistics (measure); the GLSL twin runs the same frames on Mesa
// llvmpipe (EGL surfaceless) where a GLES 3 context can be made. Reference: the operator in long double.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "../tonemap/reinhard_gles.hpp"
#include "facelight/render/output.hpp"
#include "facelight/render/tonemap.hpp"
#include "table.hpp"

namespace facelight::tonemap {
namespace {

using stability::kNone;
using stability::record;
using stability::sci;

/// Reinhard eq. 4 for one pixel in long double, with the frame's uniforms' exact (double) values, clamped as the
/// header promises, carried to colour by the luminance ratio.
Vec3 referencePixel(const Vec3f& in, double scale, double invWhite2) {
  if (std::isnan(in.x()) || std::isnan(in.y()) || std::isnan(in.z())) return Vec3::Zero();
  const long double r = std::max(0.0f, in.x()), g = std::max(0.0f, in.y()), b = std::max(0.0f, in.z());
  if (std::isinf(r) || std::isinf(g) || std::isinf(b)) return Vec3::Ones();
  const long double lw = 0.2126L * r + 0.7152L * g + 0.0722L * b;
  if (!(lw > 0)) return Vec3::Zero();
  const long double l = scale * lw;
  const long double ld = std::clamp(l * (1 + l * invWhite2) / (1 + l), 0.0L, 1.0L);
  return Vec3(static_cast<double>(std::min(1.0L, r * ld / lw)), static_cast<double>(std::min(1.0L, g * ld / lw)),
              static_cast<double>(std::min(1.0L, b * ld / lw)));
}

struct Frame {
  int w = 16, h = 16;
  std::vector<float> rgb;
  [[nodiscard]] HdrImageView view() const { return {rgb.data(), w, h, 3 * static_cast<std::size_t>(w)}; }
};

/// A dark frame (every pixel 1e-3) with pixel 0 set to `hot`.
Frame darkWith(const Vec3f& hot) {
  Frame f;
  f.rgb.assign(3 * static_cast<std::size_t>(f.w * f.h), 1e-3f);
  for (int k = 0; k < 3; ++k) f.rgb[static_cast<std::size_t>(k)] = hot[k];
  return f;
}

/// The frame's pixels by referencePixel, with the exact (double) uniforms of its statistics; empty if refused.
std::vector<Vec3> referenceFrame(const Frame& f, const ReinhardParams& p) {
  auto st = measure(f.view(), p.delta);
  if (!st) return {};
  const double scale = p.key / st->logAverage;
  const double white = p.whitePoint == 0 ? scale * st->maxLuminance : p.whitePoint;
  const double invWhite2 = white > 0 && std::isfinite(white) ? 1 / white / white : 0;
  std::vector<Vec3> ref;
  for (std::size_t i = 0; i < f.rgb.size() / 3; ++i)
    ref.push_back(referencePixel(Vec3f(f.rgb[3 * i], f.rgb[3 * i + 1], f.rgb[3 * i + 2]), scale, invWhite2));
  return ref;
}

/// Max |out − reference| over `out` (`channels` floats per pixel), NaN when any output is not finite or leaves
/// [0, 1] (checked explicitly: std::max would drop a NaN).
double frameError(const std::vector<float>& out, int channels, const std::vector<Vec3>& ref) {
  if (ref.empty() || out.size() < ref.size() * static_cast<std::size_t>(channels)) return NAN;
  double worst = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const float o = out[static_cast<std::size_t>(channels) * i + static_cast<std::size_t>(k)];
      if (!(o >= 0.0f && o <= 1.0f)) return NAN;
      worst = std::max(worst, std::abs(o - ref[i][k]));
    }
  }
  return worst;
}

/// The CPU twin's error over the frame (NaN when refused, not finite or outside [0, 1]).
double cpuError(const Frame& f, const ReinhardParams& p, ReinhardUniforms* uniformsOut = nullptr) {
  auto st = measure(f.view(), p.delta);
  if (!st) return NAN;
  auto u = uniformsFor(*st, p);
  if (!u) return NAN;
  if (uniformsOut) *uniformsOut = *u;
  std::vector<float> out(f.rgb.size());
  if (!apply(f.view(), *u, out)) return NAN;
  return frameError(out, 3, referenceFrame(f, p));
}

TEST(StabilityTonemap, HugeFiniteLuminanceInADarkFrame) {
  // Before the fix: L = scale · 1e37 ≈ 1.6e39 overflows float, eq. 4 gives ∞/∞ and the pixel is NaN.
  for (const float hot : {1e30f, 1e37f, std::numeric_limits<float>::max()}) {
    const double err = cpuError(darkWith(Vec3f(hot, hot, hot)), {});
    record({"render/tonemap", "dark frame (1e-3) with one pixel at " + sci(hot), "16×16 grey, a = 0.18, auto white",
            "eq. 4 in long double, clamped to [0, 1]", kNone, sci(err), "finite, in [0, 1], error < 1e-6", err < 1e-6});
  }
  // One channel at float's max: the luminance sum itself overflows (0.2126 + 0.7152 + 0.0722 rounds above 1).
  const float big = std::numeric_limits<float>::max();
  const double err = cpuError(darkWith(Vec3f(big, big, big * 0.5f)), {});
  record({"render/tonemap", "channels at float's largest value", "(3.4e38, 3.4e38, 1.7e38) in a dark frame",
          "eq. 4 in long double", kNone, sci(err), "finite, in [0, 1], error < 1e-6", err < 1e-6});
}

TEST(StabilityTonemap, DefinedStiffFrames) {
  Frame black;
  black.rgb.assign(3 * 16 * 16, 0.0f);
  record({"render/tonemap", "black frame", "every pixel 0", "0 (L̄w = δ, never log 0)", kNone, sci(cpuError(black, {})),
          "0", cpuError(black, {}) == 0});
  Frame odd = darkWith(Vec3f(std::nanf(""), 1, 1));
  odd.rgb[3] = std::numeric_limits<float>::infinity();
  odd.rgb[7] = -2.0f;
  odd.rgb[9] = -std::numeric_limits<float>::infinity();
  const double e = cpuError(odd, {});
  record({"render/tonemap", "NaN, +Inf, −2 and −Inf channels", "a dark frame with those pixels",
          "the header's rules: NaN → 0, +Inf → 1, negative → 0 (long double)", kNone, sci(e), "< 1e-6", e < 1e-6});
  ReinhardParams tiny;
  tiny.delta = 1e-300;  // black frame: L̄w = 1e-300, a/L̄w = 1.8e299 is no float
  const auto st = measure(black.view(), tiny.delta);
  const auto u = st ? uniformsFor(*st, tiny) : Result<ReinhardUniforms>(makeError("measure failed"));
  record({"render/tonemap", "scale a/L̄w beyond float's range", "black frame, δ = 1e-300",
          "must refuse (the cast to a float uniform would be undefined)",
          u ? "accepted, scale " + sci(u->scale) : "refused", kNone, "refused", !u.ok()});
}

TEST(StabilityTonemap, ReferenceNumbersAndStatistics) {
  // numerics.md §4: Lw = {0.01, 0.1, 1, 10, 100}, a = 0.18, δ = 1e-4: L̄w = 1.00221461, Ld(eq 4) = {0.001793,
  // 0.017644, 0.152341, 0.645926, 1}.
  Frame f;
  f.w = 5;
  f.h = 1;
  for (double l : {0.01, 0.1, 1.0, 10.0, 100.0})
    for (int k = 0; k < 3; ++k) f.rgb.push_back(static_cast<float>(l));
  auto st = measure(f.view());
  ASSERT_TRUE(st.ok());
  const double avgErr = std::abs(st->logAverage - 1.00221461) / 1.00221461;
  ReinhardUniforms u;
  const double err = cpuError(f, {}, &u);
  const double published[5] = {0.001793, 0.017644, 0.152341, 0.645926, 1.0};
  double pubErr = 0;
  for (int i = 0; i < 5; ++i) {
    const Vec3f o = applyPixel(Vec3f(f.rgb[3 * i], f.rgb[3 * i + 1], f.rgb[3 * i + 2]), u);
    pubErr = std::max(pubErr, std::abs(o.y() - published[i]));
  }
  record({"render/tonemap", "numerics.md §4 reference numbers", "Lw = 0.01 … 100, a = 0.18, δ = 1e-4",
          "L̄w = 1.00221461, Ld = 0.001793 … 1 (6 digits); eq. 4 in long double", "L̄w " + sci(avgErr) + " relative",
          sci(err) + " (vs the 6 digits " + sci(pubErr) + ")", "double < 1e-8, float < 1e-6, digits < 1e-6",
          avgErr < 1e-8 && err < 1e-6 && pubErr < 1e-6});
  // A 1e6:1 frame of 512×512: the log-average in double against long double.
  Frame wide;
  wide.w = wide.h = 512;
  long double sum = 0;
  for (int i = 0; i < wide.w * wide.h; ++i) {
    const float l = static_cast<float>(std::pow(10.0, -3 + 6.0 * ((i * 7919) % 1000) / 999.0));
    for (int k = 0; k < 3; ++k) wide.rgb.push_back(l);
    sum += std::log(1e-4L + 0.2126L * l + 0.7152L * l + 0.0722L * l);
  }
  auto sw = measure(wide.view());
  ASSERT_TRUE(sw.ok());
  const double ref = static_cast<double>(std::exp(sum / (wide.w * wide.h)));
  const double rel = std::abs(sw->logAverage - ref) / ref;
  record({"render/tonemap", "log-average of a 1e6:1 frame", "512×512, luminance 1e-3 … 1e3", "Σ log in long double",
          sci(rel) + " relative", kNone, "< 1e-12", rel < 1e-12});
}

// ---- the GLSL twin on llvmpipe (tests/tonemap/reinhard_gles.hpp draws it) ---------------------------------------

TEST(StabilityTonemapGlsl, TheShaderOnTheSameStiffFrames) {
  auto surface = output::SurfacelessOutput::create({8, 8, std::nullopt, false});
  if (!surface) GTEST_SKIP() << "no surfaceless GLES 3 context: " << surface.error().message;
  if (!testing::hasFloatTarget()) GTEST_SKIP() << "no float render target";
  const float big = std::numeric_limits<float>::max();
  struct Case {
    const char* name;
    Frame frame;
  };
  Frame odd = darkWith(Vec3f(std::nanf(""), 1, 1));
  odd.rgb[3] = std::numeric_limits<float>::infinity();
  odd.rgb[7] = -2.0f;
  for (const Case& c : {Case{"GLSL: dark frame with one pixel at 1e37", darkWith(Vec3f(1e37f, 1e37f, 1e37f))},
                        Case{"GLSL: channels at float's largest value", darkWith(Vec3f(big, big, big * 0.5f))},
                        Case{"GLSL: NaN, +Inf and −2 channels", odd}}) {
    auto st = measure(c.frame.view());
    ASSERT_TRUE(st.ok());
    auto u = uniformsFor(*st, {});
    ASSERT_TRUE(u.ok());
    const auto drawn = testing::drawReinhardShader(c.frame.rgb, c.frame.w, c.frame.h, *u, true);
    ASSERT_TRUE(drawn.ok()) << drawn.error().message;
    const double worst = frameError(*drawn, 4, referenceFrame(c.frame, {}));
    record({"render/tonemap (GLSL)", c.name, "16×16 on Mesa llvmpipe, RGBA32F target",
            "eq. 4 in long double (as the CPU twin's rows)", kNone, sci(worst), "finite, in [0, 1], error < 1e-6",
            worst < 1e-6});
  }
}

}  // namespace
}  // namespace facelight::tonemap
