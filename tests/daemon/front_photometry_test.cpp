// The front path's absolute light (issue 28): the board's (or a recording's) photometry keys, and the shading fit's
// relative intensity through a frame's exposure into lux — the simulator's own arithmetic (firmware/sim: a face pixel
// of the prior's albedo facing E lux reads 255·(0.4·E/π)·t·g/(N²·C) levels) run backwards exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "facelight/daemon/daemon.hpp"
#include "facelight/daemon/front_path.hpp"
#include "facelight/drivers/recording/synthetic.hpp"

namespace facelight::daemon {
namespace {

LightEstimate estimateWith(double intensity, double ambientL00) {
  LightEstimate e;
  e.valid = true;
  e.lights.push_back({Vec3(0, 0, -1), intensity, 0.05, 0.9});
  for (auto& c : e.ambient.channel) c[0] = ambientL00;
  e.residualRms = 2;
  return e;
}

TEST(CameraPhotometry, TheBoardKeysGiveTheResponseOrSayItIsUnknown) {
  auto unknown = cameraPhotometryFromKeys("unknown", 2.0, 1.2, "board devkit");
  ASSERT_TRUE(unknown.ok());
  EXPECT_FALSE(unknown->encoding.has_value());
  EXPECT_NE(unknown->unknownWhy.find("board devkit"), std::string::npos);
  auto g = cameraPhotometryFromKeys("gamma 2.2", 2.4, 0.6, "the recording's metadata");
  ASSERT_TRUE(g.ok()) << g.error().message;
  ASSERT_TRUE(g->encoding.has_value());
  EXPECT_EQ(g->encoding->response.kind(), photometry::ResponseKind::Gamma);
  EXPECT_DOUBLE_EQ(g->encoding->response.gammaValue(), 2.2);
  EXPECT_DOUBLE_EQ(g->fNumber, 2.4);
  EXPECT_DOUBLE_EQ(g->calibration.saturation_cds_m2, 0.6);
  EXPECT_EQ(cameraPhotometryFromKeys("srgb", 2, 1.2, "b")->encoding->response.kind(), photometry::ResponseKind::Srgb);
  EXPECT_FALSE(cameraPhotometryFromKeys("gamma two", 2, 1.2, "b").ok());
  EXPECT_FALSE(cameraPhotometryFromKeys("log", 2, 1.2, "b").ok());
  EXPECT_FALSE(cameraPhotometryFromKeys("srgb", 0, 1.2, "b").ok());
  EXPECT_FALSE(cameraPhotometryFromKeys("srgb", 2, -1, "b").ok());
}

TEST(CameraPhotometry, TheFitsIntensityThroughTheExposureIsTheSimulatorsIlluminance) {
  auto p = cameraPhotometryFromKeys("gamma 2.2", 2.0, 1.2, "test");
  ASSERT_TRUE(p.ok());
  const double E = 82000, L = 22000;  // lux facing the sun; the ambient's L_00 in cd/m²
  const FrameExposure x{250, 1.25, std::nullopt};
  const double k = 250e-6 * 1.25 / (2.0 * 2.0 * 1.2);
  // The levels the simulator renders for a face pixel of the prior's albedo (relative albedo 1) facing the sun.
  const double s = 255 * (0.4 * E / kPi) * k, ambient = 255 * (0.4 * L / kPi) * k;
  const FrontAbsoluteLight a = absoluteFrontLight(estimateWith(s, ambient), x, *p);
  ASSERT_TRUE(a.light.has_value()) << a.unknownWhy;
  EXPECT_NEAR(a.light->directIlluminance_lux.value / E, 1.0, 1e-12);
  EXPECT_NEAR(a.light->ambientL00_cdm2.value / L, 1.0, 1e-12);
  // The albedo prior's 25 % dominates the 1-σ (docs/photometry.md §2).
  EXPECT_NEAR(a.light->albedoRelSigma, 0.25, 1e-12);
  EXPECT_GT(a.light->directIlluminance_lux.sigma, 0.25 * E);
  EXPECT_LT(a.light->directIlluminance_lux.sigma, 0.26 * E);
  EXPECT_EQ(a.light->directCct.cct_K, 0);  // grey: no colour
  // Twice the exposure, the same scene: the pixels (and the fit) twice as bright, the same lux.
  const FrontAbsoluteLight b = absoluteFrontLight(estimateWith(2 * s, 2 * ambient), {500, 1.25, std::nullopt}, *p);
  ASSERT_TRUE(b.light.has_value());
  EXPECT_NEAR(b.light->directIlluminance_lux.value / E, 1.0, 1e-12);
}

TEST(CameraPhotometry, AColourCameraGivesTheLightsColourThroughTheFramesWhiteBalance) {
  auto p = cameraPhotometryFromKeys("gamma 2.2", 2.0, 1.2, "test");
  ASSERT_TRUE(p.ok());
  p->colour = true;
  // A 5000 K sun and a 9000 K ambient on the prior's skin, the frame white-balanced for 5600 K (recorded).
  const auto wb = *photometry::whiteBalanceGainsForCct(5600);
  auto face = [&](double cct) {
    const Vec3 c = *photometry::applyWhiteBalance(photometry::daylightLinearSrgb(cct)->cwiseProduct(p->skin.tint), wb);
    return Vec3(c / c.maxCoeff());
  };
  LightEstimate e = estimateWith(100, 10);
  e.lightColour = face(5000);
  e.ambientColour = face(9000);
  e.colourKnown = true;
  const FrontAbsoluteLight a = absoluteFrontLight(e, {250, 1.0, 5600}, *p);
  ASSERT_TRUE(a.light.has_value()) << a.unknownWhy;
  EXPECT_NEAR(a.light->directCct.cct_K, 5000, 60);
  EXPECT_NEAR(a.light->ambientCct.cct_K, 9000, 150);
  EXPECT_GT(a.light->directCctSigma_K, 0);
  // No white balance recorded: the colour cannot be undone, and the log says so (the lux stay).
  const FrontAbsoluteLight b = absoluteFrontLight(e, {250, 1.0, std::nullopt}, *p);
  ASSERT_TRUE(b.light.has_value());
  EXPECT_EQ(b.light->directCct.cct_K, 0);
  EXPECT_NE(b.light->colourNote.find("white balance"), std::string::npos);
  EXPECT_GT(b.light->directIlluminance_lux.value, 0);
  // A grey camera's board: no colour whatever the estimate says.
  p->colour = false;
  EXPECT_EQ(absoluteFrontLight(e, {250, 1.0, 5600}, *p).light->directCct.cct_K, 0);
}

// A face whose exposure has not caught up with the sun (more than 5 % of its samples saturated: the sunlit ones)
// reads its sun low: the lux are kept as a lower bound and said so; a few saturated samples are not a clipped face.
TEST(CameraPhotometry, AClippedFaceGivesALowerBoundAndSaysSo) {
  auto p = cameraPhotometryFromKeys("gamma 2.2", 2.0, 1.2, "test");
  ASSERT_TRUE(p.ok());
  LightEstimate e = estimateWith(100, 10);
  e.saturatedShare = 0.2;
  const FrontAbsoluteLight a = absoluteFrontLight(e, {250, 1.0, std::nullopt}, *p);
  ASSERT_TRUE(a.light.has_value());
  EXPECT_TRUE(a.clipped);
  EXPECT_NE(a.light->note.find("clipped (20 %"), std::string::npos) << a.light->note;
  e.saturatedShare = 0.01;
  EXPECT_FALSE(absoluteFrontLight(e, {250, 1.0, std::nullopt}, *p).clipped);
}

TEST(CameraPhotometry, WithoutTheResponseOrTheExposureTheLightStaysRelativeAndSaysWhy) {
  auto unknown = cameraPhotometryFromKeys("unknown", 2.0, 1.2, "board devkit");
  const FrontAbsoluteLight a = absoluteFrontLight(estimateWith(100, 10), {250, 1.0, std::nullopt}, *unknown);
  EXPECT_FALSE(a.light.has_value());
  EXPECT_NE(a.unknownWhy.find("response is unknown"), std::string::npos);
  auto p = cameraPhotometryFromKeys("srgb", 2.0, 1.2, "b");
  const FrontAbsoluteLight b = absoluteFrontLight(estimateWith(100, 10), {std::nullopt, 1.0, std::nullopt}, *p);
  EXPECT_FALSE(b.light.has_value());
  EXPECT_NE(b.unknownWhy.find("exposure"), std::string::npos);
  LightEstimate invalid;
  EXPECT_EQ(absoluteFrontLight(invalid, {250, 1.0, std::nullopt}, *p).unknownWhy, "no estimate");
  // No direct light (overcast): 0 lux, the ambient still absolute.
  LightEstimate overcast = estimateWith(0, 10);
  overcast.lights.clear();
  const FrontAbsoluteLight c = absoluteFrontLight(overcast, {250, 1.0, std::nullopt}, *p);
  ASSERT_TRUE(c.light.has_value()) << c.unknownWhy;
  EXPECT_EQ(c.light->directIlluminance_lux.value, 0);
  EXPECT_GT(c.light->ambientL00_cdm2.value, 0);
}

// A colour front camera's YUV frames reach the face as BGR: a YUYV and an NV12 frame of one reddish colour
// (Y 120, U 110, V 170: BT.601 limited range R ≈ 188, G ≈ 94, B ≈ 85) convert to it; gray reads the luma in
// place; a short NV12 is unreadable, not read past its end.
TEST(FrameView, AColourFrontCameraReadsYuvAsBgr) {
  const int w = 8, h = 4;
  std::vector<std::uint8_t> yuyv;
  for (int i = 0; i < w * h / 2; ++i) yuyv.insert(yuyv.end(), {120, 110, 120, 170});
  drivers::FrameInfo info;
  info.format = drivers::recording::rawFormat(drivers::fourcc::kYuyv, w, h);
  const auto a = drivers::Frame::make(info, {drivers::FramePlane{yuyv.data(), yuyv.size(), 2 * w, -1, 0}}, nullptr);
  cv::Mat decoded;
  const ImageView bgr = frameView(a, decoded, true, true);
  ASSERT_NE(bgr.data, nullptr);
  EXPECT_EQ(bgr.format, PixelFormat::Bgr8);
  auto expectReddish = [](const ImageView& v) {
    const std::uint8_t* p = v.row(v.height - 1) + 3 * (v.width - 1);
    EXPECT_NEAR(p[2], 188, 3);  // R
    EXPECT_NEAR(p[1], 94, 3);   // G
    EXPECT_NEAR(p[0], 85, 3);   // B
  };
  expectReddish(bgr);
  EXPECT_EQ(frameView(a, decoded, false, false).format, PixelFormat::Yuyv);  // gray: the luma in place
  EXPECT_EQ(frameView(a, decoded, true, false).format, PixelFormat::Yuyv);   // the renderer's: as it is
  std::vector<std::uint8_t> nv12(static_cast<std::size_t>(w * h), 120);
  for (int i = 0; i < w * h / 4; ++i) nv12.insert(nv12.end(), {110, 170});
  info.format = drivers::recording::rawFormat(drivers::fourcc::kNv12, w, h);
  const auto b = drivers::Frame::make(info, {drivers::FramePlane{nv12.data(), nv12.size(), w, -1, 0}}, nullptr);
  const ImageView fromNv12 = frameView(b, decoded, true, true);
  ASSERT_NE(fromNv12.data, nullptr);
  expectReddish(fromNv12);
  const auto shortFrame =
      drivers::Frame::make(info, {drivers::FramePlane{nv12.data(), nv12.size() - 4, w, -1, 0}}, nullptr);
  EXPECT_EQ(frameView(shortFrame, decoded, true, true).data, nullptr);
}

}  // namespace
}  // namespace facelight::daemon
