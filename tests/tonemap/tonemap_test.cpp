// Reinhard 2002 CPU operator: reference numbers (numerics.md §4, computed from the paper's equations) and the
// stiff frames (black, NaN, Inf, negative, 1e6:1).
#include "facelight/render/tonemap.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace facelight::tonemap {
namespace {

HdrImageView view(const std::vector<float>& px, int w, int h) {
  return {px.data(), w, h, 3 * static_cast<std::size_t>(w)};
}

std::vector<float> grayRow(std::initializer_list<float> lums) {
  std::vector<float> px;
  for (float l : lums) px.insert(px.end(), {l, l, l});  // Rec.709 weights sum to 1: luminance = l
  return px;
}

TEST(Reinhard, ReferenceNumbers) {
  const auto px = grayRow({0.01f, 0.1f, 1.0f, 10.0f, 100.0f});
  auto st = measure(view(px, 5, 1), 1e-4);
  ASSERT_TRUE(st.ok());
  EXPECT_NEAR(st->logAverage, 1.00221461, 1e-7);
  ReinhardParams p;  // a = 0.18, δ = 1e-4, auto white
  auto u = uniformsFor(*st, p);
  ASSERT_TRUE(u.ok());
  EXPECT_NEAR(1 / std::sqrt(u->invWhite2), 17.9602, 1e-3);
  std::vector<float> out(px.size());
  ASSERT_TRUE(apply(view(px, 5, 1), *u, out).ok());
  const double eq4[5] = {0.001793, 0.017644, 0.152341, 0.645926, 1.000000};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(out[3 * i + 1], eq4[i], 2e-6) << i;
  // White point ∞: eq. 3.
  p.whitePoint = INFINITY;
  u = uniformsFor(*st, p);
  ASSERT_TRUE(u.ok());
  EXPECT_EQ(u->invWhite2, 0.0f);
  ASSERT_TRUE(apply(view(px, 5, 1), *u, out).ok());
  const double eq3[5] = {0.001793, 0.017643, 0.152257, 0.642349, 0.947258};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(out[3 * i], eq3[i], 2e-6) << i;
}

TEST(Reinhard, KeepsHueByLuminanceRatio) {
  const std::vector<float> px = {0.2f, 0.5f, 0.1f, 4.0f, 1.0f, 0.5f};
  std::vector<float> out(px.size());
  auto st = toneMap(view(px, 2, 1), ReinhardParams{}, out);
  ASSERT_TRUE(st.ok());
  EXPECT_NEAR(out[0] / out[1], 0.2 / 0.5, 1e-6);
  EXPECT_NEAR(out[1] / out[2], 0.5 / 0.1, 1e-5);
}

TEST(Reinhard, BlackFrameIsBlackNotNaN) {
  const std::vector<float> px(3 * 64, 0.0f);
  std::vector<float> out(px.size(), -1.0f);
  auto st = toneMap(view(px, 8, 8), ReinhardParams{}, out);
  ASSERT_TRUE(st.ok()) << st.error().message;
  EXPECT_NEAR(st->logAverage, 1e-4, 1e-18);  // exp(log δ) = δ up to rounding
  for (float v : out) EXPECT_EQ(v, 0.0f);
}

TEST(Reinhard, NanInfAndNegativePixelsAreDefined) {
  auto clean = grayRow({0.5f, 2.0f, 0.1f, 1.0f});
  auto dirty = clean;
  dirty.insert(dirty.end(), {NAN, 1.0f, 1.0f, INFINITY, 1.0f, 1.0f, -3.0f, -1.0f, 0.5f, -INFINITY, 0.0f, 0.0f});
  std::vector<float> outClean(clean.size()), outDirty(dirty.size());
  auto sc = toneMap(view(clean, 4, 1), ReinhardParams{}, outClean);
  auto sd = toneMap(view(dirty, 8, 1), ReinhardParams{}, outDirty);
  ASSERT_TRUE(sc.ok() && sd.ok());
  EXPECT_EQ(sd->nanPixels, 1u);
  EXPECT_EQ(sd->infPixels, 1u);
  EXPECT_EQ(sd->negativePixels, 2u);
  for (float v : outDirty) EXPECT_TRUE(std::isfinite(v));
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(outDirty[12 + k], 0.0f) << "NaN → black";
    EXPECT_EQ(outDirty[15 + k], 1.0f) << "+Inf → white";
  }
  // The negative pixel is (0, 0, 0.5) after clamping: it lowers the log-average a little, nothing more.
  EXPECT_GT(outDirty[20], 0.0f);
  EXPECT_EQ(outDirty[18], 0.0f);
  // -Inf clamps to 0: black, and finite.
  EXPECT_EQ(outDirty[21], 0.0f);
  EXPECT_LT(std::abs(sd->logAverage - sc->logAverage), sc->logAverage) << "NaN/Inf must not poison the average";
}

