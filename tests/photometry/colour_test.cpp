// Colour: ΔE2000 against the 34 test pairs of Sharma, Wu & Dalal 2005 (Table 1, 4 decimals: tolerance 1e-4), CIELAB
// round trips through the CIE knee, CCT by McCamy against the CIE illuminants D65 (6504 K) and A (2856 K), the loci
// against the CIE's published chromaticities, and out-of-range colours said.
#include "facelight/photometry/colour.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace facelight::photometry {
namespace {

struct Pair {
  double l1, a1, b1, l2, a2, b2, de;
};
// Sharma, Wu & Dalal 2005, "The CIEDE2000 color-difference formula: implementation notes, supplementary test data,
// and mathematical observations", Color Res. Appl. 30(1):21–30, Table 1 (pairs 1–34).
const Pair kSharma[34] = {
    {50.0000, 2.6772, -79.7751, 50.0000, 0.0000, -82.7485, 2.0425},
    {50.0000, 3.1571, -77.2803, 50.0000, 0.0000, -82.7485, 2.8615},
    {50.0000, 2.8361, -74.0200, 50.0000, 0.0000, -82.7485, 3.4412},
    {50.0000, -1.3802, -84.2814, 50.0000, 0.0000, -82.7485, 1.0000},
    {50.0000, -1.1848, -84.8006, 50.0000, 0.0000, -82.7485, 1.0000},
    {50.0000, -0.9009, -85.5211, 50.0000, 0.0000, -82.7485, 1.0000},
    {50.0000, 0.0000, 0.0000, 50.0000, -1.0000, 2.0000, 2.3669},
    {50.0000, -1.0000, 2.0000, 50.0000, 0.0000, 0.0000, 2.3669},
    {50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0009, 7.1792},
    {50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0010, 7.1792},
    {50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0011, 7.2195},
    {50.0000, 2.4900, -0.0010, 50.0000, -2.4900, 0.0012, 7.2195},
    {50.0000, -0.0010, 2.4900, 50.0000, 0.0009, -2.4900, 4.8045},
    {50.0000, -0.0010, 2.4900, 50.0000, 0.0010, -2.4900, 4.8045},
    {50.0000, -0.0010, 2.4900, 50.0000, 0.0011, -2.4900, 4.7461},
    {50.0000, 2.5000, 0.0000, 50.0000, 0.0000, -2.5000, 4.3065},
    {50.0000, 2.5000, 0.0000, 73.0000, 25.0000, -18.0000, 27.1492},
    {50.0000, 2.5000, 0.0000, 61.0000, -5.0000, 29.0000, 22.8977},
    {50.0000, 2.5000, 0.0000, 56.0000, -27.0000, -3.0000, 31.9030},
    {50.0000, 2.5000, 0.0000, 58.0000, 24.0000, 15.0000, 19.4535},
    {50.0000, 2.5000, 0.0000, 50.0000, 3.1736, 0.5854, 1.0000},
    {50.0000, 2.5000, 0.0000, 50.0000, 3.2972, 0.0000, 1.0000},
    {50.0000, 2.5000, 0.0000, 50.0000, 1.8634, 0.5757, 1.0000},
    {50.0000, 2.5000, 0.0000, 50.0000, 3.2592, 0.3350, 1.0000},
    {60.2574, -34.0099, 36.2677, 60.4626, -34.1751, 39.4387, 1.2644},
    {63.0109, -31.0961, -5.8663, 62.8187, -29.7946, -4.0864, 1.2630},
    {61.2901, 3.7196, -5.3901, 61.4292, 2.2480, -4.9620, 1.8731},
    {35.0831, -44.1164, 3.7933, 35.0232, -40.0716, 1.5901, 1.8645},
    {22.7233, 20.0904, -46.6940, 23.0331, 14.9730, -42.5619, 2.0373},
    {36.4612, 47.8580, 18.3852, 36.2715, 50.5065, 21.2231, 1.4146},
    {90.8027, -2.0831, 1.4410, 91.1528, -1.6435, 0.0447, 1.4441},
    {90.9257, -0.5406, -0.9208, 88.6381, -0.8985, -0.7239, 1.5381},
    {6.7747, -0.2908, -2.4247, 5.8714, -0.0985, -2.2286, 0.6377},
    {2.0776, 0.0795, -1.1350, 0.9033, -0.0636, -0.5514, 0.9082},
};

TEST(DeltaE2000, SharmaWuDalal34Pairs) {
  double worst = 0;
  for (int i = 0; i < 34; ++i) {
    const Pair& p = kSharma[i];
    const Vec3 a(p.l1, p.a1, p.b1), b(p.l2, p.a2, p.b2);
    const double d = deltaE2000(a, b);
    // The table's 4 decimals: |ΔE − table| ≤ 5e-5 rounding; the brief's 1e-4.
    EXPECT_NEAR(d, p.de, 1e-4) << "pair " << i + 1;
    EXPECT_NEAR(deltaE2000(b, a), d, 1e-12) << "pair " << i + 1 << " symmetry";
    worst = std::max(worst, std::abs(d - p.de));
  }
  RecordProperty("max_abs_error", std::to_string(worst));
  std::printf("ΔE2000: 34 Sharma pairs, max |error| = %.3g\n", worst);
  EXPECT_LT(worst, 5.001e-5);  // every pair rounds to the table's value
  EXPECT_EQ(deltaE2000(Vec3(50, 20, -30), Vec3(50, 20, -30)), 0);
}

TEST(Lab, SrgbRoundTripAndKnownValues) {
  // White is L* 100, a* = b* = 0 exactly; black 0; mid grey (sRGB 0.5 → Y 0.214) L* = 53.39 ([C] CIE 15 formula).
  const Vec3 w = srgbToLab(Vec3::Ones());
  EXPECT_NEAR(w.x(), 100, 1e-12);
  EXPECT_NEAR(w.y(), 0, 1e-12);
  EXPECT_NEAR(w.z(), 0, 1e-12);
  EXPECT_NEAR(srgbToLab(Vec3::Zero()).norm(), 0, 1e-12);
  EXPECT_NEAR(srgbToLab(Vec3::Constant(0.5)).x(), 116 * std::cbrt(0.21404114048223255) - 16, 1e-9);
  // sRGB red: L* 53.24, a* 80.09, b* 67.20 as commonly published (from the unrounded primaries; the IEC 4-digit
  // matrix here gives b* 67.22).
  const Vec3 red = srgbToLab(Vec3(1, 0, 0));
  EXPECT_NEAR(red.x(), 53.24, 0.01);
  EXPECT_NEAR(red.y(), 80.09, 0.02);
  EXPECT_NEAR(red.z(), 67.20, 0.03);
  double worst = 0;
  for (double r = 0; r <= 1; r += 0.0625)
    for (double g = 0; g <= 1; g += 0.0625)
      for (double b = 0; b <= 1; b += 0.0625)
        worst = std::max(worst, (labToSrgb(srgbToLab(Vec3(r, g, b))) - Vec3(r, g, b)).norm());
  EXPECT_LT(worst, 1e-12);
  // Through the CIE knee (Y/Yn = 216/24389): continuous in L*.
  const Vec3 white = d65WhiteXyz();
  const double yk = 216.0 / 24389.0;
  const double below = xyzToLab(white * (yk * (1 - 1e-12))).x(), above = xyzToLab(white * (yk * (1 + 1e-12))).x();
  EXPECT_NEAR(below, 8.0, 1e-9);
  EXPECT_NEAR(above, 8.0, 1e-9);
}

TEST(Cct, McCamyAtTheCieIlluminants) {
  // CIE 15:2004 Table T.3 (2° observer): D65 (0.31271, 0.32902), A (0.44757, 0.40745); D50 (0.34567, 0.35850).
  auto d65 = cctMcCamy_K({0.31271, 0.32902});
  ASSERT_TRUE(d65.ok());
  EXPECT_NEAR(d65->cct_K, 6504, 2);
  EXPECT_TRUE(d65->inRange) << d65->note;
  EXPECT_NEAR(d65->duv, 0.0032, 0.0003);  // D65 sits above the locus (Ohno 2014: Duv ≈ +0.0032)
  auto a = cctMcCamy_K({0.44757, 0.40745});
  ASSERT_TRUE(a.ok());
  EXPECT_NEAR(a->cct_K, 2856, 2);
  EXPECT_NEAR(a->duv, 0, 0.0006);  // A is a blackbody
  auto d50 = cctMcCamy_K({0.34567, 0.35850});
  EXPECT_NEAR(d50->cct_K, 5003, 3);
  std::printf("McCamy: D65 %.2f K, A %.2f K, D50 %.2f K\n", d65->cct_K, a->cct_K, d50->cct_K);
}

TEST(Cct, McCamyAlongTheLociAndOutOfRange) {
  // Along the Planckian locus (Kim): McCamy is within 0.4 % over 2500–8000 K, −1.0 % at 2000 K, −1.3 % at 10000 K
  // and −3.6 % at 12500 K ([C] the same formulas in Python); Hernández-Andrés within 0.2 % over 8000–25000 K, so
  // the automatic choice is within 1.1 % everywhere from 2000 to 25000 K.
  double worstMcCamy = 0, worstMid = 0, worstAuto = 0;
  for (double t = 2000; t <= 25000; t += 250) {
    const auto c = *planckianChromaticity(t);
    auto m = cctMcCamy_K(c);
    auto a = cct_K(c);
    ASSERT_TRUE(m.ok());
    ASSERT_TRUE(a.ok());
    if (t <= kMcCamyMax_K) worstMcCamy = std::max(worstMcCamy, std::abs(m->cct_K / t - 1));
    if (t >= 2500 && t <= 8000) worstMid = std::max(worstMid, std::abs(m->cct_K / t - 1));
    worstAuto = std::max(worstAuto, std::abs(a->cct_K / t - 1));
    if (t > 2000) {
      EXPECT_TRUE(a->inRange) << t << ": " << a->note;
    }
  }
  std::printf("CCT on the Planckian locus: McCamy 2000-12500 K %.3g, 2500-8000 K %.3g; auto 2000-25000 K %.3g\n",
              worstMcCamy, worstMid, worstAuto);
  EXPECT_LT(worstMid, 0.004);
  EXPECT_LT(worstMcCamy, 0.037);
  EXPECT_LT(worstAuto, 0.011);
  // McCamy says so at 2000 K: its 1979 K is just outside its range.
  EXPECT_FALSE(cctMcCamy_K(*planckianChromaticity(2000))->inRange);
  // Pure sRGB blue is nowhere near the locus: said, not a number to trust.
  auto blue = cctOfCameraRgb_K(Vec3(0, 0, 1), WhiteBalanceGains{});
  ASSERT_TRUE(blue.ok());
  EXPECT_FALSE(blue->inRange);
  EXPECT_NE(blue->note.find("Duv"), std::string::npos) << blue->note;
  // A bluish sky of 20000 K: on the locus, out of McCamy's range, inside Hernández-Andrés's.
  auto sky = cctMcCamy_K(*planckianChromaticity(20000));
  EXPECT_FALSE(sky->inRange);
  EXPECT_NE(sky->note.find("outside McCamy's range"), std::string::npos) << sky->note;
  auto skyHa = cct_K(*planckianChromaticity(20000));
  EXPECT_TRUE(skyHa->inRange) << skyHa->note;
  EXPECT_NEAR(skyHa->cct_K, 20000, 40);
  EXPECT_FALSE(cctHernandezAndres_K(*planckianChromaticity(2000))->inRange);
  auto candle = cctMcCamy_K(*planckianChromaticity(1700));
  EXPECT_FALSE(candle->inRange);
  EXPECT_FALSE(cctOfCameraRgb_K(Vec3::Zero(), WhiteBalanceGains{}).ok());
  EXPECT_FALSE(cctOfCameraRgb_K(Vec3(1, -1, 1), WhiteBalanceGains{}).ok());
  EXPECT_FALSE(cctMcCamy_K({std::numeric_limits<double>::quiet_NaN(), 0.3}).ok());
}

TEST(Cct, LociAndRgbAtACct) {
  // CIE 15:2004: D65's CCT 6504 K gives (0.3127, 0.3290) on the daylight locus; D50 5003 K (0.3457, 0.3585); D75.
  auto d65 = *daylightChromaticity(6504);
  EXPECT_NEAR(d65.x, 0.31271, 1e-4);
  EXPECT_NEAR(d65.y, 0.32902, 1e-4);
  auto d50 = *daylightChromaticity(5003);
  EXPECT_NEAR(d50.x, 0.34567, 2e-4);
  EXPECT_NEAR(d50.y, 0.35850, 2e-4);
  // Illuminant A is a 2856 K blackbody: Kim's spline within 6e-4.
  auto a = *planckianChromaticity(2856);
  EXPECT_NEAR(a.x, 0.44757, 6e-4);
  EXPECT_NEAR(a.y, 0.40745, 6e-4);
  // RGB: D65 is sRGB white; luminance 1; a blackbody at 2856 K is red > green > blue.
  auto rgb65 = *daylightLinearSrgb(6504);
  EXPECT_NEAR(rgb65.x(), 1, 2e-3);
  EXPECT_NEAR(rgb65.y(), 1, 2e-3);
  EXPECT_NEAR(rgb65.z(), 1, 2e-3);
  auto rgbA = *blackbodyLinearSrgb(2856);
  EXPECT_NEAR(linearSrgbToXyz(rgbA).y(), 1, 1e-12);
  EXPECT_GT(rgbA.x(), rgbA.y());
  EXPECT_GT(rgbA.y(), rgbA.z());
  // Round trip: the RGB of a CCT reads back as that CCT.
  for (double t : {2500.0, 3200.0, 4500.0, 5500.0, 6504.0, 9000.0}) {
    auto rgb = t < 4000 ? *blackbodyLinearSrgb(t) : *daylightLinearSrgb(t);
    auto back = cctOfCameraRgb_K(rgb, WhiteBalanceGains{});
    ASSERT_TRUE(back.ok());
    EXPECT_NEAR(back->cct_K / t, 1, 0.006) << t;
  }
  // WB: gains for 6504 K are ~1; a camera balanced for 3200 K, seeing a 3200 K light, gives grey, and un-balancing
  // its grey reads 3200 K again.
  auto g65 = *whiteBalanceGainsForCct(6504);
  EXPECT_NEAR(g65.red, 1, 3e-3);
  EXPECT_NEAR(g65.blue, 1, 3e-3);
  auto g32 = *whiteBalanceGainsForCct(3200);
  auto grey = cctOfCameraRgb_K(Vec3::Ones(), g32);
  EXPECT_NEAR(grey->cct_K, 3200, 20);
  EXPECT_FALSE(planckianChromaticity(1000).ok());
  EXPECT_FALSE(daylightChromaticity(3000).ok());
  EXPECT_FALSE(whiteBalanceGainsForCct(std::numeric_limits<double>::quiet_NaN()).ok());
}

}  // namespace
}  // namespace facelight::photometry
