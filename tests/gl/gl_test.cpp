// render/gl on llvmpipe. Oracles: the CPU twin prt::shade() (vertex shader, read back by transform feedback);
// an independent irradiance path sh::evalIrradiance(L_world, R n) for the rotation of the lighting; OpenCV's
// cvtColor for the YUV conversions; a lit/shadowed ground point for the shadow catcher; golden images.
//
// Golden images (tests/gl/golden/*.png) are made by facelight-renderdemo with the scenes below; regenerate with
//   ./run facelight-renderdemo --model arch --width 320 --height 180 -o tests/gl/golden/arch_sun.png
//   ./run facelight-renderdemo --model column_drum --overcast --width 320 --height 180 --camera-distance 3
//         --camera-target 0.3 -o tests/gl/golden/column_overcast.png      (one command line)
// Tolerance: llvmpipe is deterministic on one machine, but rasterisation rules at edges and float rounding differ
// between LLVM versions and vector widths: at most 1% of pixels may differ by more than 8 levels, and the mean
// absolute difference must stay below 1 level.
#include <GLES3/gl3.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "facelight/render/output.hpp"
#include "facelight/render/procedural.hpp"
#include "facelight/render/renderer.hpp"
#include "facelight/render/scene_presets.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/test_scan.hpp"
#include "facelight/render/texture.hpp"

namespace fg = facelight::gl;
namespace fo = facelight::output;
namespace fp = facelight::prt;
namespace fm = facelight::mesh;
using facelight::Iso3;
using facelight::Vec3;
using facelight::Vec3f;

namespace {

class GlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto o = fo::SurfacelessOutput::create({width_, height_, std::nullopt, true});
    ASSERT_TRUE(o.ok()) << o.error().message;
    out_ = std::move(o.value());
    ASSERT_TRUE(out_->beginFrame().ok());
    auto r = fg::Renderer::create(width_, height_);
    ASSERT_TRUE(r.ok()) << r.error().message;
    r_ = std::move(r.value());
  }
  const fo::RgbaFrame& draw() {
    EXPECT_TRUE(out_->beginFrame().ok());
    const auto s = r_->render(out_->drawFramebuffer());
    EXPECT_TRUE(s.ok()) << s.error().message;
    EXPECT_TRUE(out_->present().ok());
    return out_->lastFrame();
  }
  // The shadow catcher's scene: a 1×1×2 m pillar, the sun 45° up in the east (its shadow runs west along −x from
  // x = −0.5 to x = −2.5), a constant sky of radiance 0.2, the sun's irradiance 5, a flat picture of 0.6, seen from
  // the south-west.
  struct PillarScene {
    fg::SceneLight light;
    fg::Camera camera;
  };
  PillarScene pillarScene();
  int width_ = 160, height_ = 120;
  std::unique_ptr<fo::SurfacelessOutput> out_;
  std::unique_ptr<fg::Renderer> r_;
};

fp::PrtAsset bake(fm::Mesh m, fp::TransferKind kind, int band, int samples) {
  fp::BakeSettings s;
  s.kind = kind;
  s.maxBand = band;
  s.samples = samples;
  auto t = fp::bakeTransfer(m, s);
  EXPECT_TRUE(t.ok());
  return {std::move(m), std::move(t.value())};
}

fg::SceneLight sunnyLight(int band) {
  fg::SkyLightOptions o;
  o.sunDirection = facelight::enuFromAzimuthZenith(facelight::degToRad(120), facelight::degToRad(50));
  o.skyBand = band;
  auto l = fg::skyLight(o);
  EXPECT_TRUE(l.ok());
  return *l;
}

Iso3 tiltedPose() {
  Iso3 T = Iso3::Identity();
  T.linear() =
      (Eigen::AngleAxisd(0.7, Vec3::UnitZ()) * Eigen::AngleAxisd(0.3, Vec3(1, 1, 0).normalized())).toRotationMatrix();
  T.translation() = Vec3(0.2, -0.1, 0.0);
  return T;
}

double pixelMeanAbs(const fo::RgbaFrame& a, const fo::RgbaFrame& b, double* fractionAbove8) {
  double sum = 0;
  std::size_t above = 0, n = 0;
  for (std::size_t i = 0; i < a.pixels.size(); ++i) {
    if (i % 4 == 3) continue;
    const int d = std::abs(int(a.pixels[i]) - int(b.pixels[i]));
    sum += d;
    above += d > 8;
    ++n;
  }
  *fractionAbove8 = static_cast<double>(above) / static_cast<double>(n);
  return sum / static_cast<double>(n);
}

}  // namespace

