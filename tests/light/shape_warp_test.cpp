#include "facelight/light/shape_warp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "facelight/light/estimator.hpp"
#include "synthetic_face.hpp"

namespace facelight::light {
namespace {

std::vector<Vec2> randomPoints(int n, std::uint32_t seed, double size = 100) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, size);
  std::vector<Vec2> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng));
  return p;
}

TEST(ThinPlateSpline, InterpolatesItsPointsWithoutSmoothing) {
  const auto from = randomPoints(20, 1), to = randomPoints(20, 2);
  const auto f = ThinPlateSpline::fit(from, to, 0.0);
  ASSERT_TRUE(f) << f.error().message;
  for (std::size_t i = 0; i < from.size(); ++i) EXPECT_LT(((*f)(from[i]) - to[i]).norm(), 1e-6) << i;
}

TEST(ThinPlateSpline, ReproducesAnAffineMapEverywhere) {
  // An affine map has zero bending energy: the spline is that map exactly, whatever λ, between the points too.
  Eigen::Matrix2d A;
  A << 1.1, 0.2, -0.15, 0.9;
  const Vec2 t(3, -7);
  const auto from = randomPoints(15, 3);
  std::vector<Vec2> to;
  for (const Vec2& p : from) to.push_back(A * p + t);
  for (const double lambda : {0.0, 1e3, 1e8}) {
    const auto f = ThinPlateSpline::fit(from, to, lambda);
    ASSERT_TRUE(f) << f.error().message;
    for (const Vec2& q : randomPoints(50, 4, 120)) EXPECT_LT(((*f)(q) - (A * q + t)).norm(), 1e-6) << lambda;
  }
}

TEST(ThinPlateSpline, HeavySmoothingTendsToTheLeastSquaresAffineMap) {
  const auto from = randomPoints(30, 5);
  std::vector<Vec2> to = from;
  std::mt19937 rng(6);
  std::normal_distribution<double> noise(0, 2);
  for (Vec2& p : to) p += Vec2(noise(rng), noise(rng));
  // The least-squares affine map from → to.
  Eigen::MatrixXd P(30, 3), Q(30, 2);
  for (int i = 0; i < 30; ++i) {
    P.row(i) << 1, from[i].x(), from[i].y();
    Q.row(i) << to[i].x(), to[i].y();
  }
  const Eigen::MatrixXd X = P.colPivHouseholderQr().solve(Q);
  const auto f = ThinPlateSpline::fit(from, to, 1e12);
  ASSERT_TRUE(f);
  for (const Vec2& q : randomPoints(20, 7)) {
    const Vec2 affine(X(0, 0) + X(1, 0) * q.x() + X(2, 0) * q.y(), X(0, 1) + X(1, 1) * q.x() + X(2, 1) * q.y());
    EXPECT_LT(((*f)(q)-affine).norm(), 1e-3);
  }
  // ... while λ = 0 passes through the noisy points.
  const auto g = ThinPlateSpline::fit(from, to, 0);
  ASSERT_TRUE(g);
  EXPECT_LT(((*g)(from[0]) - to[0]).norm(), 1e-6);
}

