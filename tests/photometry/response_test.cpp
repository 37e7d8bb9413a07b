// The response and exposure arithmetic, both directions (issue 28's "done when"): a known luminance through a known
// exposure gives a known pixel and back, for each response, at 0, full scale and just below clipping; clipped and
// black pixels are bounds; NaN, negative and zero-exposure inputs are refused with a message naming the input.
#include "facelight/photometry/response.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "facelight/photometry/exposure.hpp"

namespace facelight::photometry {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<CameraResponse> allResponses() {
  std::vector<double> t;
  for (int i = 0; i <= 16; ++i) t.push_back(std::pow(i / 16.0, 2.0));  // a tabulated square law
  return {CameraResponse::srgb(), CameraResponse::linear(), *CameraResponse::gamma(2.2), *CameraResponse::table(t)};
}

TEST(Response, SrgbAgainstIecClosedForm) {
  const auto r = CameraResponse::srgb();
  // IEC 61966-2-1: the knee at e = 0.04045 ↔ s = 0.0031308 (continuous to ~1e-7 with the standard's constants).
  EXPECT_NEAR(r.toLinear(0.04045), 0.04045 / 12.92, 1e-12);
  EXPECT_NEAR(r.toLinear(0.5), std::pow((0.5 + 0.055) / 1.055, 2.4), 1e-15);
  EXPECT_NEAR(r.toLinear(0.5), 0.21404114048223255, 1e-15);  // [C] the formula in Python
  EXPECT_DOUBLE_EQ(r.toLinear(1), 1);
  EXPECT_DOUBLE_EQ(r.toLinear(0), 0);
  EXPECT_NEAR(r.toEncoded(0.18), 0.46135612950044164, 1e-14);  // 18 % grey encodes to 117.6 of 255
  EXPECT_NEAR(r.toLinear(r.toEncoded(0.0031308)), 0.0031308, 1e-12);
}

TEST(Response, EveryResponseRoundTripsAndIsMonotone) {
  for (const auto& r : allResponses()) {
    double prev = -1;
    for (int i = 0; i <= 1000; ++i) {
      const double e = i / 1000.0, s = r.toLinear(e);
      EXPECT_GT(s, prev) << r.describe() << " at " << e;
      prev = s;
      EXPECT_NEAR(r.toEncoded(s), e, 1e-12) << r.describe();
    }
    EXPECT_DOUBLE_EQ(r.toLinear(0), 0) << r.describe();
    EXPECT_DOUBLE_EQ(r.toLinear(1), 1) << r.describe();
    EXPECT_TRUE(std::isnan(r.toLinear(kNaN)));
  }
}

TEST(Response, BadResponsesAreRefused) {
  EXPECT_FALSE(CameraResponse::gamma(kNaN).ok());
  EXPECT_FALSE(CameraResponse::gamma(0).ok());
  EXPECT_FALSE(CameraResponse::gamma(-2.2).ok());
  EXPECT_FALSE(CameraResponse::table({0.5}).ok());
  EXPECT_FALSE(CameraResponse::table({0, 0.5, 0.5, 1}).ok());
  EXPECT_FALSE(CameraResponse::table({-0.1, 1}).ok());
  EXPECT_FALSE(CameraResponse::table({0, kNaN, 1}).ok());
  const auto t = CameraResponse::table({0, 2, 4});  // normalised by its top
  ASSERT_TRUE(t.ok());
  EXPECT_DOUBLE_EQ(t->toLinear(0.5), 0.5);
  EXPECT_NE(CameraResponse::table({0, 0.5, 0.4}).error().message.find("node 2 does not increase"), std::string::npos);
}

TEST(Response, CodesAtTheExtremesAreBoundsOrExact) {
  for (int bits : {8, 10}) {
    for (const auto& r : allResponses()) {
      PixelEncoding enc{bits, r, 0};
      const double full = enc.fullScale_codes();
      auto top = linearFromCode(full, enc);
      ASSERT_TRUE(top.ok());
      EXPECT_EQ(top->bound, Bound::Lower) << r.describe();
      EXPECT_NEAR(top->value, r.toLinear((full - 0.5) / full), 1e-15);
      auto below = linearFromCode(full - 1, enc);  // just below clipping: exact
      ASSERT_TRUE(below.ok());
      EXPECT_EQ(below->bound, Bound::Exact);
      EXPECT_NEAR(below->value, r.toLinear((full - 1) / full), 1e-15);
      EXPECT_LT(below->value, top->value);
      auto black = linearFromCode(0, enc);
      ASSERT_TRUE(black.ok());
      EXPECT_EQ(black->bound, Bound::Upper);
      EXPECT_NEAR(black->value, r.toLinear(0.5 / full), 1e-15);
      auto one = linearFromCode(1, enc);
      EXPECT_EQ(one->bound, Bound::Exact);
    }
  }
  PixelEncoding enc;
  EXPECT_FALSE(linearFromCode(kNaN, enc).ok());
  EXPECT_FALSE(linearFromCode(-1, enc).ok());
  EXPECT_FALSE(linearFromCode(256, enc).ok());
  EXPECT_FALSE(linearFromCode(10, PixelEncoding{0, CameraResponse::srgb(), 0}).ok());
  EXPECT_FALSE(linearFromCode(10, PixelEncoding{10, CameraResponse::linear(), 1100}).ok());
  EXPECT_FALSE(codeFromLinear(-0.1, enc).ok());
  EXPECT_FALSE(codeFromLinear(kNaN, enc).ok());
}

TEST(Response, RawBlackLevel) {
  // IMX219 raw 10-bit: black 64, full 1023.
  PixelEncoding enc{10, CameraResponse::linear(), 64};
  auto p = codeFromLinear(0.5, enc);
  ASSERT_TRUE(p.ok());
  EXPECT_DOUBLE_EQ(p->code, 64 + 0.5 * (1023 - 64));
  auto s = linearFromCode(p->code, enc);
  EXPECT_DOUBLE_EQ(s->value, 0.5);
  EXPECT_EQ(linearFromCode(64, enc)->bound, Bound::Upper);
  EXPECT_EQ(linearFromCode(30, enc)->bound, Bound::Upper);  // below black (noise): still black
}

// A scene of known luminance, a known exposure, a known pixel: L = 1000 cd/m², t = 1/500 s, g = 2, N = 2, C from
// ISO 100 saturation speed (78/(0.65·100) = 1.2 cd·s/m²): s = 1000 · 0.002 · 2 / (4 · 1.2) = 0.8333…
TEST(Exposure, KnownLuminanceKnownPixelBothWays) {
  const Exposure e{1.0 / 500, 2, 1, 2.0};
  const auto cal = calibrationFromSaturationSpeed(100);
  ASSERT_TRUE(cal.ok());
  EXPECT_DOUBLE_EQ(cal->saturation_cds_m2, 1.2);
  auto s = signalFromLuminance(1000, e, *cal);
  ASSERT_TRUE(s.ok());
  EXPECT_NEAR(*s, 1000 * 0.002 * 2 / (4 * 1.2), 1e-15);
  for (const auto& r : allResponses()) {
    for (int bits : {8, 10}) {
      PixelEncoding enc{bits, r, 0};
      auto px = codeFromLuminance(1000, enc, e, *cal);
      ASSERT_TRUE(px.ok());
      EXPECT_FALSE(px->clipped);
      EXPECT_NEAR(px->code, enc.fullScale_codes() * r.toEncoded(*s), 1e-9);
      auto back = luminanceFromCode_cdm2(px->code, enc, e, *cal);
      ASSERT_TRUE(back.ok());
      EXPECT_EQ(back->bound, Bound::Exact);
      EXPECT_NEAR(back->value, 1000, 1e-9) << r.describe() << " " << bits;
      // Twice the luminance clips: the pixel says "at least".
      auto clipped = codeFromLuminance(2000, enc, e, *cal);
      EXPECT_TRUE(clipped->clipped);
      EXPECT_DOUBLE_EQ(clipped->code, enc.fullScale_codes());
      auto lower = luminanceFromCode_cdm2(clipped->code, enc, e, *cal);
      EXPECT_EQ(lower->bound, Bound::Lower);
      EXPECT_LT(lower->value, 2000);
      EXPECT_GT(lower->value, 1000);
      // Zero luminance is black: the pixel says "at most".
      auto zero = codeFromLuminance(0, enc, e, *cal);
      EXPECT_TRUE(zero->black);
      auto upper = luminanceFromCode_cdm2(zero->code, enc, e, *cal);
      EXPECT_EQ(upper->bound, Bound::Upper);
      EXPECT_GT(upper->value, 0);
    }
  }
  // Exposure is reciprocal: one stop more time, one stop less luminance for the same code.
  auto half = luminanceFromCode_cdm2(200, PixelEncoding{}, Exposure{2.0 / 500, 2, 1, 2.0}, *cal);
  auto full = luminanceFromCode_cdm2(200, PixelEncoding{}, e, *cal);
  EXPECT_NEAR(stopsBetween(full->value, half->value), 1.0, 1e-12);
}

TEST(Exposure, MeterEquation) {
  // N²/t = L·S/K: f/8, 1/125 s, ISO 100 meters 12.5 · 64 · 125 / 100 = 1000 cd/m² (EV100 = log2(8000) ≈ 12.97).
  const Exposure e{1.0 / 125, 1, 1, 8};
  auto l = meteredLuminance_cdm2(e, 100);
  ASSERT_TRUE(l.ok());
  EXPECT_NEAR(*l, 1000, 1e-9);
  EXPECT_NEAR(*exposureValue100_stops(e, 100), std::log2(64.0 * 125), 1e-12);
  // A camera calibrated by the meter equation puts that luminance at 18 % grey.
  auto cal = calibrationFromMeterEquation(100);
  ASSERT_TRUE(cal.ok());
  EXPECT_NEAR(*signalFromLuminance(*l, e, *cal), 0.18, 1e-12);
  // Gain counts as speed: ISO 100 at gain 4 meters like ISO 400.
  EXPECT_NEAR(*meteredLuminance_cdm2(Exposure{1.0 / 125, 4, 1, 8}, 100), 250, 1e-9);
  EXPECT_FALSE(calibrationFromMeterEquation(100, 0).ok());
  EXPECT_FALSE(calibrationFromMeterEquation(100, 1.5).ok());
  EXPECT_FALSE(calibrationFromSaturationSpeed(0).ok());
  EXPECT_FALSE(calibrationFromSaturationSpeed(kNaN).ok());
}

TEST(Exposure, BadExposuresAreRefusedWithTheirName) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  auto msg = [&](const Exposure& e) {
    auto r = signalFromLuminance(100, e, cal);
    return r.ok() ? std::string("accepted") : r.error().message;
  };
  EXPECT_NE(msg({0, 1, 1, 2}).find("exposure time"), std::string::npos);
  EXPECT_NE(msg({-0.01, 1, 1, 2}).find("exposure time"), std::string::npos);
  EXPECT_NE(msg({kNaN, 1, 1, 2}).find("exposure time (s) = NaN"), std::string::npos);
  EXPECT_NE(msg({0.01, 0, 1, 2}).find("analogue gain"), std::string::npos);
  EXPECT_NE(msg({0.01, 1, kNaN, 2}).find("digital gain"), std::string::npos);
  EXPECT_NE(msg({0.01, 1, 1, 0}).find("f-number"), std::string::npos);
  EXPECT_NE(msg({0.01, 1e5, 1, 2}).find("analogue gain"), std::string::npos);
  EXPECT_FALSE(signalFromLuminance(kNaN, {0.01, 1, 1, 2}, cal).ok());
  EXPECT_FALSE(signalFromLuminance(-1, {0.01, 1, 1, 2}, cal).ok());
  EXPECT_FALSE(luminanceFromSignal_cdm2({-0.5, Bound::Exact}, {0.01, 1, 1, 2}, cal).ok());
  EXPECT_FALSE(signalFromLuminance(100, {0.01, 1, 1, 2}, SensorCalibration{0}).ok());
  // From recorded controls.
  auto fromControls = exposureFromControls(10000, 2.0, 1.0, 2.0);
  ASSERT_TRUE(fromControls.ok());
  EXPECT_DOUBLE_EQ(fromControls->exposure_s, 0.01);
  EXPECT_FALSE(exposureFromControls(std::nullopt, 2.0, 1.0, 2.0).ok());
  EXPECT_FALSE(exposureFromControls(10000, std::nullopt, 1.0, 2.0).ok());
  EXPECT_TRUE(exposureFromControls(10000, std::nullopt, 1.0, 2.0, true).ok());
  EXPECT_FALSE(exposureFromControls(0, 1.0, 1.0, 2.0).ok());
}