TEST_F(GlTest, VertexShaderMatchesCpuTwinShadowed) {
  const auto a = bake(fm::arch(), fp::TransferKind::Shadowed, 3, 256);
  auto id = r_->addObject(a);
  ASSERT_TRUE(id.ok()) << id.error().message;
  r_->setObjectPose(*id, tiltedPose());
  ASSERT_TRUE(r_->setLight(sunnyLight(3)).ok());
  auto gpu = r_->vertexSkyRadiance(*id);
  ASSERT_TRUE(gpu.ok()) << gpu.error().message;
  const auto lighting = fg::lightingInObjectFrame(sunnyLight(3).sky, tiltedPose().linear(), 3);
  double maxRel = 0, scale = 0;
  for (std::size_t v = 0; v < a.mesh.vertexCount(); ++v)
    scale = std::max(scale, fp::shade(a.transfer, v, lighting.channel, a.mesh.albedo).maxCoeff());
  ASSERT_GT(scale, 0.0);
  for (std::size_t v = 0; v < a.mesh.vertexCount(); ++v) {
    const Vec3 cpu = fp::shade(a.transfer, v, lighting.channel, a.mesh.albedo);
    maxRel = std::max(maxRel, (cpu - (*gpu)[v].cast<double>()).cwiseAbs().maxCoeff() / scale);
  }
  EXPECT_LT(maxRel, 1e-5);  // float32 dot products of 16 terms against double
}

