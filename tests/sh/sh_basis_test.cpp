// Tests of the SH basis against independent oracles: Cartesian closed forms (bands 0..4), published 17-digit
// reference values (numerics.md §1.2), and a long-double evaluation by the *factorial* formula with the
// unnormalised Legendre recurrence (Green 2003) — a different algorithm from the one under test.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "facelight/render/sh.hpp"
#include "sh_test_util.hpp"

namespace facelight::sh {
namespace {

std::vector<double> eval(const Vec3& d, int band) {
  std::vector<double> y(static_cast<std::size_t>(shCount(band)));
  evalBasis(d, band, y);
  return y;
}

// Closed forms with the CS phase (odd m negative relative to Ramamoorthi–Hanrahan's table).
std::vector<double> closedForm(const Vec3& d) {
  const double x = d.x(), y = d.y(), z = d.z();
  const double pi = kPi;
  std::vector<double> r(25);
  r[0] = 0.5 / std::sqrt(pi);
  r[1] = -std::sqrt(3 / (4 * pi)) * y;
  r[2] = std::sqrt(3 / (4 * pi)) * z;
  r[3] = -std::sqrt(3 / (4 * pi)) * x;
  r[4] = 0.5 * std::sqrt(15 / pi) * x * y;
  r[5] = -0.5 * std::sqrt(15 / pi) * y * z;
  r[6] = 0.25 * std::sqrt(5 / pi) * (3 * z * z - 1);
  r[7] = -0.5 * std::sqrt(15 / pi) * x * z;
  r[8] = 0.25 * std::sqrt(15 / pi) * (x * x - y * y);
  r[9] = -0.25 * std::sqrt(35 / (2 * pi)) * y * (3 * x * x - y * y);
  r[10] = 0.5 * std::sqrt(105 / pi) * x * y * z;
  r[11] = -0.25 * std::sqrt(21 / (2 * pi)) * y * (5 * z * z - 1);
  r[12] = 0.25 * std::sqrt(7 / pi) * z * (5 * z * z - 3);
  r[13] = -0.25 * std::sqrt(21 / (2 * pi)) * x * (5 * z * z - 1);
  r[14] = 0.25 * std::sqrt(105 / pi) * z * (x * x - y * y);
  r[15] = -0.25 * std::sqrt(35 / (2 * pi)) * x * (x * x - 3 * y * y);
  r[16] = 0.75 * std::sqrt(35 / pi) * x * y * (x * x - y * y);
  r[17] = -0.75 * std::sqrt(35 / (2 * pi)) * y * z * (3 * x * x - y * y);
  r[18] = 0.75 * std::sqrt(5 / pi) * x * y * (7 * z * z - 1);
  r[19] = -0.75 * std::sqrt(5 / (2 * pi)) * y * z * (7 * z * z - 3);
  r[20] = (3.0 / 16.0) / std::sqrt(pi) * (35 * z * z * z * z - 30 * z * z + 3);
  r[21] = -0.75 * std::sqrt(5 / (2 * pi)) * x * z * (7 * z * z - 3);
  r[22] = (3.0 / 8.0) * std::sqrt(5 / pi) * (x * x - y * y) * (7 * z * z - 1);
  r[23] = -0.75 * std::sqrt(35 / (2 * pi)) * x * z * (x * x - 3 * y * y);
  r[24] = (3.0 / 16.0) * std::sqrt(35 / pi) * (x * x * (x * x - 3 * y * y) - y * y * (3 * x * x - y * y));
  return r;
}

std::vector<Vec3> testDirections() {
  std::vector<Vec3> dirs = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  for (double t : {1e-8, 1e-3, 0.3, 1.0, kPi / 2, 2.0, kPi - 1e-6}) {
    for (double p : {0.0, 0.5, 2.0, -2.5, kPi}) {
      dirs.emplace_back(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
    }
  }
  return dirs;
}

TEST(ShBasis, ClosedFormsToBand4) {
  for (const Vec3& d : testDirections()) {
    const auto y = eval(d, 4);
    const auto c = closedForm(d);
    for (int i = 0; i < 25; ++i) EXPECT_NEAR(y[i], c[i], 1e-12) << "i=" << i << " d=" << d.transpose();
  }
}

TEST(ShBasis, PublishedReferenceValues) {
  // numerics.md §1.2: θ = 1.0, φ = 0.5, CS phase included, 17 digits.
  const Vec3 d(std::sin(1.0) * std::cos(0.5), std::sin(1.0) * std::sin(0.5), std::cos(1.0));
  const auto y = eval(d, 10);
  struct Ref {
    int l, m;
    double v;
  };
  const Ref refs[] = {{0, 0, 0.28209479177387814},   {1, -1, -0.19711333486100637}, {1, 0, 0.26399306383411282},
                      {1, 1, -0.36081353924886717},  {2, -2, 0.32548287102387077},  {2, -1, -0.23814300462779765},
                      {2, 0, -0.03917802060397175},  {2, 1, -0.43591784598289521},  {2, 2, 0.20899014809753355},
                      {3, -3, -0.35068101475823114}, {3, 0, -0.31058118672096677},  {3, 2, 0.29875257328236967},
                      {4, 4, -0.13057605313077281},  {4, -3, -0.56842128269415426}, {6, 0, 0.28952756495971696},
                      {6, 5, 0.43218660347209409},   {10, 0, -0.33300846134751226}, {10, -7, 0.19662064309038631},
                      {10, 10, 0.038744666864387519}};
  for (const auto& r : refs) EXPECT_NEAR(y[shIndex(r.l, r.m)], r.v, 2e-15) << "l=" << r.l << " m=" << r.m;
}

TEST(ShBasis, FloatTwinMatchesDoubleAtLowBand) {
  for (const Vec3& d : testDirections()) {
    std::vector<float> yf(25);
    evalBasis(Vec3f(d.cast<float>()), 4, yf);
    const auto y = eval(d, 4);
    for (int i = 0; i < 25; ++i) EXPECT_NEAR(yf[i], y[i], 2e-6) << "i=" << i;
  }
}

}  // namespace
}  // namespace facelight::sh

namespace facelight::sh {
namespace {

// Independent reference: factorial normalisation with the unnormalised Legendre recurrence (Green 2003,
// google EvalSHSlow) in long double (64-bit mantissa on x86-64), angle via atan2 — a different algorithm.
long double refY(int l, int m, const Vec3& d) {
  const long double x = d.x(), y = d.y(), z = d.z();
  const long double s = std::sqrt(x * x + y * y);
  const int am = std::abs(m);
  long double pmm = 1;  // (−1)^m (2m−1)!! s^m
  for (int k = 1; k <= am; ++k) pmm *= -(2.0L * k - 1) * s;
  long double p = pmm;
  if (l > am) {
    long double pPrev = pmm, pCur = z * (2.0L * am + 1) * pmm;
    for (int ll = am + 2; ll <= l; ++ll) {
      const long double next = (z * (2.0L * ll - 1) * pCur - (ll + am - 1.0L) * pPrev) / (ll - am);
      pPrev = pCur;
      pCur = next;
    }
    p = pCur;
  }
  long double ratio = 1;  // (l−|m|)!/(l+|m|)!
  for (int k = l - am + 1; k <= l + am; ++k) ratio /= k;
  const long double pi = 3.141592653589793238462643383279502884L;
  const long double k = std::sqrt((2.0L * l + 1) / (4 * pi) * ratio);
  const long double phi = std::atan2(y, x);
  if (m == 0) return k * p;
  const long double sq2 = std::sqrt(2.0L);
  return m > 0 ? sq2 * k * p * std::cos(am * phi) : sq2 * k * p * std::sin(am * phi);
}

struct BandError {
  double dbl = 0, flt = 0;
};

BandError maxErrorAtBand(int band) {
  BandError e;
  std::vector<double> yd(static_cast<std::size_t>(shCount(band)));
  std::vector<float> yf(yd.size());
  for (const Vec3& d : testDirections()) {
    evalBasis(d, band, yd);
    const Vec3f d32 = d.cast<float>();
    evalBasis(d32, band, yf);
    // The float path sees the float-rounded direction: compare it with the reference at that direction (read back
    // through volatile: GCC at -O2 otherwise kept the unrounded doubles here, measured: the reference at d itself).
    volatile float vx = d32.x(), vy = d32.y(), vz = d32.z();
    const Vec3 df(vx, vy, vz);
    for (int m = -band; m <= band; ++m) {
      const auto i = static_cast<std::size_t>(shIndex(band, m));
      e.dbl = std::max(e.dbl, static_cast<double>(std::abs(yd[i] - refY(band, m, d))));
      e.flt = std::max(e.flt, static_cast<double>(std::abs(yf[i] - refY(band, m, df.normalized()))));
    }
  }
  return e;
}

TEST(ShBasis, HighBandAgainstLongDoubleReference) {
  // Envelopes: numerics.md §1.2 measured 5.7e-14 (double) at l = 30. The float overload rounds the double
  // recurrence, so it is within float's rounding of |Y| <= 5.6 (~3e-7) at every band; float arithmetic was 2.1e-5
  // at l = 30 and 5.9e-4 at l = 100 (numerics.md; before tests/stability).
  struct Row {
    int band;
    double dblTol, fltTol;
  };
  for (const Row& r : {Row{1, 1e-15, 1e-7}, Row{8, 1e-14, 3e-7}, Row{16, 3e-14, 3e-7}, Row{30, 1e-13, 3e-7},
                       Row{40, 2e-13, 3e-7}, Row{100, 2e-12, 3e-7}}) {
    const BandError e = maxErrorAtBand(r.band);
    std::printf("band %2d: max |Y - Y_ref| double %.2e float %.2e\n", r.band, e.dbl, e.flt);
    EXPECT_LT(e.dbl, r.dblTol) << "band " << r.band;
    EXPECT_LT(e.flt, r.fltTol) << "band " << r.band;
  }
}

TEST(ShBasis, PolesHaveOnlyZonalTerms) {
  for (double zs : {1.0, -1.0}) {
    const auto y = eval(Vec3(0, 0, zs), 30);
    for (int l = 0; l <= 30; ++l) {
      for (int m = -l; m <= l; ++m) {
        const double v = y[static_cast<std::size_t>(shIndex(l, m))];
        if (m != 0) {
          EXPECT_EQ(v, 0.0) << "l=" << l << " m=" << m;
        } else {  // Y_l0(±z) = (±1)^l sqrt((2l+1)/4π)
          const double expect = ((l % 2 == 1 && zs < 0) ? -1 : 1) * std::sqrt((2 * l + 1) / (4 * kPi));
          EXPECT_NEAR(v, expect, 1e-13) << "l=" << l;
        }
      }
    }
  }
}

TEST(ShBasis, ParityAndAdditionTheorem) {
  const Vec3 a = Vec3(0.3, -0.5, 0.8).normalized(), b = Vec3(-0.7, 0.1, 0.2).normalized();
  const int band = 20;
  const auto ya = eval(a, band), yna = eval(-a, band), yb = eval(b, band);
  const double t = a.dot(b);
  for (int l = 0; l <= band; ++l) {
    const double pl = testing::legendre(l, t);
    double sum = 0;
    for (int m = -l; m <= l; ++m) {
      const auto i = static_cast<std::size_t>(shIndex(l, m));
      sum += ya[i] * yb[i];
      EXPECT_NEAR(yna[i], (l % 2 ? -1 : 1) * ya[i], 1e-13);  // Y_lm(−d) = (−1)^l Y_lm(d)
    }
    EXPECT_NEAR(sum, (2 * l + 1) / (4 * kPi) * pl, 1e-12) << "l=" << l;
  }
}

TEST(ShBasis, NonUnitZeroAndNonFiniteInput) {
  const auto unit = eval(Vec3(1, 2, 3).normalized(), 6);
  const auto scaled = eval(Vec3(10, 20, 30), 6);
  for (std::size_t i = 0; i < unit.size(); ++i) EXPECT_NEAR(unit[i], scaled[i], 1e-14);
  for (const Vec3& bad : {Vec3(0, 0, 0), Vec3(std::nan(""), 0, 1), Vec3(INFINITY, 0, 0)}) {
    for (double v : eval(bad, 3)) EXPECT_TRUE(std::isnan(v));
  }
  std::vector<double> small(8);
  EXPECT_THROW(evalBasis(Vec3(0, 0, 1), 2, small), std::invalid_argument);
  EXPECT_THROW(evalBasis(Vec3(0, 0, 1), -1, small), std::invalid_argument);
}

TEST(ShBasis, CondonShortleyConversion) {
  std::vector<double> c(9, 1.0);
  toCondonShortley(c);
  const double expect[9] = {1, -1, 1, -1, 1, -1, 1, -1, 1};
  for (int i = 0; i < 9; ++i) EXPECT_EQ(c[i], expect[i]);
  fromCondonShortley(c);
  for (double v : c) EXPECT_EQ(v, 1.0);
  std::vector<double> bad(5);
  EXPECT_THROW(toCondonShortley(bad), std::invalid_argument);
  EXPECT_EQ(bandOfCount(81), 8);
  EXPECT_EQ(bandOfCount(80), -1);
}

}  // namespace
}  // namespace facelight::sh
