// The synthetic-face renderer of `facelight-eval synth` (firmware/synth/include/facelight/synth/face_render.hpp)
// against oracles: exact Lambert values on a sphere, the SH irradiance of radiance fields with closed-form irradiance,
// cast shadows of a wall and agreement with the estimator's independent horizon map, noise statistics, gamma and
// clipping, head rotation, and the shading estimator recovering the light of a rendered mean face.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "facelight/light/shading_estimator.hpp"
#include "facelight/synth/face_render.hpp"
#include "synthetic_face.hpp"

using namespace facelight;
using namespace facelight::synth;

namespace {

Lighting oneLight(const Vec3& d, double s = 1.0) {
  Lighting l;
  l.lights.push_back(DirectionalLight{d.normalized(), s, 0, 1});
  return l;
}

// A flat wall facing the camera (depth 0) with a ridge x ∈ [30, 32] standing 10 pixels towards the camera.
TrueFace wallFace() {
  TrueFace f;
  f.width = 64;
  f.height = 16;
  const std::size_t n = static_cast<std::size_t>(f.width) * f.height;
  f.normal.assign(n, Vec3f(0, 0, -1));
  f.albedo.assign(n, 1.f);
  f.depth.assign(n, 0.f);
  f.valid.assign(n, 1);
  for (int y = 0; y < f.height; ++y)
    for (int x = 30; x <= 32; ++x) f.depth[f.index(x, y)] = -10.f;
  return f;
}

std::optional<light::FaceModel> shippedModel() {
  std::ifstream in(std::filesystem::path(FACELIGHT_SOURCE_DIR) / "assets" / "face_model.flfm", std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto m = light::parseFaceModel(bytes);
  if (!m) return std::nullopt;
  return *m;
}

}  // namespace

TEST(SynthRender, SphereRendersExactLambert) {
  const TrueFace f = trueFaceFromModel(light::testing::sphereFace(84, 96, false));
  for (const Vec3& l : {Vec3(0, 0, -1), Vec3(0.5, -0.3, -0.8), Vec3(-0.9, 0.2, -0.4)}) {
    const Lighting lighting = oneLight(l, 1.7);
    const auto lin = shadeLinear(f, lighting, Quat::Identity(), true);  // a convex cap never shadows itself
    RenderSettings rs;
    rs.exposure = 120;
    const auto img = renderFromLinear(f, lin, rs);
    int lit = 0;
    for (std::size_t i = 0; i < lin.size(); ++i) {
      if (!f.valid[i]) continue;
      const double expect = f.albedo[i] * 1.7 * std::max(0.0, f.normal[i].cast<double>().dot(l.normalized()));
      ASSERT_NEAR(lin[i], expect, 1e-9) << "pixel " << i;
      ASSERT_EQ(img[i], static_cast<std::uint8_t>(std::clamp(std::lround(120 * expect), 0L, 255L)));
      lit += expect > 0;
    }
    EXPECT_GT(lit, 1000);
  }
}

TEST(SynthRender, ShIrradianceMatchesClosedForms) {
  // Constant radiance c: E = π c on every normal.
  const Sh9 c = projectRadiance([](const Vec3&) { return 2.0; });
  // Linear radiance a + b (ω·d): E(n) = π a + (2π/3) b (n·d) (only bands 0 and 1; Ramamoorthi & Hanrahan 2001).
  const Vec3 d = Vec3(0.3, -0.8, 0.5).normalized();
  const Sh9 lin = projectRadiance([&](const Vec3& w) { return 1.0 + 0.5 * w.dot(d); });
  for (const Vec3& n : light::fibonacciSphere(50)) {
    EXPECT_NEAR(shIrradiance(c, n), 2 * kPi, 1e-3);
    EXPECT_NEAR(shIrradiance(lin, n), kPi + 2 * kPi / 3 * 0.5 * n.dot(d), 2e-3);
  }
  // Gershun's light vector of the linear field: ∫ (a + b ω·d) ω dω = (4π/3) b d; a directional light adds s·l.
  Lighting l = oneLight(Vec3(0, 0, -1), 0.7);
  l.ambient = lin;
  const Vec3 v = lightVector(l);
  EXPECT_NEAR((v - (4 * kPi / 3 * 0.5 * d + 0.7 * Vec3(0, 0, -1))).norm(), 0, 2e-3);
}

TEST(SynthRender, WallCastsTheShadowGeometrySays) {
  const TrueFace f = wallFace();
  // Light towards +x, 45° from the camera axis: the ridge (10 high) shades the 9 pixels on its −x side (the 10th
  // sees the light graze the ridge's top).
  const Vec3 l = Vec3(1, 0, -1).normalized();
  for (int x = 0; x < 30; ++x) EXPECT_EQ(visibleFrom(f, x, 8, l), 30 - x >= 10) << "x=" << x;  // grazing: lit
  // From −x the same pixels see the light; the pixels beyond the ridge are the shaded ones.
  const Vec3 m = Vec3(-1, 0, -1).normalized();
  for (int x = 0; x < 30; ++x) EXPECT_TRUE(visibleFrom(f, x, 8, m)) << "x=" << x;
  for (int x = 33; x < 64; ++x) EXPECT_EQ(visibleFrom(f, x, 8, m), x - 32 >= 10) << "x=" << x;
  // The rendered image agrees: shaded pixels are black without ambient.
  const auto lin = shadeLinear(f, oneLight(l), Quat::Identity(), true);
  EXPECT_EQ(lin[f.index(25, 8)], 0.0);
  EXPECT_NEAR(lin[f.index(10, 8)], std::sqrt(0.5), 1e-12);
}

TEST(SynthRender, CastShadowsAgreeWithTheHorizonMap) {
  // Max 1988's horizon map (the estimator's, pipeline/light) is an independent implementation of the same test.
  const light::FaceModel m = light::testing::sphereFace(84, 96, true);
  const TrueFace f = trueFaceFromModel(m);
  const light::HorizonMap hz = light::computeHorizonMap(m, 128, 200);
  std::size_t tested = 0, agree = 0, shadowed = 0;
  for (const Vec3& l0 : {Vec3(0.8, 0.1, -0.6), Vec3(-0.5, -0.7, -0.5), Vec3(0.1, 0.9, -0.4)}) {
    const Vec3 l = l0.normalized();
    for (int y = 0; y < m.height; ++y)
      for (int x = 0; x < m.width; ++x) {
        const auto i = m.index(x, y);
        if (!m.valid[i] || m.normal[i].cast<double>().dot(l) <= 0.05) continue;
        const bool a = visibleFrom(f, x, y, l), b = hz.visible(i, l);
        ++tested;
        agree += a == b;
        shadowed += !a;
      }
  }
  EXPECT_GT(shadowed, 50u);  // the nose does shade the cheek
  EXPECT_GT(static_cast<double>(agree) / static_cast<double>(tested), 0.97);
}

TEST(SynthRender, NoiseGammaAndClipping) {
  TrueFace f = wallFace();
  std::fill(f.depth.begin(), f.depth.end(), 0.f);
  std::vector<double> lin(f.normal.size(), 100.0);
  RenderSettings rs;
  rs.readNoise = 4;
  rs.seed = 7;
  const auto img = renderFromLinear(f, lin, rs);
  double mean = 0, var = 0;
  for (auto v : img) mean += v;
  mean /= static_cast<double>(img.size());
  for (auto v : img) var += (v - mean) * (v - mean);
  var /= static_cast<double>(img.size() - 1);
  EXPECT_NEAR(mean, 100, 0.5);
  EXPECT_NEAR(std::sqrt(var), std::sqrt(16 + 1.0 / 12), 0.3);  // + uniform rounding noise
  EXPECT_EQ(renderFromLinear(f, lin, rs), img);                // the seed makes it reproducible
  rs.readNoise = 0;
  rs.gamma = 2.2;
  std::fill(lin.begin(), lin.end(), 64.0);
  EXPECT_EQ(renderFromLinear(f, lin, rs)[0],
            static_cast<std::uint8_t>(std::lround(255 * std::pow(64 / 255.0, 1 / 2.2))));
  rs.gamma = 1;
  std::fill(lin.begin(), lin.end(), 400.0);
  EXPECT_EQ(renderFromLinear(f, lin, rs)[0], 255);
  std::fill(lin.begin(), lin.end(), -5.0);
  EXPECT_EQ(renderFromLinear(f, lin, rs)[0], 0);
}

TEST(SynthRender, RotatedHeadIsTheFrontalFaceUnderTheCounterRotatedLight) {
  // In the frontalised crop, pixel p shows head point p with camera normal R·n: ρ max(R n · l) = ρ max(n · Rᵀ l).
  const light::FaceModel m = light::testing::sphereFace(84, 96, false);
  const TrueFace f = trueFaceFromModel(m);
  const Quat R(Eigen::AngleAxisd(degToRad(10), Vec3::UnitZ()) * Eigen::AngleAxisd(degToRad(20), Vec3::UnitY()));
  const Vec3 l = Vec3(0.3, -0.4, -0.8).normalized();
  RenderSettings rs;
  rs.exposure = 200;
  rs.R_cam_head = R;
  const auto rotated = renderImage(f, oneLight(l), rs);
  rs.R_cam_head = Quat::Identity();
  const auto frontal = renderImage(f, oneLight(R.toRotationMatrix().transpose() * l), rs);
  EXPECT_EQ(renderImage(f, oneLight(l), rs),
            renderFromLinear(f, shadeLinear(f, oneLight(l), Quat::Identity(), true), rs));
  int tested = 0, bad = 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      // Interior pixels: well inside the cap, so neither the silhouette nor the warp's border reaches them.
      if (std::hypot(x - (m.width - 1) / 2.0, y - (m.height - 1) / 2.0) > 25) continue;
      ++tested;
      bad += std::abs(rotated[m.index(x, y)] - frontal[m.index(x, y)]) > 2;
    }
  EXPECT_GT(tested, 1500);
  EXPECT_LT(bad, tested / 100) << bad << " of " << tested << " differ by more than 2 levels";
}