TEST_F(GlTest, VertexShaderMatchesCpuTwinInterreflectedBand8) {
  auto a = bake(fm::columnDrum(), fp::TransferKind::Interreflected, 8, 64);
  auto id = r_->addObject(a);
  ASSERT_TRUE(id.ok()) << id.error().message;
  ASSERT_TRUE(r_->setLight(sunnyLight(8)).ok());
  auto gpu = r_->vertexSkyRadiance(*id);
  ASSERT_TRUE(gpu.ok());
  const auto lighting = fg::lightingInObjectFrame(sunnyLight(8).sky, Eigen::Matrix3d::Identity(), 8);
  double scale = 0, maxErr = 0;
  for (std::size_t v = 0; v < a.mesh.vertexCount(); ++v) {
    const Vec3 cpu = fp::shade(a.transfer, v, lighting.channel, a.mesh.albedo);
    scale = std::max(scale, cpu.cwiseAbs().maxCoeff());
    maxErr = std::max(maxErr, (cpu - (*gpu)[v].cast<double>()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(maxErr, 1e-5 * scale);
}

TEST_F(GlTest, RotatedLightingEqualsIrradianceAtTheRotatedNormal) {
  // Unshadowed transfer: L_o = (ρ/π) E_world(R n). E by sh::evalIrradiance on the WORLD coefficients (no SH
  // rotation on this side): checks the rotation direction and the object-frame bookkeeping.
  // Bake only the vertices checked (every 7th): the unshadowed bake at N = 16384 is slow under ASan.
  fp::BakeSettings bs;
  bs.kind = fp::TransferKind::Unshadowed;
  bs.maxBand = 2;
  bs.samples = 16384;
  const auto m = fm::columnDrum();
  auto baker = fp::TransferBaker::create(m, bs);
  ASSERT_TRUE(baker.ok());
  for (std::size_t v = 0; v < m.vertexCount(); v += 7) (*baker)->run(0, v, v + 1);
  (*baker)->endPass(0);
  const fp::PrtAsset a{m, (*baker)->result()};
  auto id = r_->addObject(a);
  ASSERT_TRUE(id.ok());
  const Iso3 T = tiltedPose();
  r_->setObjectPose(*id, T);
  const auto light = sunnyLight(2);
  ASSERT_TRUE(r_->setLight(light).ok());
  auto gpu = r_->vertexSkyRadiance(*id);
  ASSERT_TRUE(gpu.ok());
  double worst = 0, scale = 0;
  for (std::size_t v = 0; v < a.mesh.vertexCount(); v += 7) {
    const Vec3 nW = T.linear() * a.mesh.normals[v].cast<double>();
    for (int c = 0; c < 3; ++c) {
      const double want = a.mesh.albedo[c] / facelight::kPi *
                          facelight::sh::evalIrradiance(light.sky.channel[static_cast<std::size_t>(c)], nW);
      scale = std::max(scale, std::fabs(want));
      worst = std::max(worst, std::fabs(want - (*gpu)[v][c]));
    }
  }
  EXPECT_LT(worst, 5e-3 * scale);  // the Monte-Carlo error of the unshadowed bake at N = 16384
}

TEST_F(GlTest, BackgroundConversionsMatchOpenCv) {
  // A 160×120 picture with a padded stride in every format; the renderer shows it 1:1.
  cv::Mat bgr(height_, width_, CV_8UC3);
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x)
      bgr.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(x * 255 / width_), static_cast<uchar>(y * 2), static_cast<uchar>((x * y) % 251));
  auto expectMatches = [&](const cv::Mat& wantRgb, int tolerance, const char* what) {
    const auto& f = draw();
    int worst = 0;
    for (int y = 0; y < height_; ++y)
      for (int x = 0; x < width_; ++x)
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, std::abs(int(f.pixels[(static_cast<std::size_t>(y) * width_ + x) * 4 + c]) -
                                           int(wantRgb.at<cv::Vec3b>(y, x)[c])));
    EXPECT_LE(worst, tolerance) << what;
  };
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  // BGR with a stride that is not a multiple of 3 (row-by-row upload path).
  std::vector<std::uint8_t> padded(static_cast<std::size_t>(height_) * (width_ * 3 + 5));
  for (int y = 0; y < height_; ++y)
    std::memcpy(&padded[static_cast<std::size_t>(y) * (width_ * 3 + 5)], bgr.ptr(y), width_ * 3);
  ASSERT_TRUE(r_->setBackground({padded.data(), width_, height_, static_cast<std::size_t>(width_ * 3 + 5),
                                 facelight::PixelFormat::Bgr8})
                  .ok());
  expectMatches(rgb, 0, "BGR");
  ASSERT_TRUE(r_->setBackground({rgb.data, width_, height_, rgb.step[0], facelight::PixelFormat::Rgb8}).ok());
  expectMatches(rgb, 0, "RGB");
  // YUYV from OpenCV's own RGB→YUV (BT.601 limited range), converted back by OpenCV as the oracle.
  cv::Mat yuv420;
  cv::cvtColor(bgr, yuv420, cv::COLOR_BGR2YUV_I420);
  // NV12: Y plane then interleaved UV, stride = width + 16.
  const int stride = width_ + 16;
  std::vector<std::uint8_t> nv12(static_cast<std::size_t>(stride) * height_ * 3 / 2, 0);
  for (int y = 0; y < height_; ++y) std::memcpy(&nv12[static_cast<std::size_t>(y) * stride], yuv420.ptr(y), width_);
  const std::uint8_t* u = yuv420.ptr(height_);
  const std::uint8_t* v = u + (width_ / 2) * (height_ / 2);
  for (int y = 0; y < height_ / 2; ++y)
    for (int x = 0; x < width_ / 2; ++x) {
      nv12[static_cast<std::size_t>(stride) * height_ + static_cast<std::size_t>(y) * stride + 2 * x] =
          u[y * (width_ / 2) + x];
      nv12[static_cast<std::size_t>(stride) * height_ + static_cast<std::size_t>(y) * stride + 2 * x + 1] =
          v[y * (width_ / 2) + x];
    }
  cv::Mat nv12Mat(height_ * 3 / 2, width_, CV_8UC1);
  for (int y = 0; y < height_ * 3 / 2; ++y)
    std::memcpy(nv12Mat.ptr(y), &nv12[static_cast<std::size_t>(y) * stride], width_);
  cv::Mat want;
  cv::cvtColor(nv12Mat, want, cv::COLOR_YUV2RGB_NV12);
  ASSERT_TRUE(
      r_->setBackground({nv12.data(), width_, height_, static_cast<std::size_t>(stride), facelight::PixelFormat::Nv12})
          .ok());
  expectMatches(want, 2, "NV12");
  // YUYV: Y0 U Y1 V per pixel pair, from the same planes (chroma shared by the two rows of the 4:2:0 block).
  std::vector<std::uint8_t> yuyv(static_cast<std::size_t>(height_) * width_ * 2);
  cv::Mat yuyvMat(height_, width_, CV_8UC2, yuyv.data());
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; x += 2) {
      std::uint8_t* p = &yuyv[(static_cast<std::size_t>(y) * width_ + x) * 2];
      p[0] = yuv420.ptr(y)[x];
      p[1] = u[(y / 2) * (width_ / 2) + x / 2];
      p[2] = yuv420.ptr(y)[x + 1];
      p[3] = v[(y / 2) * (width_ / 2) + x / 2];
    }
  cv::cvtColor(yuyvMat, want, cv::COLOR_YUV2RGB_YUYV);
  ASSERT_TRUE(r_->setBackground(
                    {yuyv.data(), width_, height_, static_cast<std::size_t>(width_ * 2), facelight::PixelFormat::Yuyv})
                  .ok());
  expectMatches(want, 2, "YUYV");
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::Mat gray3;
  cv::cvtColor(gray, gray3, cv::COLOR_GRAY2RGB);
  ASSERT_TRUE(r_->setBackground({gray.data, width_, height_, gray.step[0], facelight::PixelFormat::Gray8}).ok());
  expectMatches(gray3, 0, "gray");
  // An invalid view is rejected.
  EXPECT_FALSE(r_->setBackground({nullptr, width_, height_, 0, facelight::PixelFormat::Rgb8}).ok());
}

GlTest::PillarScene GlTest::pillarScene() {
  const auto a = bake(fm::box(Vec3f(-0.5f, -0.5f, 0), Vec3f(0.5f, 0.5f, 2)), fp::TransferKind::Shadowed, 2, 256);
  EXPECT_TRUE(r_->addObject(a).ok());
  PillarScene s;
  s.light.sky = facelight::sh::CoeffsRgb::zeros(2);
  for (int c = 0; c < 3; ++c)
    s.light.sky.channel[static_cast<std::size_t>(c)][0] = 2.0 * std::sqrt(facelight::kPi) * 0.2;
  s.light.sunDirection = Vec3(1, 0, 1).normalized();
  s.light.sunIrradiance = Vec3(5, 5, 5);
  EXPECT_TRUE(r_->setLight(s.light).ok());
  s.camera = fg::lookAt(Vec3(-1, -7, 4), Vec3(-1, 0, 0), width_, height_, 1.2);
  r_->setCamera(s.camera);
  r_->setBackgroundColour(Vec3(0.6, 0.6, 0.6));
  return s;
}

