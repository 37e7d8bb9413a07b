// The marker as a reflectance reference (marker_reference.hpp): cells rendered from a known illuminance through a
// known exposure and response give that illuminance back; flare added to every cell cancels; a clipped white, too
// few cells and an inverted print are refused with a message.
#include "facelight/photometry/marker_reference.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace facelight::photometry {
namespace {

struct Camera {
  PixelEncoding enc;
  Exposure e;
  SensorCalibration c{1.0};
  Camera() {
    enc.response = *CameraResponse::gamma(2.2);
    e.exposure_s = 1.0e-4;
    e.analogueGain = 2;
    e.fNumber = 2.2;
  }
  // The code a Lambertian print of reflectance rho shows under E (per channel), plus a flare luminance.
  [[nodiscard]] std::array<double, 3> codes(const Vec3& E, double rho, double flare_cdm2,
                                            const WhiteBalanceGains& wb = {}) const {
    const Vec3 L = E * rho / kPi + Vec3::Constant(flare_cdm2);
    auto px = codesFromSceneRgb(L, enc, e, c, wb);
    EXPECT_TRUE(px.ok());
    return {(*px)[0].code, (*px)[1].code, (*px)[2].code};
  }
};

std::vector<MarkerCellSample> cellsUnder(const Camera& s, const Vec3& E, double flare, const MarkerPrint& p,
                                         const WhiteBalanceGains& wb = {}) {
  std::vector<MarkerCellSample> cells;
  for (int i = 0; i < 20; ++i) cells.push_back({s.codes(E, p.white, flare, wb), true});
  for (int i = 0; i < 12; ++i) cells.push_back({s.codes(E, p.black, flare, wb), false});
  return cells;
}

TEST(MarkerReference, KnownIlluminanceComesBack) {
  const Camera s;
  const MarkerPrint p;
  // Signal of white: 0.85·E/π·t·g/(N²C) = 0.85·30000/π·1e-4·2/4.84 ≈ 0.335 (unclipped).
  const Vec3 E(31000, 30000, 33000);
  auto m = markerIlluminance(cellsUnder(s, E, 0, p), s.enc, s.e, s.c, {}, p);
  ASSERT_TRUE(m.ok()) << m.error().message;
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(m->illuminance_lux[ch], E[ch], 1e-6 * E[ch]);
  EXPECT_NEAR(m->luminous_lux, 0.2126 * 31000 + 0.7152 * 30000 + 0.0722 * 33000, 1e-3);
  EXPECT_EQ(m->whiteCells, 20);
  EXPECT_EQ(m->blackCells, 12);
  EXPECT_NEAR(m->contrast, 0.81 / 0.89, 1e-9);
  // Identical cells: only the print's 0.02 of 0.81 remains in the σ.
  EXPECT_NEAR(m->sigma_lux / m->luminous_lux, 0.02 / 0.81, 1e-9);
}

TEST(MarkerReference, FlareOnEveryCellCancelsAndWhiteBalanceIsRemoved) {
  const Camera s;
  const MarkerPrint p;
  const Vec3 E(20000, 20000, 20000);
  const WhiteBalanceGains wb{1.6, 1.3};
  auto m = markerIlluminance(cellsUnder(s, E, 150.0, p, wb), s.enc, s.e, s.c, wb, p);
  ASSERT_TRUE(m.ok()) << m.error().message;
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(m->illuminance_lux[ch], 20000, 1e-6 * 20000);
}

TEST(MarkerReference, MedianKeepsBlurredCellsOut) {
  const Camera s;
  const MarkerPrint p;
  const Vec3 E(25000, 25000, 25000);
  auto cells = cellsUnder(s, E, 0, p);
  // Four white cells mixed half and half with black by blur: the median is still the white's.
  for (int i = 0; i < 4; ++i) cells[static_cast<std::size_t>(i)].codes = s.codes(E, 0.5 * (p.white + p.black), 0);
  auto m = markerIlluminance(cells, s.enc, s.e, s.c, {}, p);
  ASSERT_TRUE(m.ok());
  EXPECT_NEAR(m->luminous_lux, 25000, 1e-6 * 25000);
  EXPECT_NEAR(m->sigma_lux / m->luminous_lux, 0.02 / 0.81, 1e-9);  // the MAD ignores a fifth of outliers too
}

TEST(MarkerReference, RefusesClippedTooFewAndInverted) {
  const Camera s;
  const MarkerPrint p;
  auto clipped = markerIlluminance(cellsUnder(s, Vec3::Constant(200000), 0, p), s.enc, s.e, s.c, {}, p);
  ASSERT_FALSE(clipped.ok());
  EXPECT_NE(clipped.error().message.find("clipped"), std::string::npos) << clipped.error().message;
  auto few = cellsUnder(s, Vec3::Constant(20000), 0, p);
  few.resize(22);  // 20 white, 2 black
  auto f = markerIlluminance(few, s.enc, s.e, s.c, {}, p);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().message.find("2 black"), std::string::npos) << f.error().message;
  auto inverted = cellsUnder(s, Vec3::Constant(20000), 0, p);
  for (auto& c : inverted) c.white = !c.white;
  EXPECT_FALSE(markerIlluminance(inverted, s.enc, s.e, s.c, {}, p).ok());
  // Blurred: every cell a 3:1 mix of its own print and the other's — contrast 0.5·0.81/0.89 = 0.46: refused.
  auto blurred = cellsUnder(s, Vec3::Constant(20000), 0, p);
  for (auto& c : blurred)
    c.codes =
        s.codes(Vec3::Constant(20000), c.white ? 0.75 * p.white + 0.25 * p.black : 0.25 * p.white + 0.75 * p.black, 0);
  auto b = markerIlluminance(blurred, s.enc, s.e, s.c, {}, p);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("contrast"), std::string::npos) << b.error().message;
  EXPECT_TRUE(markerIlluminance(blurred, s.enc, s.e, s.c, {}, p, 3, 0.4).ok());  // a looser gate takes it
  MarkerPrint bad;
  bad.black = 0.9;
  EXPECT_FALSE(markerIlluminance(cellsUnder(s, Vec3::Constant(20000), 0, p), s.enc, s.e, s.c, {}, bad).ok());
}

}  // namespace
}  // namespace facelight::photometry
