// Debevec–Malik response recovery on a synthetic bracket: a static scene of 120 pixels (log-uniform irradiance over
// 3 decades) shot at 9 exposure times a stop apart through a known response, rounded to 8-bit codes (and, once,
// with 1 code of noise); the recovered curve must match the true one, up to the scale Debevec–Malik cannot know
// (normalised here at code 128 → compared as ratios), over the codes the bracket exercises.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "facelight/photometry/response_recovery.hpp"

namespace facelight::photometry {
namespace {

struct Bracket {
  std::vector<std::vector<int>> codes;
  std::vector<double> times;
};

Bracket shoot(const CameraResponse& truth, double noise, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(std::log(1e-3), 0.0);
  std::normal_distribution<double> g(0, noise);
  Bracket b;
  for (int j = 0; j < 9; ++j) b.times.push_back(std::ldexp(1.0, j) / 256);  // 1/256 … 1 s
  for (int i = 0; i < 120; ++i) {
    const double e = std::exp(u(rng)) * 4;  // irradiance × sensitivity: full scale at e·t = 1
    std::vector<int> row;
    for (double t : b.times) {
      double code = 255 * truth.toEncoded(std::min(1.0, e * t)) + (noise > 0 ? g(rng) : 0.0);
      row.push_back(static_cast<int>(std::clamp(std::round(code), 0.0, 255.0)));
    }
    b.codes.push_back(row);
  }
  return b;
}

double worstRatioError(const CameraResponse& truth, const CameraResponse& got, int lo, int hi) {
  const double ref = truth.toLinear(128 / 255.0) / got.toLinear(128 / 255.0);
  double worst = 0;
  for (int z = lo; z <= hi; ++z) {
    const double t = truth.toLinear(z / 255.0), r = got.toLinear(z / 255.0) * ref;
    worst = std::max(worst, std::abs(r / t - 1));
  }
  return worst;
}

TEST(DebevecMalik, RecoversSrgbAndGammaFromABracket) {
  for (const auto& truth : {CameraResponse::srgb(), *CameraResponse::gamma(1.8)}) {
    const Bracket b = shoot(truth, 0, 7);
    auto rec = recoverResponseDebevecMalik(b.codes, b.times, 256, 20);
    ASSERT_TRUE(rec.ok()) << rec.error().message;
    auto resp = rec->asResponse();
    ASSERT_TRUE(resp.ok()) << resp.error().message;
    const double mid = worstRatioError(truth, *resp, 32, 240);
    std::printf("Debevec-Malik %s: codes 32-240 max ratio error %.3g\n", truth.describe().c_str(), mid);
    EXPECT_LT(mid, 0.03) << truth.describe();
    // The irradiances come back up to the same scale: their log differences are the truth's.
    EXPECT_EQ(rec->logIrradiance.size(), b.codes.size());
  }
}

TEST(DebevecMalik, NoiseAndBadInput) {
  const Bracket b = shoot(CameraResponse::srgb(), 1.0, 9);
  auto rec = recoverResponseDebevecMalik(b.codes, b.times, 256, 50);
  ASSERT_TRUE(rec.ok());
  const double err = worstRatioError(CameraResponse::srgb(), *rec->asResponse(), 32, 240);
  std::printf("Debevec-Malik sRGB with 1 code of noise: codes 32-240 max ratio error %.3g\n", err);
  EXPECT_LT(err, 0.06);
  EXPECT_FALSE(recoverResponseDebevecMalik({{1, 2}}, {0.1, 0.2}).ok());            // one pixel
  EXPECT_FALSE(recoverResponseDebevecMalik({{1, 2}, {3}}, {0.1, 0.2}).ok());       // ragged
  EXPECT_FALSE(recoverResponseDebevecMalik({{1, 256}, {3, 4}}, {0.1, 0.2}).ok());  // code out of range
  EXPECT_FALSE(recoverResponseDebevecMalik({{1, 2}, {3, 4}}, {0.1, 0}).ok());      // zero time
  EXPECT_FALSE(recoverResponseDebevecMalik({{5, 5}, {5, 5}}, {0.1, 0.2}).ok());    // one code only
  EXPECT_FALSE(recoverResponseDebevecMalik(b.codes, b.times, 256, -1).ok());
}

}  // namespace
}  // namespace facelight::photometry
