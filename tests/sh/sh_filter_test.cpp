// Irradiance convolution, windowing and zonal harmonics against closed forms, published tables and brute force.
#include "facelight/render/sh_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "facelight/render/sh.hpp"
#include "facelight/render/sh_projection.hpp"
#include "sh_test_util.hpp"

namespace facelight::sh {
namespace {

TEST(ShIrradiance, CosineLobeFactorsMatchClosedForms) {
  // Â_l (R&H 2001 eq. 9; numerics.md §1.6).
  EXPECT_DOUBLE_EQ(cosineLobeFactor(0), kPi);
  EXPECT_DOUBLE_EQ(cosineLobeFactor(1), 2 * kPi / 3);
  EXPECT_NEAR(cosineLobeFactor(2), kPi / 4, 1e-15);
  EXPECT_EQ(cosineLobeFactor(3), 0.0);
  EXPECT_NEAR(cosineLobeFactor(4), -kPi / 24, 1e-15);
  EXPECT_NEAR(cosineLobeFactor(6), kPi / 64, 1e-15);
  EXPECT_NEAR(cosineLobeFactor(8), -0.0245436926, 1e-10);
  // Independent oracle: the zonal coefficients of max(cos θ, 0), A_l = Â_l √((2l+1)/4π) = 2π ∫_0^1 t Ȳ_l0(t) dt,
  // integrated by Gauss–Legendre on [0, 1] (the integrand is a polynomial there: exact).
  std::vector<double> x, w;
  gaussLegendreNodes(20, x, w);
  for (int l = 0; l <= 30; ++l) {
    double integral = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double t = 0.5 * (x[i] + 1);
      const double pl = testing::legendre(l, t);
      integral += 0.5 * w[i] * t * pl;
    }
    const double expect = 2 * kPi * integral * std::sqrt((2 * l + 1) / (4 * kPi));
    EXPECT_NEAR(cosineLobeFactor(l) * std::sqrt((2 * l + 1) / (4 * kPi)), expect, 1e-14) << "l=" << l;
  }
}

TEST(ShIrradiance, ConstantRadianceGivesPi) {
  Coeffs c(25, 0.0);
  c[0] = 2 * std::sqrt(kPi) * 1.5;  // L = 1.5 everywhere
  for (const Vec3& n : {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(0.6, -0.8, 0)})
    EXPECT_NEAR(evalIrradiance(c, n), kPi * 1.5, 1e-14);
}

TEST(ShIrradiance, DeltaLightBand2MatchesPublishedRinging) {
  // numerics.md §1.5: a unit directional light in L2 has irradiance peak 1.0625 and minimum −0.0396 at γ = 122.2°.
  Coeffs c(9, 0.0);
  addDeltaLight(c, Vec3(0, 0, 1), 1.0);
  EXPECT_NEAR(evalIrradiance(c, Vec3(0, 0, 1)), 1.0625, 1e-12);  // = (1/4π)(π + 2π + 5π/4)·... closed form 17/16
  convolveIrradiance(c);
  const SphereMinimum m = minimumOnSphere(c);
  EXPECT_NEAR(m.value, -0.0396, 1e-4);
  EXPECT_NEAR(radToDeg(std::acos(m.direction.z())), 122.2, 0.1);
}

// ---- Grace Cathedral (Ramamoorthi & Hanrahan 2001), read from ../shared/data/probes/grace_sh_reference.txt ------

struct GraceTables {
  std::vector<std::array<double, 3>> paper, prefilter;  // 9 rows each, in the file's basis (no CS phase)
  std::array<Eigen::Matrix4d, 3> matrix;                // prefilter.c's M (E = nᵀ M n, n = (x, y, z, 1))
};

std::optional<GraceTables> loadGrace() {
  const std::filesystem::path path = std::filesystem::path(FACELIGHT_SHARED_DIR) / "data/probes/grace_sh_reference.txt";
  std::ifstream in(path);
  if (!in) return std::nullopt;
  GraceTables t;
  std::string line;
  int section = 0, matrixChannel = -1, matrixRow = 0;
  while (std::getline(in, line)) {
    if (line.rfind("(A)", 0) == 0) section = 1;
    if (line.rfind("(B)", 0) == 0) section = 2;
    if (line.rfind("(C)", 0) == 0) section = 3;
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    if (section == 1 && key.size() >= 3 && key[0] == 'L' && t.paper.size() < 9) {
      std::array<double, 3> v{};
      if (ss >> v[0] >> v[1] >> v[2]) t.paper.push_back(v);
    }
    if (section == 3 && key.rfind("L_{", 0) == 0 && t.prefilter.size() < 9) {
      std::array<double, 3> v{};
      if (ss >> v[0] >> v[1] >> v[2]) t.prefilter.push_back(v);
    }
    if (section == 3) {
      if (key == "RED:") matrixChannel = 0, matrixRow = 0;
      if (key == "GREEN:") matrixChannel = 1, matrixRow = 0;
      if (key == "BLUE:") matrixChannel = 2, matrixRow = 0;
      if (matrixChannel >= 0 && (key == "RED:" || key == "GREEN:" || key == "BLUE:" ||
                                 key.find_first_of("0123456789") != std::string::npos)) {
        std::string rest = line.substr(line.find_first_of("-0123456789."));
        for (char& ch : rest) {
          if (ch == '/') ch = ' ';
        }
        std::istringstream rs(rest);
        double v;
        while (rs >> v && matrixRow < 16) {
          t.matrix[static_cast<std::size_t>(matrixChannel)](matrixRow / 4, matrixRow % 4) = v;
          ++matrixRow;
        }
        if (matrixRow == 16) matrixChannel = -1;
      }
    }
  }
  if (t.paper.size() != 9 || t.prefilter.size() != 9) return std::nullopt;
  return t;
}

TEST(ShIrradiance, GraceCathedralPublishedIrradiance) {
  const auto grace = loadGrace();
  if (!grace) GTEST_SKIP() << "grace_sh_reference.txt not found or not parsed under " << FACELIGHT_SHARED_DIR;
  // Reference irradiance for the paper's 2-digit table, polynomial form (numerics.md §1.6, [C]); its constant c3 is
  // 1.1e-6 off the exact value, hence 1e-5.
  const std::map<std::string, std::pair<Vec3, Vec3>> ref = {
      {"+x", {Vec3(1, 0, 0), Vec3(0.533087, 0.329382, 0.397239)}},
      {"-x", {Vec3(-1, 0, 0), Vec3(1.126617, 0.452181, 0.376773)}},
      {"+y", {Vec3(0, 1, 0), Vec3(1.048752, 0.791851, 1.258428)}},
      {"-y", {Vec3(0, -1, 0), Vec3(0.250556, 0.075521, 0.030435)}},
      {"+z", {Vec3(0, 0, 1), Vec3(0.272921, 0.161153, 0.127951)}},
      {"-z", {Vec3(0, 0, -1), Vec3(0.968784, 0.529551, 0.680549)}}};
  for (int k = 0; k < 3; ++k) {
    Coeffs table(9), unconverted(9);
    for (int i = 0; i < 9; ++i) table[i] = unconverted[i] = grace->paper[static_cast<std::size_t>(i)][k];
    toCondonShortley(table);  // the file's basis has no CS phase: convert at the edge
    double worstUnconverted = 0;
    for (const auto& [name, nv] : ref) {
      EXPECT_NEAR(evalIrradiance(table, nv.first), nv.second[k], 1e-5) << name << " channel " << k;
      worstUnconverted = std::max(worstUnconverted, std::abs(evalIrradiance(unconverted, nv.first) - nv.second[k]));
    }
    EXPECT_GT(worstUnconverted, 0.05) << "the sign convention must matter for this table";
  }
}

TEST(ShIrradiance, GraceCathedralPrefilterMatrixForm) {
  const auto grace = loadGrace();
  if (!grace) GTEST_SKIP() << "grace_sh_reference.txt not found or not parsed under " << FACELIGHT_SHARED_DIR;
  // prefilter.c's own quadratic form E(n) = nᵀ M n (R&H eq. 12), printed to 6 decimals: an independent route.
  for (int k = 0; k < 3; ++k) {
    Coeffs c(9);
    for (int i = 0; i < 9; ++i) c[i] = grace->prefilter[static_cast<std::size_t>(i)][k];
    toCondonShortley(c);
    for (const Vec3& n : {Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0.3, 0.5, -0.6).normalized()}) {
      const Eigen::Vector4d h(n.x(), n.y(), n.z(), 1);
      EXPECT_NEAR(evalIrradiance(c, n), h.dot(grace->matrix[static_cast<std::size_t>(k)] * h), 2e-5)
          << "channel " << k << " n=" << n.transpose();
    }
  }
}

