// The scan sweep's brute-force reference tracer (firmware/renderdemo/path_reference.hpp) against closed forms, no GL:
//   - a flat square of albedo ρ facing up, a sun at elevation 60° and a constant-radiance sky L, nothing else:
//     L_o = ρ/π (E sin 60° + π L) exactly (every sky ray is free, the cosine-weighted estimator sums to π L);
//   - the same square's shadow on the ground plane: the shadow catcher's ratio E_sky/(E_sun cos θ + E_sky), 1 outside;
//   - a receiver under a parallel square occluder, sun at the zenith: a point in its shadow gets only the sky term
//     ρ L (1 − F) and a lit point ρ/π (E + π L (1 − F')), F the form factor from a differential area to a parallel
//     rectangle (Siegel & Howell, "Thermal Radiation Heat Transfer", the corner configuration, summed with signs);
//   - the per-vertex variant interpolates the given vertex irradiance barycentrically; pictures are tone mapped by
//     tonemap::applyPixel and the background is the flat colour.
#include "path_reference.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace fr = facelight::renderdemo;
namespace fm = facelight::mesh;
using facelight::kPi;
using facelight::Vec3;
using facelight::Vec3f;

namespace {

/// A square of side 2·half at height z facing +z (two triangles), centred at (cx, 0).
fm::Mesh square(float half, float z, float cx = 0) {
  fm::Mesh m;
  m.positions = {{cx - half, -half, z}, {cx + half, -half, z}, {cx + half, half, z}, {cx - half, half, z}};
  m.normals.assign(4, Vec3f(0, 0, 1));
  m.indices = {0, 1, 2, 0, 2, 3};
  m.albedo = Vec3f(0.5f, 0.4f, 0.3f);
  return m;
}

fr::PathLight light(const Vec3& sunDir, const Vec3& e, const Vec3& sky) {
  fr::PathLight l;
  l.sunDirection = sunDir.normalized();
  l.sunIrradiance = e;
  l.skyRadiance = [sky](const Vec3&) { return sky; };
  return l;
}

fr::PathReferenceOptions quiet(int samples) {
  fr::PathReferenceOptions o;
  o.skySamples = samples;
  o.label.clear();
  return o;
}

/// Form factor from a differential area to a parallel rectangle at height h with one corner above it, sides a, b.
double cornerFactor(double a, double b, double h) {
  const double x = a / h, y = b / h;
  const double sx = std::sqrt(1 + x * x), sy = std::sqrt(1 + y * y);
  return (x / sx * std::atan(y / sx) + y / sy * std::atan(x / sy)) / (2 * kPi);
}
/// The parallel rectangle [x1, x2] × [y1, y2] (relative to the point below) at height h, by signed corners.
double rectangleFactor(double x1, double x2, double y1, double y2, double h) {
  auto g = [h](double x, double y) {
    return std::copysign(1.0, x) * std::copysign(1.0, y) * cornerFactor(std::fabs(x), std::fabs(y), h);
  };
  return g(x2, y2) - g(x1, y2) - g(x2, y1) + g(x1, y1);
}

Vec3 towards(const Vec3& from, const Vec3& to) { return (to - from).normalized(); }

fr::PixelSample traced(const fr::PathReference& r, const Vec3& eye, const Vec3& direction,
                       std::span<const Vec3f> vertexSky = {}) {
  auto s = r.trace(eye, direction, vertexSky);
  EXPECT_TRUE(s) << s.error().message;
  return s ? *s : fr::PixelSample{};
}

fr::TracedImage imaged(const fr::PathReference& r, const facelight::gl::Camera& c) {
  auto img = r.image(c);
  EXPECT_TRUE(img) << img.error().message;
  return img ? std::move(*img) : fr::TracedImage{};
}

const Vec3 kE(10, 9, 8);
const Vec3 kSky(2, 1.5, 1);
const Vec3 kAlbedo(0.5, 0.4, 0.3);

}  // namespace

