// The clear-sky sun: the Kasten–Young air mass against its closed form and its published horizon value (37.92),
// the IES direct-normal and sky illuminance against their formulas, evaluated independently ([C]: Python), and
// against render/sky's spectral sun (Preetham/Leckner transmittance, a different model) within the spread of
// clear-sky models; the shadow ratio's closed form and edges; the SH illuminance against a uniform sky.
#include "facelight/photometry/daylight.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "facelight/render/sky.hpp"

namespace facelight::photometry {
namespace {

TEST(Daylight, KastenYoungAirMass) {
  // [C] m = 1/(sin h + 0.50572 (h + 6.07995)^-1.6364), evaluated in Python.
  const struct {
    double h, m;
  } rows[] = {{90, 0.999712}, {60, 1.153992}, {30, 1.994293}, {10, 5.586036}, {5, 10.305791}};
  for (const auto& r : rows) EXPECT_NEAR(*airMassKastenYoung(degToRad(r.h)), r.m, 1e-6) << r.h;
  // Kasten & Young 1989: 37.9196 at the horizon (their formula; the model atmosphere's value is 38.0868).
  EXPECT_NEAR(*airMassKastenYoung(0), 37.9196, 1e-4);
  // Above ~20° it is the plane-parallel 1/sin h within 0.4 %.
  EXPECT_NEAR(*airMassKastenYoung(degToRad(30)) * std::sin(degToRad(30)), 1, 4e-3);
  EXPECT_FALSE(airMassKastenYoung(degToRad(-10)).ok());
  EXPECT_FALSE(airMassKastenYoung(std::numeric_limits<double>::quiet_NaN()).ok());
}

TEST(Daylight, IesClearSky) {
  // [C] E_dn = 127500 exp(−0.21 m_KY), E_kh = 800 + 15500 √sin h (lux), in Python.
  const struct {
    double h, dn, sky;
  } rows[] = {{90, 103355.742, 16300.000},
              {60, 100060.799, 15224.375},
              {30, 83873.932, 11760.155},
              {10, 39450.583, 7259.023},
              {5, 14642.089, 5375.933}};
  for (const auto& r : rows) {
    auto c = clearSkyIlluminance(degToRad(r.h));
    ASSERT_TRUE(c.ok());
    EXPECT_NEAR(c->directNormal_lux, r.dn, 1e-2) << r.h;
    EXPECT_NEAR(c->skyHorizontal_lux, r.sky, 1e-2) << r.h;
    EXPECT_NEAR(c->globalHorizontal_lux, r.dn * std::sin(degToRad(r.h)) + r.sky, 1e-2);
  }
  // The sun at or below the horizon: zeros, not an error.
  auto night = clearSkyIlluminance(degToRad(-3));
  ASSERT_TRUE(night.ok());
  EXPECT_EQ(night->directNormal_lux, 0);
  EXPECT_EQ(night->skyHorizontal_lux, 0);
  // Perihelion (3 January) is 3.4 % brighter than the mean distance.
  EXPECT_NEAR(
      clearSkyIlluminance(degToRad(60), 2)->directNormal_lux / clearSkyIlluminance(degToRad(60))->directNormal_lux,
      1.034, 1e-9);
  EXPECT_FALSE(clearSkyIlluminance(std::numeric_limits<double>::quiet_NaN()).ok());
  EXPECT_FALSE(clearSkyIlluminance(0.5, 400).ok());
  EXPECT_FALSE(clearSkyIlluminance(0.5, 0, -1).ok());
}

TEST(Daylight, AgreesWithRenderSkysSpectralSun) {
  // render/sky's sun: E0 exp(−m(τ_R + τ_a)) per channel (Leckner Rayleigh, Ångström aerosol, turbidity T). At T = 2.5
  // (a clear day) the two models agree within 25 % above 10° elevation; the IES model's c = 0.21 is an average.
  for (double h : {10.0, 20.0, 30.0, 45.0, 60.0, 80.0}) {
    const double ies = clearSkyIlluminance(degToRad(h))->directNormal_lux;
    const double preetham = sky::luminanceOf(sky::sunIlluminanceClear(2.5, degToRad(90 - h))) * 1000;
    std::printf("sun at %4.0f deg: IES %8.0f lux, render/sky (T 2.5) %8.0f lux, ratio %.3f\n", h, ies, preetham,
                ies / preetham);
    EXPECT_NEAR(ies / preetham, 1, 0.25) << h;
  }
}

TEST(Shadow, RatioClosedFormAndEdges) {
  // E_sky 15000, sun 100000 at 30°: 15000 / (15000 + 50000) = 0.2308.
  EXPECT_NEAR(*shadowDarkeningRatio(100000, degToRad(30), 15000), 15000.0 / 65000.0, 1e-15);
  EXPECT_DOUBLE_EQ(*shadowDarkeningRatio(100000, degToRad(-1), 15000), 1);  // sun down: no shadow
  EXPECT_DOUBLE_EQ(*shadowDarkeningRatio(0, degToRad(30), 15000), 1);
  EXPECT_DOUBLE_EQ(*shadowDarkeningRatio(100000, degToRad(30), 0), 0);  // no sky: black shadow
  EXPECT_FALSE(shadowDarkeningRatio(0, degToRad(30), 0).ok());
  EXPECT_FALSE(shadowDarkeningRatio(-1, degToRad(30), 10).ok());
  EXPECT_FALSE(shadowDarkeningRatio(std::numeric_limits<double>::quiet_NaN(), 0.5, 10).ok());
  EXPECT_FALSE(shadowDarkeningRatio(1, std::numeric_limits<double>::quiet_NaN(), 10).ok());
  // With the IES sky at 30°: sky 11760, direct 41937 → 0.219.
  auto c = *clearSkyIlluminance(degToRad(30));
  EXPECT_NEAR(*shadowDarkeningRatio(c.directNormal_lux, degToRad(30), c.skyHorizontal_lux),
              c.skyHorizontal_lux / c.globalHorizontal_lux, 1e-15);
}

TEST(Shadow, ShIlluminanceOfAUniformSky) {
  // A uniform radiance L over the whole sphere: L_00 = 2√π L, E = π L on any plane (numerics.md §1.6).
  Sh9 sh{};
  sh[0] = 2 * std::sqrt(kPi) * 1000;
  for (const Vec3& n : {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0.3, -0.4, 0.5)})
    EXPECT_NEAR(*illuminanceFromSh_lux(sh, n), kPi * 1000, 1e-9);
  // The upper hemisphere only (L = 1000 for z > 0): its SH to band 2 gives E(up) = π·1000·(1/2 + 1/2·… ) — the
  // clamped-cosine projection of a hemisphere: L_00 = √π·L, L_10 = √(3π)/2·L; E(up) = π/2·L + 2π/3·√(3π)/2·L·Y_10.
  Sh9 hemi{};
  hemi[0] = std::sqrt(kPi) * 1000;
  hemi[2] = std::sqrt(3 * kPi) / 2 * 1000;
  const double expect = kPi * hemi[0] * 0.28209479177387814 + 2 * kPi / 3 * hemi[2] * 0.48860251190291992;
  EXPECT_NEAR(*illuminanceFromSh_lux(hemi, Vec3(0, 0, 1)), expect, 1e-9);
  EXPECT_NEAR(expect / (kPi * 1000), 1.0, 0.01);  // truncated at band 1: within 1 % of the true πL (it is 1.0 exactly)
  EXPECT_NEAR(*shadowDarkeningRatioSh(0, 0.5, sh), 1.0, 1e-15);
  EXPECT_NEAR(*shadowDarkeningRatioSh(kPi * 1000 / std::sin(0.5), 0.5, sh), 0.5, 1e-12);
  EXPECT_FALSE(illuminanceFromSh_lux(sh, Vec3::Zero()).ok());
  sh[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(illuminanceFromSh_lux(sh, Vec3(0, 0, 1)).ok());
  // Our basis is conventions.hpp's (CS phase): Y_1,1 = −√(3/4π) x.
  EXPECT_NEAR(shBasis9(Vec3(1, 0, 0))[3], -0.48860251190291992, 1e-16);
  EXPECT_NEAR(shBasis9(Vec3(0, 1, 0))[1], -0.48860251190291992, 1e-16);
}

}  // namespace
}  // namespace facelight::photometry