TEST_F(GlTest, ShadowCatcherDarkensTheGroundInTheShadowOnly) {
  auto scene = pillarScene();
  fg::SceneLight& l = scene.light;
  const fg::Camera& cam = scene.camera;
  auto pixelOf = [&](const Vec3& w) {
    const Vec3 p = cam.T_camera_world * w;
    return Eigen::Vector2i(static_cast<int>(std::lround(cam.fx * p.x() / p.z() + cam.cx)),
                           static_cast<int>(std::lround(cam.fy * p.y() / p.z() + cam.cy)));
  };
  const auto& f = draw();
  auto value = [&](const Vec3& w) {
    const auto px = pixelOf(w);
    EXPECT_TRUE(px.x() >= 0 && px.x() < width_ && px.y() >= 0 && px.y() < height_);
    return int(f.pixels[(static_cast<std::size_t>(px.y()) * width_ + px.x()) * 4 + 1]);
  };
  const int bg = static_cast<int>(std::lround(0.6 * 255));
  const int shadow = value(Vec3(-1.5, 0, 0)), lit = value(Vec3(-1.5, 2.0, 0)), behindSun = value(Vec3(1.8, 0, 0));
  EXPECT_NEAR(lit, bg, 1);
  EXPECT_NEAR(behindSun, bg, 1);
  // Expected darkening: E_sky / (E_sun cos45° + E_sky), E_sky = π·0.2 (constant sky, sky occlusion ignored),
  // applied to the display-referred value as ratio^(1/2.2).
  const double ratio = (facelight::kPi * 0.2) / (5.0 * std::sqrt(0.5) + facelight::kPi * 0.2);
  EXPECT_NEAR(shadow, bg * std::pow(ratio, 1 / 2.2), 3);
  // Without sun shadows the ground is the picture.
  l.sunShadows = false;
  ASSERT_TRUE(r_->setLight(l).ok());
  const auto& g = draw();
  const auto px = pixelOf(Vec3(-1.5, 0, 0));
  EXPECT_NEAR(int(g.pixels[(static_cast<std::size_t>(px.y()) * width_ + px.x()) * 4 + 1]), bg, 1);
}

TEST_F(GlTest, SkipsRedrawAndReusesRotationWhileNothingChanges) {
  const auto a = bake(fm::arch(), fp::TransferKind::Shadowed, 2, 64);
  auto id = r_->addObject(a);
  ASSERT_TRUE(id.ok());
  const auto light = sunnyLight(2);
  ASSERT_TRUE(r_->setLight(light).ok());
  r_->setCamera(fg::lookAt(Vec3(0, -6, 2), Vec3(0, 0, 1), width_, height_, 1.0));
  EXPECT_TRUE(*r_->renderIfChanged(out_->drawFramebuffer()));
  EXPECT_FALSE(*r_->renderIfChanged(out_->drawFramebuffer()));
  ASSERT_TRUE(r_->setLight(light).ok());     // the same light: no change
  r_->setObjectPose(*id, Iso3::Identity());  // the same pose
  EXPECT_FALSE(*r_->renderIfChanged(out_->drawFramebuffer()));
  EXPECT_EQ(r_->stats().framesSkipped, 2u);
  EXPECT_EQ(r_->stats().rotationsComputed, 1u);
  ASSERT_TRUE(r_->render(out_->drawFramebuffer()).ok());  // forced: lighting reused
  EXPECT_EQ(r_->stats().rotationsComputed, 1u);
  EXPECT_EQ(r_->stats().rotationsReused, 1u);
  r_->setObjectPose(*id, tiltedPose());
  EXPECT_TRUE(*r_->renderIfChanged(out_->drawFramebuffer()));
  EXPECT_EQ(r_->stats().rotationsComputed, 2u);
  r_->setMaxBand(1);  // fewer bands: a new truncation
  EXPECT_EQ(r_->objectLighting(*id).band(), 1);
}