// ---- zonal harmonics --------------------------------------------------------------------------------------------

TEST(ShZonal, CapMatchesQuadratureAndTinySunValues) {
  // The sun (α = 0.26667°): z0, z1, z2 per unit radiance (numerics.md §1.5).
  const auto sun = capZonal(degToRad(0.26667), 2);
  EXPECT_NEAR(sun[0] / 1.919761e-5, 1.0, 1e-6);
  EXPECT_NEAR(sun[1] / 3.325106e-5, 1.0, 1e-6);
  EXPECT_NEAR(sun[2] / 4.292647e-5, 1.0, 1e-6);
  // A wide cap against Gauss–Legendre on [cos α, 1] (the integrand is a polynomial: exact).
  const double alpha = 0.9;
  const auto z = capZonal(alpha, 12);
  std::vector<double> x, w;
  gaussLegendreNodes(16, x, w);
  const double a = std::cos(alpha);
  for (int l = 0; l <= 12; ++l) {
    double integral = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double t = a + (1 - a) * 0.5 * (x[i] + 1);
      const double pl = testing::legendre(l, t);
      integral += (1 - a) * 0.5 * w[i] * pl;
    }
    EXPECT_NEAR(z[static_cast<std::size_t>(l)], 2 * kPi * std::sqrt((2 * l + 1) / (4 * kPi)) * integral, 1e-14);
  }
}

