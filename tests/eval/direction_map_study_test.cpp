// The nested direction map's schedule and its per-image mapping (firmware/eval/direction_map_study.cpp).
#include "direction_map_study.hpp"

#include <gtest/gtest.h>

#include <set>

namespace facelight::eval {
namespace {

// Every pair of n subjects shares a fold in exactly one round; folds are pairs (n odd: one subject alone each round),
// numbered 0 … K−1 without gaps.
void checkSchedule(std::size_t n) {
  const std::size_t rounds = roundRobinRounds(n);
  EXPECT_EQ(rounds, n % 2 == 0 ? n - 1 : n);
  std::map<std::pair<std::size_t, std::size_t>, int> together;
  for (std::size_t r = 0; r < rounds; ++r) {
    const std::vector<std::size_t> f = roundRobinFolds(n, r);
    ASSERT_EQ(f.size(), n);
    const std::size_t k = *std::max_element(f.begin(), f.end()) + 1;
    EXPECT_EQ(k, (n + 1) / 2) << "n " << n << " round " << r;
    std::size_t alone = 0;
    for (std::size_t fold = 0; fold < k; ++fold) {
      const auto c = std::count(f.begin(), f.end(), fold);
      EXPECT_TRUE(c == 1 || c == 2) << "fold " << fold << " holds " << c;
      alone += c == 1 ? 1 : 0;
    }
    EXPECT_EQ(alone, n % 2);
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        if (f[a] == f[b]) ++together[{a, b}];
  }
  EXPECT_EQ(together.size(), n * (n - 1) / 2) << "n " << n;
  for (const auto& [p, c] : together) EXPECT_EQ(c, 1) << p.first << "," << p.second;
}

TEST(DirectionMapStudy, TheRoundRobinPairsEverySubjectWithEveryOtherOnce) {
  for (std::size_t n : {2, 3, 5, 6, 18, 19}) checkSchedule(n);
  EXPECT_EQ(roundRobinRounds(1), 0u);
}

ImageResult imageRead(const Vec3& truth, const Vec3& estimate, const Quat& pose) {
  ImageResult r;
  r.truth = truth;
  r.estimate = estimate;
  r.readPose = pose;
  r.error_deg = radToDeg(angleBetween(estimate, truth));
  r.ms = 1;
  return r;
}

TEST(DirectionMapStudy, TheMapIsLearntAndAppliedInTheHeadFrameEachImageWasReadWith) {
  // The estimates are the truths turned by 4° about y in the head frame; the heads are pitched differently.
  const Mat3 bend = Eigen::AngleAxisd(degToRad(4), Vec3::UnitY()).toRotationMatrix();
  std::vector<ImageResult> imgs;
  for (int i = 0; i < 400; ++i) {
    const double az = -120 + 240.0 * (i % 40) / 39, el = -30 + 110.0 * (i / 40) / 9;
    const Quat pose(Eigen::AngleAxisd(degToRad(-10 + (i % 7) * 3), Vec3::UnitX()));
    const Vec3 head = cameraFromAzimuthElevation(degToRad(az), degToRad(el));
    imgs.push_back(imageRead(pose * head, pose * (bend * head), pose));
  }
  imgs[3].failed = true;  // a failure teaches nothing and stays a failure
  imgs[3].estimate = Vec3(1, 0, 0);
  std::vector<const ImageResult*> learn;
  for (const auto& r : imgs) learn.push_back(&r);
  light::DirectionMapSettings s;
  s.ridge = 1;
  auto map = learnDirectionMap(learn, s);
  ASSERT_TRUE(map) << map.error().message;
  double before = 0, after = 0;
  for (const auto& r : imgs) {
    if (r.failed) continue;
    const ImageResult m = mapImage(r, *map);
    before += r.error_deg;
    after += m.error_deg;
    EXPECT_NEAR(m.error_deg, radToDeg(angleBetween(m.estimate, m.truth)), 1e-9);
    EXPECT_TRUE(m.stageMs.count("map"));
    EXPECT_GE(m.ms, r.ms);
  }
  EXPECT_LT(after, 0.2 * before);
  const ImageResult f = mapImage(imgs[3], *map);
  EXPECT_TRUE(f.failed);
  EXPECT_EQ(f.estimate, imgs[3].estimate);
}

}  // namespace
}  // namespace facelight::eval
