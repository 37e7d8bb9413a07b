// Projection tests: exact quadrature reproduces band-limited functions (and aliases when too coarse, so the test
// can fail), seeded MC is reproducible and within its measured envelope, lat-long weights are exact, and the
// HDR probes round-trip and give the brute-force irradiance.
#include "facelight/render/sh_projection.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "facelight/render/sh.hpp"
#include "facelight/render/sh_filter.hpp"
#include "sh_test_util.hpp"

namespace facelight::sh {
namespace {

using testing::randomCoeffs;

double maxDiff(const Coeffs& a, const Coeffs& b) {
  double e = 0;
  for (std::size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(a[i] - b[i]));
  return e;
}

TEST(ShProjection, GaussLegendreNodesAreExact) {
  std::vector<double> x, w;
  gaussLegendreNodes(5, x, w);
  double sw = 0, s8 = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sw += w[i];
    s8 += w[i] * std::pow(x[i], 8);
  }
  EXPECT_NEAR(sw, 2.0, 1e-15);
  EXPECT_NEAR(s8, 2.0 / 9.0, 1e-15);  // degree 8 <= 2n − 1 = 9
  EXPECT_THROW(gaussLegendreNodes(0, x, w), std::invalid_argument);
}

TEST(ShProjection, ExactRuleReproducesBandLimitedFunctions) {
  for (int band : {0, 1, 2, 6, 12}) {
    const Coeffs f = randomCoeffs(band, 3 + band);
    const Coeffs p = project(
        exactRule(band), [&](const Vec3& d) { return evalSum(f, d); }, band);
    EXPECT_LT(maxDiff(p, f), 1e-13) << "band " << band;
  }
  // numerics.md §1.3: at L = 2, 3 × 4 samples alias (error 0.77 for that function); ours must alias visibly too.
  const Coeffs f = randomCoeffs(2, 5);
  const Coeffs aliased = project(
      gaussLegendreRule(3, 4), [&](const Vec3& d) { return evalSum(f, d); }, 2);
  EXPECT_GT(maxDiff(aliased, f), 0.05);
}

TEST(ShProjection, OrthonormalityByExactQuadrature) {
  const int band = 10;
  const QuadratureRule rule = exactRule(band);
  const auto n = static_cast<std::size_t>(shCount(band));
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  std::vector<double> y(n);
  double wsum = 0;
  for (std::size_t k = 0; k < rule.directions.size(); ++k) {
    evalBasis(rule.directions[k], band, y);
    const Eigen::Map<Eigen::VectorXd> v(y.data(), static_cast<Eigen::Index>(n));
    gram += rule.weights[k] * v * v.transpose();
    wsum += rule.weights[k];
  }
  EXPECT_NEAR(wsum, 4 * kPi, 1e-13);
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(ShProjection, SeededMonteCarloIsReproducibleAndWithinEnvelope) {
  // google's ProjectFunction case (numerics.md §1.3): 4900 stratified samples, measured max error 0.0113 over
  // 200 trials; google's tolerance 0.05.
  const Coeffs f = {-1.028, 0.779, -0.275, 0.601, -0.256, 1.891, -1.658, -0.370, -0.772};
  auto fn = [&](const Vec3& d) { return evalSum(f, d); };
  const Coeffs a = projectMonteCarlo(fn, 2, 5000, 1234), b = projectMonteCarlo(fn, 2, 5000, 1234);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, projectMonteCarlo(fn, 2, 5000, 1235));
  for (std::uint64_t seed = 1; seed <= 20; ++seed) EXPECT_LT(maxDiff(projectMonteCarlo(fn, 2, 5000, seed), f), 0.02);
  // Unstratified-sized sample (N = 1) still returns finite numbers of the right size.
  const Coeffs one = projectMonteCarlo(fn, 2, 0, 1);
  EXPECT_EQ(one.size(), 9u);
  for (double v : one) EXPECT_TRUE(std::isfinite(v));
}

TEST(ShProjection, LatLongWeightsAreExactSolidAngles) {
  for (auto [w, h] : {std::pair{1, 1}, std::pair{2, 1}, std::pair{1, 2}, std::pair{64, 32}}) {
    std::vector<float> map(static_cast<std::size_t>(3 * w * h), 2.0f);
    auto p = projectLatLong(map, w, h, 3 * w, 2);
    ASSERT_TRUE(p.ok()) << p.error().message;
    // Constant radiance L: L00 = 2√π L exactly, whatever the resolution (numerics.md §1.6).
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(p->coeffs.channel[k][0], 2 * std::sqrt(kPi) * 2.0, 1e-12) << w << "x" << h;
  }
}

TEST(ShProjection, LatLongHandlesBadTexelsAndBadSizes) {
  const int w = 16, h = 8;
  std::vector<float> map(static_cast<std::size_t>(3 * w * h), 1.0f);
  map[5] = NAN;
  map[40] = INFINITY;
  map[41] = -1.0f;
  auto p = projectLatLong(map, w, h, 3 * w, 2);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->nonFiniteTexels, 2);
  EXPECT_EQ(p->negativeTexels, 1);
  for (const auto& ch : p->coeffs.channel) {
    for (double v : ch) EXPECT_TRUE(std::isfinite(v));
  }
  EXPECT_FALSE(projectLatLong(map, 0, h, 3 * w, 2).ok());
  EXPECT_FALSE(projectLatLong(map, w, h, 3 * w - 1, 2).ok());
  EXPECT_FALSE(projectLatLong(std::span<const float>(map).first(10), w, h, 3 * w, 2).ok());
}