TEST(PathReference, LitSquareUnderAConstantSkyIsRhoOverPiTimesSunPlusPiL) {
  const double el = 60 * kPi / 180;
  const Vec3 sun(std::cos(el), 0, std::sin(el));
  auto ref = fr::PathReference::create(square(1, 0.5f), {}, light(sun, kE, kSky), quiet(256));
  ASSERT_TRUE(ref) << ref.error().message;
  const Vec3 eye(0, -3, 2);
  for (const Vec3& target : {Vec3(0, 0, 0.5), Vec3(0.7, 0.3, 0.5), Vec3(-0.9, -0.8, 0.5)}) {
    const fr::PixelSample s = traced(**ref, eye, towards(eye, target));
    ASSERT_EQ(s.kind, fr::PixelKind::Object);
    EXPECT_EQ(s.sunVisibility, 1.0);
    const Vec3 expected = kAlbedo.cwiseProduct(kE * std::sin(el) + kPi * kSky) / kPi;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.radiance[c], expected[c], 1e-5 * expected[c]) << c;
  }
}

TEST(PathReference, TheSquaresShadowOnTheGroundIsTheShadowCatchersRatio) {
  const double el = 60 * kPi / 180;
  const Vec3 sun(std::cos(el), 0, std::sin(el));
  auto ref = fr::PathReference::create(square(1, 0.5f), {}, light(sun, kE, kSky), quiet(256));
  ASSERT_TRUE(ref) << ref.error().message;
  const double skyY = facelight::tonemap::luminance(kPi * kSky);
  EXPECT_NEAR((*ref)->groundSkyLuminance(), skyY, 1e-6 * skyY);
  const double sunY = facelight::tonemap::luminance(kE) * std::sin(el);
  const Vec3 eye(-4, 0, 1);
  // (−1.2, 0, 0) towards the sun meets the square at x = −1.2 + 0.5 / tan 60° = −0.91: shadowed. (−3, 0, 0): lit.
  const fr::PixelSample shadowed = traced(**ref, eye, towards(eye, Vec3(-1.2, 0, 0)));
  ASSERT_EQ(shadowed.kind, fr::PixelKind::Ground);
  EXPECT_NEAR(shadowed.groundRatio, skyY / (sunY + skyY), 1e-6);
  const fr::PixelSample lit = traced(**ref, eye, towards(eye, Vec3(-3, 0, 0)));
  ASSERT_EQ(lit.kind, fr::PixelKind::Ground);
  EXPECT_EQ(lit.groundRatio, 1.0);
  // Beyond the ground quad and above the horizon: the background.
  EXPECT_EQ(traced(**ref, eye, towards(eye, Vec3(-20, 0, 0))).kind, fr::PixelKind::Background);
  EXPECT_EQ(traced(**ref, eye, Vec3(1, 0, 0)).kind, fr::PixelKind::Background);
}