TEST_F(GlTest, TheShadowMapIsReusedWhileOnlyTheCameraMovesAndTheFrameIsTheSame) {
  // Oracle: the same frames drawn by a second renderer that runs the shadow pass every frame, byte for byte; the map is
  // re-rendered exactly when the sun or a caster moved.
  const auto a = bake(fm::arch(), fp::TransferKind::Shadowed, 2, 64);
  fg::RendererOptions every;
  every.reuseShadowMap = false;
  auto full = fg::Renderer::create(width_, height_, every);
  ASSERT_TRUE(full.ok()) << full.error().message;
  fg::Renderer* renderers[] = {r_.get(), full->get()};
  for (fg::Renderer* r : renderers) {
    ASSERT_TRUE(r->addObject(a).ok());
    ASSERT_TRUE(r->setLight(sunnyLight(2)).ok());
    r->setBackgroundColour(Vec3(0.5, 0.45, 0.4));
  }
  auto drawWith = [&](fg::Renderer& r) {
    EXPECT_TRUE(out_->beginFrame().ok());
    EXPECT_TRUE(r.render(out_->drawFramebuffer()).ok());
    EXPECT_TRUE(out_->present().ok());
    return out_->lastFrame().pixels;
  };
  auto step = [&](int k) {
    for (fg::Renderer* r : renderers) {
      r->setCamera(fg::lookAt(Vec3(0.3 * k, -6, 2 + 0.1 * k), Vec3(0, 0, 1), width_, height_, 1.0));
      if (k == 3) r->setObjectPose(0, tiltedPose());  // a caster moved
      if (k == 5) {                                   // the sun moved
        fg::SceneLight l = sunnyLight(2);
        l.sunDirection = facelight::enuFromAzimuthZenith(facelight::degToRad(150), facelight::degToRad(40));
        ASSERT_TRUE(r->setLight(l).ok());
      }
    }
    const auto reused = drawWith(*r_);
    const auto drawn = drawWith(**full);
    EXPECT_EQ(reused, drawn) << "frame " << k;
  };
  for (int k = 0; k < 7; ++k) step(k);
  // Drawn at 0, 3 and 5; reused at 1, 2, 4 and 6.
  EXPECT_EQ(r_->stats().shadowPasses, 3u);
  EXPECT_EQ(r_->stats().shadowPassesReused, 4u);
  EXPECT_EQ((*full)->stats().shadowPasses, 7u);
  EXPECT_EQ((*full)->stats().shadowPassesReused, 0u);
}

TEST_F(GlTest, RejectsTooHighBandAndMismatchedAssets) {
  auto a = bake(fm::box(Vec3f(0, 0, 0), Vec3f(1, 1, 1)), fp::TransferKind::Shadowed, 9, 16);
  auto r = r_->addObject(a);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("band 9"), std::string::npos);
  auto b = bake(fm::box(Vec3f(0, 0, 0), Vec3f(1, 1, 1)), fp::TransferKind::Shadowed, 2, 16);
  b.transfer.coeffs.pop_back();
  EXPECT_FALSE(r_->addObject(b).ok());
}

namespace {
void expectGolden(const fg::DemoScene& s, const std::string& file) {
  const auto path = std::filesystem::path(FACELIGHT_SOURCE_DIR) / "tests/gl/golden" / file;
  auto golden = fo::readPng(path);
  ASSERT_TRUE(golden.ok()) << golden.error().message << " — a missing golden image is a failure; see the header of "
                           << "tests/gl/gl_test.cpp for the command that makes it";
  auto asset = fg::demoAsset(s);
  ASSERT_TRUE(asset.ok()) << asset.error().message;
  auto frame = fg::renderDemo(s, *asset);
  ASSERT_TRUE(frame.ok()) << frame.error().message;
  ASSERT_EQ(frame->width, golden->width);
  ASSERT_EQ(frame->height, golden->height);
  double above = 0;
  const double mean = pixelMeanAbs(*frame, *golden, &above);
  EXPECT_LT(mean, 1.0) << file;
  EXPECT_LT(above, 0.01) << file;
  if (mean >= 1.0 || above >= 0.01) {
    const auto failed = std::filesystem::temp_directory_path() / ("failed_" + file);
    (void)fo::writePng(*frame, failed);
    ADD_FAILURE() << "rendered frame written to " << failed;
  }
}
}  // namespace

TEST(GlGolden, ArchUnderTheSun) {
  fg::DemoScene s;
  s.model = "arch";
  s.width = 320;
  s.height = 180;
  expectGolden(s, "arch_sun.png");
}

TEST(GlGolden, ColumnDrumOvercast) {
  fg::DemoScene s;
  s.model = "column_drum";
  s.overcast = true;
  s.width = 320;
  s.height = 180;
  s.cameraDistance_m = 3;
  s.cameraTargetHeight_m = 0.3;
  expectGolden(s, "column_overcast.png");
}