TEST(Exposure, PerChannelWhiteBalance) {
  // A grey scene under a warm light: the sensor's raw blue is weak, the ISP's gains (red 1.5, blue 2.5) balance it.
  const Exposure e{0.01, 1, 1, 2};
  const auto cal = *calibrationFromSaturationSpeed(100);
  const WhiteBalanceGains wb{1.5, 2.5};
  const Vec3 scene(40, 30, 12);  // cd/m² per channel, as the unity-gain channels see it
  auto px = codesFromSceneRgb(scene, PixelEncoding{10, CameraResponse::srgb(), 0}, e, cal, wb);
  ASSERT_TRUE(px.ok());
  auto back = sceneRgbFromCodes_cdm2({(*px)[0].code, (*px)[1].code, (*px)[2].code},
                                     PixelEncoding{10, CameraResponse::srgb(), 0}, e, cal, wb);
  ASSERT_TRUE(back.ok());
  for (int c = 0; c < 3; ++c) EXPECT_NEAR((*back)[static_cast<std::size_t>(c)].value, scene[c], 1e-9);
  // The balanced signals are (60, 30, 30) · k: equal red... blue, as the ISP meant.
  auto k = *signalPerLuminance(e, cal);
  EXPECT_NEAR(CameraResponse::srgb().toLinear((*px)[2].code / 1023), 30 * k, 1e-12);
  EXPECT_FALSE(removeWhiteBalance(scene, WhiteBalanceGains{0, 1}).ok());
  EXPECT_FALSE(removeWhiteBalance(scene, WhiteBalanceGains{1, kNaN}).ok());
  EXPECT_TRUE(std::isnan(stopsBetween(0, 1)));
  EXPECT_DOUBLE_EQ(stopsBetween(4, 1), 2);
}

}  // namespace
}  // namespace facelight::photometry