// ---- windowing: a bright sun must not make negative light -------------------------------------------------------

// A sky of radiance 1 plus a sun cap 1e6 times brighter (sun irradiance ≈ 5× the sky's, as on a clear day), at zenith
// 40°.
Coeffs sunAndSky(int band) {
  Coeffs c(static_cast<std::size_t>(shCount(band)), 0.0);
  c[0] = 2 * std::sqrt(kPi);
  const auto zh = capZonal(degToRad(0.26667), band);
  Coeffs sun(c.size());
  rotateZonal(zh, Vec3(std::sin(0.7), 0, std::cos(0.7)), sun);
  for (std::size_t i = 0; i < c.size(); ++i) c[i] += 1e6 * sun[i];
  return c;
}

// Minimum on a dense lat-long grid (independent of the minimiser under test).
double gridMinimum(const Coeffs& c) {
  double m = 1e300;
  for (int y = 0; y < 80; ++y) {
    for (int x = 0; x < 160; ++x) m = std::min(m, evalSum(c, latLongDirection(x, y, 160, 80)));
  }
  return m;
}

TEST(ShWindow, WeightsOfEachFamily) {
  const auto h = windowWeights(Window::Hanning, 4, 4.0);
  EXPECT_DOUBLE_EQ(h[0], 1.0);
  EXPECT_NEAR(h[2], 0.5, 1e-15);
  EXPECT_NEAR(h[4], 0.0, 1e-15);
  EXPECT_NEAR(windowWeights(Window::Lanczos, 2, 3.0)[1], std::sin(kPi / 3) / (kPi / 3), 1e-15);
  EXPECT_NEAR(windowWeights(Window::Sinc4, 2, 3.0)[1], std::pow(std::sin(kPi / 3) / (kPi / 3), 4), 1e-15);
  EXPECT_NEAR(windowWeights(Window::Gaussian, 2, 2.0)[2], std::exp(-1.5), 1e-15);
  for (double v : windowWeights(Window::None, 5, 1.0)) EXPECT_EQ(v, 1.0);
  EXPECT_THROW((void)windowWeights(Window::Hanning, 3, 0.0), std::invalid_argument);
}

TEST(ShWindow, MinimumFinderFindsKnownMinimum) {
  Coeffs c(4, 0.0);
  c[2] = 1.0;  // Y_10 = sqrt(3/4π) z: minimum −sqrt(3/4π) at −z
  const SphereMinimum m = minimumOnSphere(c);
  EXPECT_NEAR(m.value, -std::sqrt(3 / (4 * kPi)), 1e-12);
  EXPECT_NEAR(m.direction.z(), -1.0, 1e-6);
}

TEST(ShWindow, BrightSunReconstructionBecomesNonNegative) {
  for (int band : {2, 4, 8}) {
    const Coeffs raw = sunAndSky(band);
    ASSERT_LT(gridMinimum(raw), -1.0) << "the raw sun must ring negative, or this test cannot fail";
    for (Window win : {Window::Hanning, Window::Lanczos, Window::Sinc4, Window::Gaussian}) {
      for (bool irradiance : {false, true}) {
        auto w = nonNegativeWindowWidth(raw, win, irradiance);
        ASSERT_TRUE(w.ok()) << w.error().message;
        Coeffs c = raw;
        applyBandWeights(c, windowWeights(win, band, *w));
        if (irradiance) convolveIrradiance(c);
        const double dc = c[0] * 0.5 / std::sqrt(kPi);
        EXPECT_GE(gridMinimum(c), -1e-9 * dc) << "band " << band << " window " << int(win) << " irr " << irradiance;
        // The window must still carry direction: the band-1 energy is not thrown away.
        EXPECT_GT(std::abs(c[2]), 1e-3 * std::abs(c[0])) << "band " << band << " window " << int(win);
      }
    }
  }
}

TEST(ShWindow, RejectsWhatNoWindowCanFix) {
  Coeffs neg(9, 0.0);
  neg[0] = -1;
  EXPECT_FALSE(nonNegativeWindowWidth(neg, Window::Hanning, false).ok());
  Coeffs nan(9, 0.0);
  nan[3] = std::nan("");
  EXPECT_FALSE(nonNegativeWindowWidth(nan, Window::Hanning, false).ok());
  EXPECT_FALSE(nonNegativeWindowWidth(Coeffs(9, 1.0), Window::None, false).ok());
  // Already non-negative: the widest width is returned (no blur needed beyond it).
  Coeffs flat(9, 0.0);
  flat[0] = 1;
  auto w = nonNegativeWindowWidth(flat, Window::Lanczos, false);
  ASSERT_TRUE(w.ok());
  EXPECT_DOUBLE_EQ(*w, 12.0);
}

}  // namespace
}  // namespace facelight::sh