TEST(Reinhard, MillionToOneFrame) {
  // Half the pixels at 1e-3, half at 1e3: L̄w = exp(mean log) = sqrt((δ + 1e-3)(δ + 1e3)).
  std::vector<float> px;
  for (int i = 0; i < 1000; ++i) {
    const float l = i % 2 ? 1e3f : 1e-3f;
    px.insert(px.end(), {l, l, l});
  }
  std::vector<float> out(px.size());
  auto st = toneMap(view(px, 100, 10), ReinhardParams{}, out);
  ASSERT_TRUE(st.ok());
  const double lo = 1e-3f, hi = 1e3f;  // the float values actually stored
  EXPECT_NEAR(st->logAverage / std::sqrt((1e-4 + lo) * (1e-4 + hi)), 1.0, 1e-12);
  EXPECT_GT(out[0], 0.0f);
  EXPECT_LT(out[0], 0.01f);
  EXPECT_NEAR(out[3], 1.0f, 1e-6f) << "the brightest pixel is the white point";
}

TEST(Reinhard, StrideMeasuresEveryKthPixelOfEveryKthRow) {
  // 5x5 frame: the pixels with x and y both even are 2, the rest 50. Stride 2 samples exactly the 9 even ones.
  std::vector<float> px;
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 5; ++x) {
      const float l = (x % 2 == 0 && y % 2 == 0) ? 2.0f : 50.0f;
      px.insert(px.end(), {l, l, l});
    }
  auto full = measure(view(px, 5, 5), 1e-4);
  auto one = measure(view(px, 5, 5), 1e-4, 1);
  auto two = measure(view(px, 5, 5), 1e-4, 2);
  auto huge = measure(view(px, 5, 5), 1e-4, 1 << 30);
  ASSERT_TRUE(full.ok() && one.ok() && two.ok() && huge.ok());
  EXPECT_EQ(one->logAverage, full->logAverage) << "stride 1 is the full frame, bit for bit";
  EXPECT_EQ(one->finitePixels, 25u);
  EXPECT_EQ(two->finitePixels, 9u);
  EXPECT_NEAR(two->logAverage, 2.0 + 1e-4, 1e-12);
  EXPECT_NEAR(two->maxLuminance, 2.0, 1e-12) << "the 50s are never sampled";
  EXPECT_EQ(huge->finitePixels, 1u) << "a stride beyond the frame samples pixel (0, 0) alone";
  EXPECT_FALSE(measure(view(px, 5, 5), 1e-4, 0).ok());
  EXPECT_FALSE(measure(view(px, 5, 5), 1e-4, -2).ok());
}

TEST(Reinhard, RejectsBadInput) {
  const auto px = grayRow({1.0f});
  std::vector<float> out(3);
  EXPECT_FALSE(measure(HdrImageView{nullptr, 1, 1, 3}).ok());
  EXPECT_FALSE(measure(HdrImageView{px.data(), 1, 1, 2}).ok());
  EXPECT_FALSE(measure(view(px, 1, 1), 0.0).ok());
  ReinhardParams p;
  p.key = 0;
  EXPECT_FALSE(toneMap(view(px, 1, 1), p, out).ok());
  std::vector<float> small(2);
  EXPECT_FALSE(toneMap(view(px, 1, 1), ReinhardParams{}, small).ok());
}

}  // namespace
}  // namespace facelight::tonemap