TEST(ThinPlateSpline, BadInputIsAClearError) {
  const auto p = randomPoints(5, 8);
  EXPECT_FALSE(ThinPlateSpline::fit(p, randomPoints(4, 9), 0));       // counts differ
  EXPECT_FALSE(ThinPlateSpline::fit({p[0], p[1]}, {p[0], p[1]}, 0));  // fewer than 3
  EXPECT_FALSE(ThinPlateSpline::fit(p, p, -1));                       // negative λ
  EXPECT_FALSE(ThinPlateSpline::fit(p, p, std::nan("")));             // NaN λ
  std::vector<Vec2> line{{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  const auto collinear = ThinPlateSpline::fit(line, line, 0);
  ASSERT_FALSE(collinear);
  EXPECT_NE(collinear.error().message.find("collinear"), std::string::npos);
  std::vector<Vec2> bad = p;
  bad[2].x() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(ThinPlateSpline::fit(bad, p, 0));
  std::vector<Vec2> dup = p;
  dup[3] = dup[1];
  std::vector<Vec2> dupTo = p;  // two different targets for one source point: no interpolant
  EXPECT_FALSE(ThinPlateSpline::fit(dup, dupTo, 0));
  EXPECT_TRUE(ThinPlateSpline::fit(dup, dupTo, 10.0));  // smoothing makes it well posed
  // The default spline is the identity.
  EXPECT_EQ(ThinPlateSpline()(Vec2(3, 4)), Vec2(3, 4));
}

SubjectSurface gridSurface(int w, int h) {
  SubjectSurface s;
  s.width = w;
  s.height = h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      s.normal.push_back(Vec3(0.01 * x, 0.01 * y, -1).normalized().cast<float>());
      s.albedo.push_back(static_cast<float>(x + 100 * y));  // encodes where a sample came from
      s.valid.push_back(1);
      s.rmsResidual.push_back(0.f);
    }
  return s;
}

TEST(WarpSurface, ATranslationMovesTheSurfaceAndInvalidatesWhatLeavesTheGrid) {
  const SubjectSurface in = gridSurface(20, 16);
  const std::vector<Vec2> from{{2, 2}, {15, 3}, {4, 12}, {16, 13}};
  std::vector<Vec2> to;
  for (const Vec2& p : from) to.push_back(p + Vec2(2.5, -1));
  const auto f = ThinPlateSpline::fit(from, to, 0);
  ASSERT_TRUE(f);
  const SubjectSurface out = warpSurface(in, *f);
  ASSERT_EQ(out.normal.size(), in.normal.size());
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 20; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 20 + x;
      const double sx = x + 2.5, sy = y - 1;  // out(p) = in(f(p))
      const bool inside = sx <= 19 && sy >= 0;
      ASSERT_EQ(out.valid[i] != 0, inside) << x << "," << y;
      if (!inside) continue;
      EXPECT_NEAR(out.albedo[i], sx + 100 * sy, 1e-3);
      EXPECT_NEAR(out.normal[i].norm(), 1.f, 1e-5f);
    }
}

TEST(WarpSurface, AnInvalidNeighbourInvalidatesTheSample) {
  SubjectSurface in = gridSurface(10, 10);
  in.valid[5 * 10 + 5] = 0;
  const auto f = ThinPlateSpline::fit({{0, 0}, {9, 0}, {0, 9}}, {{0.5, 0}, {9.5, 0}, {0.5, 9}}, 0);
  ASSERT_TRUE(f);
  const SubjectSurface out = warpSurface(in, *f);
  EXPECT_FALSE(out.valid[5 * 10 + 4]);  // reads 4.5: the invalid (5, 5) is a neighbour
  EXPECT_FALSE(out.valid[5 * 10 + 5]);  // reads 5.5
  EXPECT_TRUE(out.valid[5 * 10 + 3]);
}

std::vector<Vec2> faceLandmarks(const Vec2& shift) {
  std::vector<Vec2> p;
  for (int k = 0; k < 68; ++k)
    p.emplace_back(20 + 40 * std::cos(0.37 * k) + shift.x(), 24 + 30 * std::sin(0.53 * k) + shift.y());
  return p;
}

TEST(RegisterSubjects, BringsTheSubjectsOntoTheirMeanLandmarks) {
  // Two subjects whose faces are the same surface shifted by ±2 px: registered, they coincide.
  const SubjectSurface base = gridSurface(60, 60);
  const auto shiftBy = [&](double dx) {
    const auto f = ThinPlateSpline::fit(faceLandmarks({0, 0}), faceLandmarks({-dx, 0}), 0);
    return warpSurface(base, *f);  // the feature at p moves to p + dx
  };
  std::vector<SubjectSurface> subjects{shiftBy(2), shiftBy(-2)};
  const auto mean = registerSubjects(subjects, {faceLandmarks({2, 0}), faceLandmarks({-2, 0})}, 0);
  ASSERT_TRUE(mean) << mean.error().message;
  EXPECT_LT(((*mean)[10] - faceLandmarks({0, 0})[10]).norm(), 1e-9);
  for (int y = 10; y < 50; ++y)
    for (int x = 10; x < 50; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * 60 + x;
      ASSERT_TRUE(subjects[0].valid[i] && subjects[1].valid[i]);
      EXPECT_NEAR(subjects[0].albedo[i], base.albedo[i], 1e-2);
      EXPECT_NEAR(subjects[1].albedo[i], base.albedo[i], 1e-2);
    }
  // A subject without landmarks is kept; a wrong-sized set is an error.
  std::vector<SubjectSurface> two{base, base};
  ASSERT_TRUE(registerSubjects(two, {faceLandmarks({1, 0}), {}}, 0));
  EXPECT_EQ(two[1].albedo, base.albedo);
  std::vector<Vec2> short67 = faceLandmarks({0, 0});
  short67.pop_back();
  EXPECT_FALSE(registerSubjects(two, {short67, {}}, 0));
  EXPECT_FALSE(registerSubjects(two, {{}, {}}, 0));
  EXPECT_FALSE(registerSubjects(two, {faceLandmarks({0, 0})}, 0));
}

