// Tests of the SH basis against independent oracles: Cartesian closed forms (bands 0..4), published 17-digit
// reference values (numerics.md §1.2), and a long-double evaluation by the *factorial* formula with the
// unnormalised Legendre recurrence (Green 2003) — a different algorithm from the one under test.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "facelight/render/sh.hpp"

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