// ---- the HDR probes (../shared/data/probes, 256x128 lat-long Radiance RGBE) -------------------------------------

cv::Mat loadProbe(const std::string& name) {
  const std::filesystem::path path = std::filesystem::path(FACELIGHT_SHARED_DIR) / "data/probes" / name;
  if (!std::filesystem::exists(path)) return {};
  cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (bgr.empty() || bgr.type() != CV_32FC3) return {};
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

TEST(ShProjection, ProbeRoundTripAndIrradianceAgainstBruteForce) {
  for (const char* name : {"grace.hdr", "uffizi.hdr", "pisa.hdr"}) {
    const cv::Mat img = loadProbe(name);
    if (img.empty()) GTEST_SKIP() << "probe " << name << " not found under " << FACELIGHT_SHARED_DIR;
    ASSERT_TRUE(img.isContinuous());
    const int w = img.cols, h = img.rows;
    std::span<const float> pix(img.ptr<float>(), static_cast<std::size_t>(3 * w * h));
    auto proj = projectLatLong(pix, w, h, 3 * w, 8);
    ASSERT_TRUE(proj.ok()) << proj.error().message;
    EXPECT_EQ(proj->nonFiniteTexels, 0);
    // Round trip: render the band-8 reconstruction into a map of the same size and project again.
    std::vector<float> rec(pix.size());
    std::vector<double> basis(81);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        evalBasis(latLongDirection(x, y, w, h), 8, basis);
        for (std::size_t k = 0; k < 3; ++k) {
          double v = 0;
          for (std::size_t i = 0; i < basis.size(); ++i) v += proj->coeffs.channel[k][i] * basis[i];
          rec[static_cast<std::size_t>(3 * (y * w + x)) + k] = static_cast<float>(v);
        }
      }
    }
    auto again = projectLatLong(rec, w, h, 3 * w, 8);
    ASSERT_TRUE(again.ok());
    for (int k = 0; k < 3; ++k) {
      const double dc = proj->coeffs.channel[k][0];
      EXPECT_LT(maxDiff(again->coeffs.channel[k], proj->coeffs.channel[k]), 2e-3 * dc) << name;
    }
    // Irradiance: band-8 SH convolution vs the brute-force sum Σ L(ω) max(n·ω, 0) dΩ over every texel. The band-8
    // truncation of the clamped cosine leaves an error of ~1% of the brightest irradiance (Â_10/Â_0 ≈ 0.5%).
    CoeffsRgb e = proj->coeffs;
    convolveIrradiance(e);
    const std::vector<Vec3> normals = {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 0, 0), Vec3(0, -1, 0),
                                       Vec3(0.5, 0.5, 0.7).normalized()};
    std::vector<Vec3> brute(normals.size(), Vec3::Zero());
    Vec3 brightest = Vec3::Zero();
    for (std::size_t i = 0; i < normals.size(); ++i) {
      for (int y = 0; y < h; ++y) {
        const double dOmega = (2 * kPi / w) * (std::cos(kPi * y / h) - std::cos(kPi * (y + 1) / h));
        for (int x = 0; x < w; ++x) {
          const double c = std::max(0.0, normals[i].dot(latLongDirection(x, y, w, h)));
          const float* p = img.ptr<float>(y, x);
          brute[i] += c * dOmega * Vec3(p[0], p[1], p[2]);
        }
      }
      brightest = brightest.cwiseMax(brute[i]);
    }
    for (std::size_t i = 0; i < normals.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(evalSum(e.channel[k], normals[i]), brute[i][k], 0.01 * brightest[k])
            << name << " n=" << normals[i].transpose();
      }
    }
  }
}

}  // namespace
}  // namespace facelight::sh
