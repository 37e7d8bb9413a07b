// The GLSL ES 3.00 twin of the Reinhard operator, compiled and run on Mesa llvmpipe through EGL surfaceless
// (render/output's SurfacelessOutput), against the CPU twin tonemap::applyPixel, pixel by pixel. Skips when no
// surfaceless GLES 3 context can be created (no Mesa), and says why.
#include <GLES3/gl3.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "facelight/render/output.hpp"
#include "facelight/render/tonemap.hpp"
#include "facelight/render/tonemap_glsl.hpp"
#include "reinhard_gles.hpp"

namespace facelight::tonemap {
namespace {

TEST(ReinhardGles, ShaderMatchesCpuTwinOnLlvmpipe) {
  // The project's own surfaceless output owns the display and the current context (and keeps Mesa's driver
  // resident, so LeakSanitizer can still see what the driver holds at exit); the test draws into its own FBO.
  auto surface = output::SurfacelessOutput::create({8, 8, std::nullopt, false});
  if (!surface) GTEST_SKIP() << "no surfaceless GLES 3 context: " << surface.error().message;
  const bool floatTarget = testing::hasFloatTarget();
  std::printf("GL_RENDERER %s, float render target %s\n", reinterpret_cast<const char*>(glGetString(GL_RENDERER)),
              floatTarget ? "yes" : "no (RGBA8, 1/255 tolerance)");

  // A 64x16 frame spanning 1e-6 … 1e6 with NaN, ±Inf, negative and black pixels.
  const int w = 64, h = 16;
  std::vector<float> rgb(3 * w * h);
  for (int i = 0; i < w * h; ++i) {
    const double t = static_cast<double>(i) / (w * h - 1);
    const float l = static_cast<float>(std::pow(10.0, -6 + 12 * t));
    float c[3] = {l * (0.5f + 0.5f * std::sin(i * 0.1f)), l, l * (0.3f + 0.7f * (i % 7) / 6.0f)};
    if (i == 5) c[0] = NAN;
    if (i == 6) c[1] = INFINITY;
    if (i == 7) c[2] = -2.0f;
    if (i == 8) c[0] = c[1] = c[2] = 0.0f;
    if (i == 9) c[0] = -INFINITY;
    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = c[k];
  }
  const HdrImageView img{rgb.data(), w, h, 3 * static_cast<std::size_t>(w)};
  auto stats = measure(img);
  ASSERT_TRUE(stats.ok());

  for (bool srgb : {false, true}) {
    ReinhardParams params;
    params.encodeSrgb = srgb;
    auto u = uniformsFor(*stats, params);
    ASSERT_TRUE(u.ok());
    auto drawn = testing::drawReinhardShader(rgb, w, h, *u, floatTarget);
    ASSERT_TRUE(drawn.ok()) << drawn.error().message;
    const std::vector<float>& gpu = *drawn;
    const float tol = floatTarget ? (srgb ? 2e-5f : 2e-6f) : 0.6f / 255.0f;
    double worst = 0;
    for (int i = 0; i < w * h; ++i) {
      const Vec3f cpu = applyPixel(Vec3f(rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2]), *u);
      for (int k = 0; k < 3; ++k) {
        const float g = gpu[4 * i + k];
        ASSERT_TRUE(std::isfinite(g)) << "pixel " << i;
        worst = std::max(worst, static_cast<double>(std::abs(g - cpu[k])));
        EXPECT_NEAR(g, cpu[k], tol) << "pixel " << i << " channel " << k << " srgb " << srgb;
      }
    }
    std::printf("sRGB %d: max |GPU - CPU| = %.3g\n", srgb ? 1 : 0, worst);
  }
}

}  // namespace
}  // namespace facelight::tonemap