TEST_F(GlTest, RejectsBadLightAndHandlesSunBelowHorizon) {
  const auto a = bake(fm::box(Vec3f(-0.5f, -0.5f, 0), Vec3f(0.5f, 0.5f, 1)), fp::TransferKind::Shadowed, 2, 64);
  ASSERT_TRUE(r_->addObject(a).ok());
  r_->setCamera(fg::lookAt(Vec3(0, -5, 2), Vec3(0, 0, 0.5), width_, height_, 1.0));
  r_->setBackgroundColour(Vec3(0.5, 0.5, 0.5));
  fg::SceneLight l = sunnyLight(2);
  auto bad = l;
  bad.sunDirection = Vec3(NAN, 0, 1);
  EXPECT_FALSE(r_->setLight(bad).ok());
  bad = l;
  bad.sunDirection = Vec3::Zero();
  EXPECT_FALSE(r_->setLight(bad).ok());
  bad = l;
  bad.sunIrradiance = Vec3(-1, 0, 0);
  EXPECT_FALSE(r_->setLight(bad).ok());
  bad = l;
  bad.sky.channel[1].pop_back();
  EXPECT_FALSE(r_->setLight(bad).ok());
  bad = l;
  bad.sky.channel[2][3] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(r_->setLight(bad).ok());
  // The sun 10° below the horizon: no sun term, no shadow; the ground stays the picture, the object stays finite.
  l.sunDirection = Vec3(1, 0, -0.17).normalized();
  ASSERT_TRUE(r_->setLight(l).ok());
  r_->setToneMapping(fg::estimateToneMapping(a, Iso3::Identity(), l));
  const auto& f = draw();
  EXPECT_NEAR(int(f.pixels[(static_cast<std::size_t>(height_ - 2) * width_ + 2) * 4]), 128, 1);
  // No light at all (night, empty sky): black object, picture unchanged, nothing NaN.
  fg::SceneLight dark;
  dark.sunEnabled = false;
  ASSERT_TRUE(r_->setLight(dark).ok());
  const auto& g = draw();
  EXPECT_NEAR(int(g.pixels[(static_cast<std::size_t>(height_ - 2) * width_ + 2) * 4]), 128, 1);
}

// ---- a scan's albedo (version-2 assets) and multisampling
// ------------------------------------------------------------

namespace {

fo::RgbaFrame drawDemo(const fg::DemoScene& s, const fp::PrtAsset& a) {
  auto f = fg::renderDemo(s, a);
  EXPECT_TRUE(f.ok()) << f.error().message;
  return f.ok() ? *f : fo::RgbaFrame{};
}

fg::DemoScene smallSunnyScene() {
  fg::DemoScene s;
  s.width = 160;
  s.height = 90;
  s.cameraDistance_m = 3;
  s.cameraTargetHeight_m = 0.3;
  return s;
}

/// A texture of one sRGB colour, with its mips.
fm::TextureMips flatTexture(const Vec3f& linear) {
  fm::TextureImage t;
  t.width = t.height = 4;
  for (int i = 0; i < 16; ++i)
    for (int c = 0; c < 3; ++c)
      t.rgb.push_back(static_cast<std::uint8_t>(std::lround(255.0f * fm::linearToSrgb(linear[c]))));
  return fm::buildMips(t);
}

}  // namespace

TEST(GlSurfaceAlbedo, VertexColoursOrAFlatTextureOfTheAlbedoDrawAsTheUniformAlbedo) {
  // Oracle: the procedural path (the albedo multiplied per vertex in the vertex shader) — a scan whose every colour
  // is that albedo, given as vertex colours or as a texture, multiplies it per fragment: the same picture but for
  // rounding (the texture's 8-bit sRGB quantisation of the albedo: < 0.3 %).
  const fp::PrtAsset plain = bake(fm::columnDrum(), fp::TransferKind::Shadowed, 2, 64);
  EXPECT_FALSE(fg::usesSurfaceAlbedo(plain));
  fp::PrtAsset coloured = plain;
  coloured.mesh.colours.assign(plain.mesh.vertexCount(), plain.mesh.albedo);
  fp::PrtAsset textured = plain;
  textured.mesh.uvs.assign(plain.mesh.vertexCount(), fm::Vec2f(0.3f, 0.6f));
  textured.texture = flatTexture(plain.mesh.albedo);
  EXPECT_TRUE(fg::usesSurfaceAlbedo(coloured));
  EXPECT_TRUE(fg::usesSurfaceAlbedo(textured));
  const auto s = smallSunnyScene();
  const auto a = drawDemo(s, plain), b = drawDemo(s, coloured), c = drawDemo(s, textured);
  double above = 0;
  EXPECT_LT(pixelMeanAbs(a, b, &above), 0.2);
  EXPECT_LT(above, 0.001);
  EXPECT_LT(pixelMeanAbs(a, c, &above), 0.6);
  EXPECT_LT(above, 0.001);
}

TEST(GlSurfaceAlbedo, ReceiverAlbedoLeftOutOfTheTransferIsMultipliedBack) {
  // An interreflected bake with the receiver's albedo in its 3 channels against one without it (the renderer
  // multiplies the vertex colour = the albedo back): the same picture but for rounding.
  const auto drum = fm::columnDrum();
  fp::BakeSettings bs;
  bs.kind = fp::TransferKind::Interreflected;
  bs.maxBand = 2;
  bs.samples = 64;
  auto in = fp::bakeTransfer(drum, bs);
  ASSERT_TRUE(in.ok());
  bs.excludeReceiverAlbedo = true;
  auto out = fp::bakeTransfer(drum, bs);
  ASSERT_TRUE(out.ok());
  fp::PrtAsset included{drum, *in};
  fp::PrtAsset excluded{drum, *out};
  excluded.transfer.receiverAlbedoIncluded = false;
  excluded.mesh.colours.assign(drum.vertexCount(), drum.albedo);
  ASSERT_EQ(excluded.transfer.channels, 3);
  EXPECT_FALSE(fg::usesSurfaceAlbedo(included));
  EXPECT_TRUE(fg::usesSurfaceAlbedo(excluded));
  const auto s = smallSunnyScene();
  double above = 0;
  EXPECT_LT(pixelMeanAbs(drawDemo(s, included), drawDemo(s, excluded), &above), 0.2);
  EXPECT_LT(above, 0.001);
}