TEST(PathReference, UnderASquareOccluderTheShadowGetsTheSkyTermOnlyReducedByTheFormFactor) {
  fm::Mesh m = square(2, 0.1f);
  fm::Mesh occluder = square(0.2f, 0.5f);
  for (auto& i : occluder.indices) i += 4;
  m.positions.insert(m.positions.end(), occluder.positions.begin(), occluder.positions.end());
  m.normals.insert(m.normals.end(), occluder.normals.begin(), occluder.normals.end());
  m.indices.insert(m.indices.end(), occluder.indices.begin(), occluder.indices.end());
  auto ref = fr::PathReference::create(m, {}, light(Vec3(0, 0, 1), kE, kSky), quiet(1024));
  ASSERT_TRUE(ref) << ref.error().message;
  const double h = 0.4;
  const Vec3 eye(3, 0.2, 0.6);  // low enough to see under the occluder
  {
    const fr::PixelSample s = traced(**ref, eye, towards(eye, Vec3(0, 0, 0.1)));
    ASSERT_EQ(s.kind, fr::PixelKind::Object);
    EXPECT_EQ(s.sunVisibility, 0.0);
    const double free = 1 - rectangleFactor(-0.2, 0.2, -0.2, 0.2, h);
    EXPECT_NEAR(free, 0.76, 0.01);  // 4 corners of F(0.5, 0.5) = 0.0599
    const Vec3 expected = kAlbedo.cwiseProduct(kSky) * free;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.radiance[c], expected[c], 0.01 * kAlbedo[c] * kSky[c]) << c;
  }
  {
    const fr::PixelSample s = traced(**ref, eye, towards(eye, Vec3(0.5, 0, 0.1)));
    ASSERT_EQ(s.kind, fr::PixelKind::Object);
    EXPECT_EQ(s.sunVisibility, 1.0);
    const double free = 1 - rectangleFactor(-0.7, -0.3, -0.2, 0.2, h);
    const Vec3 expected = kAlbedo.cwiseProduct(kE + kPi * kSky * free) / kPi;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.radiance[c], expected[c], 0.01 * kAlbedo[c] * kSky[c]) << c;
  }
}

TEST(PathReference, PerVertexSkyIsInterpolatedAndPicturesAreToneMappedOverTheBackground) {
  const Vec3 sun(0, 0, 1);
  fr::PathReferenceOptions o = quiet(64);
  o.ground = false;
  auto ref = fr::PathReference::create(square(1, 0.5f), {}, light(sun, kE, kSky), o);
  ASSERT_TRUE(ref) << ref.error().message;
  // Nothing occludes the square: every vertex's traced sky irradiance is π L.
  const auto ev = (*ref)->vertexSkyIrradiance();
  ASSERT_EQ(ev.size(), 4u);
  for (const auto& e : ev)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(e[c], kPi * kSky[c], 1e-4 * kSky[c]);
  // Given vertex values: at the centre of the diagonal (0, 0) of triangle (0, 1, 2) the mean of vertices 0 and 2.
  const std::vector<Vec3f> given = {Vec3f(1, 1, 1), Vec3f(5, 5, 5), Vec3f(3, 3, 3), Vec3f(9, 9, 9)};
  const Vec3 eye(0.3, -2, 3);
  const fr::PixelSample s = traced(**ref, eye, towards(eye, Vec3(0.5, -0.5, 0.5)), given);
  ASSERT_EQ(s.kind, fr::PixelKind::Object);
  // (0.5, −0.5) in triangle (0: (−1,−1), 1: (1,−1), 2: (1,1)): weights 0.25, 0.5, 0.25 → 1·0.25 + 5·0.5 + 3·0.25 = 3.5.
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.skyIrradiance[c], 3.5, 1e-4);
  const Vec3 expected = kAlbedo.cwiseProduct(kE + Vec3(3.5, 3.5, 3.5)) / kPi;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(s.radiance[c], expected[c], 1e-4 * expected[c]);

  const auto cam = facelight::gl::lookAt(Vec3(0, -3, 3), Vec3(0, 0, 0.5), 33, 21, 60 * kPi / 180);
  const fr::TracedImage img = imaged(**ref, cam);
  ASSERT_EQ(img.pixels.size(), 33u * 21u);
  facelight::tonemap::ReinhardUniforms tone;
  tone.scale = 0.05f;
  tone.encodeSrgb = true;
  const Vec3 bg(0.55, 0.5, 0.42);
  const cv::Mat pic = fr::toPicture(img, tone, bg);
  ASSERT_EQ(pic.type(), CV_8UC3);
  const fr::PixelSample& centre = img.pixels[10 * 33 + 16];
  ASSERT_EQ(centre.kind, fr::PixelKind::Object);
  const Vec3f mapped = facelight::tonemap::applyPixel(centre.radiance.cast<float>(), tone);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(pic.at<cv::Vec3b>(10, 16)[c], std::lround(mapped[c] * 255.0f));
  const fr::PixelSample& corner = img.pixels[0];  // the top-left pixel misses the square (no ground here)
  ASSERT_EQ(corner.kind, fr::PixelKind::Background);
  EXPECT_EQ(pic.at<cv::Vec3b>(0, 0), cv::Vec3b(140, 128, 107));  // round(255 × (0.55, 0.5, 0.42))
}