TEST(SynthRender, ShadingEstimatorRecoversTheLightOfARenderedMeanFace) {
  const auto model = shippedModel();
  if (!model) GTEST_SKIP() << "assets/face_model.flfm absent or unreadable";
  // The mean face at the crop's resolution is the rendered face; the estimator sees it with the model itself.
  const TrueFace f = trueFaceFromModel(light::resampleFaceModel(*model, 1.0));
  // Without cast shadows on either side the fit is the renderer's inverse: within 0.25° (measured ≤ 0.15°). With
  // them, the renderer marches each pixel's ray over the crop-resolution depth while the estimator reads a horizon map
  // of the model's half-resolution depth in 64 azimuth bins, so a shadow's edge differs by a pixel or a bin: within 2°
  // (measured 1.61° for the light from the upper left, which the nose and brow shadow most; the others ≤ 0.13°).
  for (const bool shadows : {false, true}) {
    light::ShadingSettings lambert = light::lambertianRenderSettings();  // the renderer renders the model
    lambert.castShadows = shadows;
    light::ShadingEstimator est(*model, lambert);
    for (const Vec3& l0 : {Vec3(0, 0, -1), Vec3(0.5, -0.4, -0.75), Vec3(-0.7, -0.2, -0.6), Vec3(0.2, 0.5, -0.8)}) {
      const Vec3 l = l0.normalized();
      RenderSettings rs;
      const auto lin = shadeLinear(f, oneLight(l), Quat::Identity(), shadows);
      rs.exposure = exposureFor(f, lin, 0.99, 230);
      const auto img = renderFromLinear(f, lin, rs);
      const ImageView view{img.data(), f.width, f.height, static_cast<std::size_t>(f.width), PixelFormat::Gray8};
      const LightEstimate e = est.estimate(view, light::alignedCropObservation());
      ASSERT_TRUE(e.valid) << e.failure;
      ASSERT_FALSE(e.lights.empty());
      EXPECT_LT(radToDeg(angleBetween(e.lights.front().direction, l)), shadows ? 2.0 : 0.25)
          << l.transpose() << (shadows ? " with" : " without") << " cast shadows";
    }
  }
}