TEST(GlSurfaceAlbedo, TheScansTextureIsSampledInItsChannelOrder) {
  // The test vessel is terracotta (red over blue); with its texture's red and blue swapped it is drawn blue over red.
  fm::TestScanParams p = fm::testScanParamsFor(2000);
  p.texturePx = 128;
  fm::TestScan scan = fm::makeTestScan(p);
  scan.mesh.colours.clear();
  fp::PrtAsset a = bake(scan.mesh, fp::TransferKind::Shadowed, 2, 64);
  a.texture = fm::buildMips(scan.texture);
  fp::PrtAsset swapped = a;
  for (auto& level : swapped.texture.levels)
    for (std::size_t i = 0; i + 2 < level.rgb.size(); i += 3) std::swap(level.rgb[i], level.rgb[i + 2]);
  fg::DemoScene s = smallSunnyScene();
  s.backgroundColour = Vec3(0.5, 0.5, 0.5);
  fg::frameFind(s, fm::bounds(a.mesh), Iso3::Identity());
  const auto f = drawDemo(s, a), g = drawDemo(s, swapped);
  ASSERT_EQ(f.pixels.size(), g.pixels.size());
  double r1 = 0, b1 = 0, r2 = 0, b2 = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < f.pixels.size(); i += 4) {
    if (f.pixels[i] == g.pixels[i] && f.pixels[i + 2] == g.pixels[i + 2]) continue;  // background, ground, black
    r1 += f.pixels[i];
    b1 += f.pixels[i + 2];
    r2 += g.pixels[i];
    b2 += g.pixels[i + 2];
    ++n;
  }
  ASSERT_GT(n, 500u) << "the vessel is not in the picture";
  EXPECT_GT(r1 / n, b1 / n + 40);
  EXPECT_GT(b2 / n, r2 / n + 40);
}

TEST(GlMultisampling, FourSamplesChangeOnlyTheEdgesAndOneIsTodaysPicture) {
  const fp::PrtAsset a = bake(fm::columnDrum(), fp::TransferKind::Shadowed, 2, 64);
  fg::DemoScene s = smallSunnyScene();
  const auto one = drawDemo(s, a);
  s.samples = 1;
  EXPECT_EQ(drawDemo(s, a).pixels, one.pixels);
  {
    auto o = fo::SurfacelessOutput::create({16, 16, std::nullopt, false});
    ASSERT_TRUE(o.ok());
    ASSERT_TRUE((*o)->beginFrame().ok());
    GLint maxSamples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
    if (maxSamples < 4) GTEST_SKIP() << "the context has GL_MAX_SAMPLES " << maxSamples;
    fg::RendererOptions ro;
    ro.samples = 4;
    auto r = fg::Renderer::create(16, 16, ro);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_TRUE((*r)->render((*o)->drawFramebuffer()).ok());
    EXPECT_EQ((*r)->samples(), 4);
    fg::RendererOptions bad;
    bad.samples = 0;
    EXPECT_FALSE(fg::Renderer::create(16, 16, bad).ok());
  }
  s.samples = 4;
  const auto four = drawDemo(s, a);
  ASSERT_EQ(four.pixels.size(), one.pixels.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < one.pixels.size(); i += 4)
    for (int c = 0; c < 3; ++c)
      if (std::abs(int(one.pixels[i + c]) - int(four.pixels[i + c])) > 2) {
        ++differ;
        break;
      }
  const double share = static_cast<double>(differ) / static_cast<double>(one.pixels.size() / 4);
  EXPECT_GT(share, 0.002) << "4x MSAA changed nothing";
  EXPECT_LT(share, 0.15) << "4x MSAA changed more than the edges";
  double ignored = 0;
  EXPECT_LT(pixelMeanAbs(one, four, &ignored), 2.0);
}