TEST(PathReference, APixelsAlbedoIsTheTexturesMeanOverItsFootprint) {
  // A 2×1 texture, black | white, clamped: bilinear, the albedo along u is the ramp clamp(2(u − 0.25), 0, 1). The
  // camera looks straight down at u = 0.25 (x = −0.5), where the ramp starts: the centre's texel is 0, the pixel's mean
  // over its footprint (width w in u) is w/4 (the 4 × 4 midpoint rule is exact on the two linear pieces).
  fm::Mesh m = square(1, 0.5f);
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  fm::TextureImage tex;
  tex.width = 2;
  tex.height = 1;
  tex.rgb = {0, 0, 0, 255, 255, 255};
  fr::PathReferenceOptions o = quiet(16);
  o.textureRepeat = false;
  const auto cam = facelight::gl::lookAt(Vec3(-0.5, 0, 3), Vec3(-0.5, 0, 0.5), 33, 21, 60 * kPi / 180);
  const double w = 2.5 / cam.fx / 2.0;  // the pixel's width in metres at 2.5 m, in u (2 m per unit)
  for (int k : {1, 4}) {
    o.albedoSubsamples = k;
    auto ref = fr::PathReference::create(m, tex, light(Vec3(0, 0, 1), kE, kSky), o);
    ASSERT_TRUE(ref) << ref.error().message;
    const fr::TracedImage img = imaged(**ref, cam);
    ASSERT_EQ(img.pixels.size(), 33u * 21u);
    const fr::PixelSample& s = img.pixels[10 * 33 + 16];
    ASSERT_EQ(s.kind, fr::PixelKind::Object);
    const double expected = k == 1 ? 0.0 : w / 4;
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(s.albedo[c], expected, 1e-4) << k;
      EXPECT_NEAR(s.radiance[c], expected * s.irradiance[c] / kPi, 1e-4 * s.irradiance[c]) << k;
    }
  }
}

TEST(PathReference, RejectsWhatItCannotTrace) {
  EXPECT_FALSE(fr::PathReference::create(square(1, 0.5f), {}, fr::PathLight{}, quiet(16)));
  EXPECT_FALSE(fr::PathReference::create(square(1, 0.5f), {}, light(Vec3(0, 0, 1), kE, kSky), quiet(0)));
  fm::TextureImage tex;
  tex.width = tex.height = 1;
  tex.rgb = {128, 128, 128};
  EXPECT_FALSE(fr::PathReference::create(square(1, 0.5f), tex, light(Vec3(0, 0, 1), kE, kSky), quiet(16)));  // no uvs
  auto ref = fr::PathReference::create(square(1, 0.5f), {}, light(Vec3(0, 0, 1), kE, kSky), quiet(16));
  ASSERT_TRUE(ref) << ref.error().message;
  EXPECT_FALSE((*ref)->trace(Vec3(0, 0, 3), Vec3::Zero()));
  EXPECT_FALSE((*ref)->trace(Vec3(0, 0, std::nan("")), Vec3(0, 0, -1)));
  const std::vector<Vec3f> three(3, Vec3f(1, 1, 1));  // the square has 4 vertices
  EXPECT_FALSE((*ref)->trace(Vec3(0, 0, 3), Vec3(0, 0, -1), three));
  facelight::gl::Camera cam;
  EXPECT_FALSE((*ref)->image(cam, three));
  cam.width = 0;
  EXPECT_FALSE((*ref)->image(cam));
}