FaceModel modelWithTemplate() {
  FaceModel m = testing::sphereFace(60, 64, false);
  m.scale = 0.5;  // the model is half the crop's resolution, as the shipped one
  for (const Vec2& p : faceLandmarks({0, 0}))
    m.landmarks.emplace_back((p.x() + 0.5) * 0.5 - 0.5, (p.y() + 0.5) * 0.5 - 0.5, 0);
  return m;
}

TEST(ShapeWarp, ShiftsEachModelPixelOntoTheUsersFeature) {
  const FaceModel m = modelWithTemplate();
  const auto w = makeShapeWarp(m, faceLandmarks({3, -2}), 0);
  ASSERT_TRUE(w) << w.error().message;
  ASSERT_EQ(w->shift.size(), m.normal.size());
  for (const auto& s : w->shift) EXPECT_LT((s.cast<double>() - Vec2(3, -2)).norm(), 1e-4);
  FaceModel none = m;
  none.landmarks.clear();
  EXPECT_FALSE(makeShapeWarp(none, faceLandmarks({0, 0}), 0));
  std::vector<Vec2> bad = faceLandmarks({0, 0});
  bad.pop_back();
  EXPECT_FALSE(makeShapeWarp(m, bad, 0));
  bad = faceLandmarks({0, 0});
  bad[7].y() = std::nan("");
  EXPECT_FALSE(makeShapeWarp(m, bad, 0));
}

TEST(ShapeWarp, PrepareReadsTheFrameWhereTheWarpSays) {
  const FaceModel m = modelWithTemplate();
  // A frame (the crop, 120 x 128 crop pixels) whose value is its x coordinate: a model pixel's sample tells where
  // it was read.
  const int W = 120, H = 128;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(W) * H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) px[static_cast<std::size_t>(y) * W + x] = static_cast<std::uint8_t>(x + 50);
  const ImageView frame = testing::grayView(px, W, H);
  const auto plain = prepareFaceSamples(frame, alignedCropObservation(), m, {});
  const auto w = makeShapeWarp(m, faceLandmarks({4, 0}), 0);
  ASSERT_TRUE(plain && w);
  const auto warped = prepareFaceSamples(frame, alignedCropObservation(), m, {}, &*w);
  ASSERT_TRUE(warped) << warped.error().message;
  int compared = 0;
  for (int y = 4; y < 60; ++y)
    for (int x = 4; x < 50; ++x) {
      const auto i = m.index(x, y);
      if (!std::isfinite(plain->gray[i]) || !std::isfinite(warped->gray[i])) continue;
      EXPECT_NEAR(warped->gray[i] - plain->gray[i], 4.0, 0.51) << x << "," << y;
      ++compared;
    }
  EXPECT_GT(compared, 1000);
  // An empty warp is the model's own grid; a warp made for another model is a clear error.
  const auto same = prepareFaceSamples(frame, alignedCropObservation(), m, {}, nullptr);
  ASSERT_TRUE(same);
  EXPECT_EQ(std::vector<float>(same->gray.begin(), same->gray.begin() + 100),
            std::vector<float>(plain->gray.begin(), plain->gray.begin() + 100));
  ShapeWarp other = *w;
  other.width = 10;
  const auto mismatch = prepareFaceSamples(frame, alignedCropObservation(), m, {}, &other);
  ASSERT_FALSE(mismatch);
  EXPECT_NE(mismatch.error().message.find("shape warp"), std::string::npos);
}

}  // namespace
}  // namespace facelight::light