// The camera's own mapping (issue 28): a find's top face under a known sun reads the code a camera of that exposure
// and encoding writes for its radiance (ρ/π·E), an auto-exposure step moves it by the step through the encoding, a
// too-long exposure clips to 255, and the shadow catcher's ratio goes through the same encoding.
TEST_F(GlTest, CameraMappingExposesTheFindAsTheCameraWould) {
  fm::Mesh slab = fm::box(Vec3f(-1, -1, 0), Vec3f(1, 1, 0.1f));
  slab.albedo = Vec3f(0.18f, 0.18f, 0.18f);
  const auto a = bake(std::move(slab), fp::TransferKind::Shadowed, 2, 64);
  ASSERT_TRUE(r_->addObject(a).ok());
  fg::SceneLight l;
  l.sky = facelight::sh::CoeffsRgb::zeros(2);  // no sky: the top face's radiance is the sun's alone
  l.sunDirection = Vec3(0, 0, 1);
  l.sunIrradiance = Vec3(50, 40, 30);  // klux-like units
  l.sunShadows = false;
  ASSERT_TRUE(r_->setLight(l).ok());
  const fg::Camera cam = fg::lookAt(Vec3(0, -2, 5), Vec3(0, 0, 0.1), width_, height_, 1.0);
  r_->setCamera(cam);
  r_->setBackgroundColour(Vec3(0.5, 0.5, 0.5));
  const Vec3 p = cam.T_camera_world * Vec3(0, 0, 0.1);
  const auto u = static_cast<std::size_t>(std::lround(cam.fx * p.x() / p.z() + cam.cx));
  const auto v = static_cast<std::size_t>(std::lround(cam.fy * p.y() / p.z() + cam.cy));
  auto codesAtCentre = [&] {
    const auto& f = draw();
    const std::size_t i = (v * static_cast<std::size_t>(width_) + u) * 4;
    return Vec3(f.pixels[i], f.pixels[i + 1], f.pixels[i + 2]);
  };
  const Vec3 radiance = Vec3(50, 40, 30) * 0.18 / facelight::kPi;
  fg::ToneMapping t;
  fg::CameraMapping cm;
  cm.signalPerRadiance = 0.25;  // the red channel at 0.716 of full scale
  cm.gamma = 2.2;
  cm.whiteBalance = Vec3(1.0, 1.0, 1.2);
  t.camera = cm;
  r_->setToneMapping(t);
  const Vec3 expect = 255.0 * fg::cameraDisplay(cm, radiance);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(expect[c], 255.0 * std::pow(0.25 * radiance[c] * cm.whiteBalance[c], 1 / 2.2), 1e-9);
  const Vec3 got = codesAtCentre();
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], expect[c], 1.0) << "channel " << c;
  // Half the exposure: every channel 2^(−1/2.2) of its code (within a code's rounding).
  cm.signalPerRadiance = 0.125;
  t.camera = cm;
  r_->setToneMapping(t);
  const Vec3 half = codesAtCentre();
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(half[c], got[c] * std::pow(0.5, 1 / 2.2), 1.5) << "channel " << c;
  // Four times too long: clipped white.
  cm.signalPerRadiance = 1.0;
  t.camera = cm;
  r_->setToneMapping(t);
  EXPECT_EQ(codesAtCentre(), Vec3(255, 255, 255));
  // A linear camera, the sRGB curve.
  cm.signalPerRadiance = 0.25;
  cm.gamma = 1.0;
  t.camera = cm;
  r_->setToneMapping(t);
  EXPECT_NEAR(codesAtCentre()[1], 255.0 * 0.25 * radiance[1], 1.0);
  cm.srgb = true;
  t.camera = cm;
  r_->setToneMapping(t);
  EXPECT_NEAR(codesAtCentre()[1], 255.0 * fg::cameraDisplay(cm, radiance)[1], 1.0);
  EXPECT_DOUBLE_EQ(fg::shadowRatioExponent(cm), 1 / 2.2);
  cm.srgb = false;
  EXPECT_DOUBLE_EQ(fg::shadowRatioExponent(cm), 1.0);
  EXPECT_DOUBLE_EQ(fg::shadowRatioExponent(std::nullopt), 1 / 2.2);
  // NaN radiance is black, negative ringing clamps to 0.
  EXPECT_EQ(fg::cameraDisplay(cm, Vec3(std::numeric_limits<double>::quiet_NaN(), 1, 1)), Vec3::Zero());
  EXPECT_EQ(fg::cameraDisplay(cm, Vec3(-1, 0, 0)), Vec3::Zero());
}

// Through a linear camera the shadow catcher darkens the picture by the ratio itself.
TEST_F(GlTest, ShadowCatcherRatioGoesThroughTheCamerasEncoding) {
  const fg::Camera cam = pillarScene().camera;
  fg::ToneMapping t;
  fg::CameraMapping cm;
  cm.signalPerRadiance = 0.1;
  cm.gamma = 1.0;
  t.camera = cm;
  r_->setToneMapping(t);
  const Vec3 p = cam.T_camera_world * Vec3(-1.5, 0, 0);
  const auto u = static_cast<std::size_t>(std::lround(cam.fx * p.x() / p.z() + cam.cx));
  const auto v = static_cast<std::size_t>(std::lround(cam.fy * p.y() / p.z() + cam.cy));
  const auto& f = draw();
  const double ratio = (facelight::kPi * 0.2) / (5.0 * std::sqrt(0.5) + facelight::kPi * 0.2);
  EXPECT_NEAR(f.pixels[(v * static_cast<std::size_t>(width_) + u) * 4 + 1], 0.6 * 255 * ratio, 3);
}
