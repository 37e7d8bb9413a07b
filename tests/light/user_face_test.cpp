// light::solveUserFace against oracles: a "true" face that differs from the model's mean face, rendered under known
// lights; the solved face must move towards the truth, keep the mean where no frame lights it, ignore what it must
// ignore, and refuse bad input.
#include "facelight/light/user_face.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "facelight/light/shading_estimator.hpp"
#include "synthetic_face.hpp"

namespace facelight::light {
namespace {

using testing::render;
using testing::sphereFace;

// The mean face (no nose) and the user's face (with one): normals differ by up to ~30° around the nose.
struct Faces {
  FaceModel mean = sphereFace(48, 56, false);
  FaceModel user = sphereFace(48, 56, true);
};

// Frames of the user's face under these lights (no ambient, no cast shadows in the solve: the horizon is not given),
// each with its light known exactly.
std::vector<UserFaceFrame> framesOf(const FaceModel& face, const std::vector<Vec3>& lights, double sun) {
  std::vector<UserFaceFrame> out;
  for (const Vec3& l : lights) {
    const std::vector<std::uint8_t> px = render(face, l.normalized(), sun, 0.0);
    UserFaceFrame f;
    f.samples.width = face.width;
    f.samples.height = face.height;
    f.samples.gray.assign(px.begin(), px.end());
    f.light = l.normalized();
    f.intensity = sun;
    out.push_back(std::move(f));
  }
  return out;
}

const std::vector<Vec3> kLights = {{0, 0, -1},    {0.5, 0, -1},   {-0.5, 0, -1},   {0, 0.5, -1},
                                   {0, -0.5, -1}, {0.4, 0.4, -1}, {-0.4, -0.4, -1}};

UserFaceSettings lambert() {
  UserFaceSettings s;
  s.terminatorOffset = 0;
  s.prior = 0.05;
  s.integrateDepth = false;
  return s;
}

// Mean angle (degrees) between two normal fields over the pixels valid in both.
double meanAngle(const std::vector<Vec3f>& a, const FaceModel& b) {
  double sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!b.valid[i] || a[i].norm() < 0.5) continue;
    sum += radToDeg(angleBetween(a[i].cast<double>(), b.normal[i].cast<double>()));
    ++n;
  }
  return n ? sum / n : 0;
}

TEST(UserFace, MovesTheMeanFaceTowardsTheUsers) {
  Faces f;
  // The user's own cast shadows (an oracle: the unit knows only the current face's).
  const HorizonMap hz = computeHorizonMap(f.user, 32, 56);
  auto solved = solveUserFace(f.mean, UserFace{}, framesOf(f.user, kLights, 200), &hz, lambert());
  ASSERT_TRUE(solved) << solved.error().message;
  const double before = meanAngle(f.mean.normal, f.user);
  const double after = meanAngle(solved->normal, f.user);
  EXPECT_GT(before, 1.0);
  // 8-bit rounding and the (weak) prior are all that is left between the solve and the truth.
  EXPECT_LT(after, 0.15 * before) << "before " << before << "°, after " << after << "°";
  for (std::size_t i = 0; i < solved->normal.size(); ++i) {
    if (!f.mean.valid[i]) continue;
    EXPECT_NEAR(solved->normal[i].norm(), 1.0, 1e-5);
    EXPECT_GT(solved->samples[i], 0);
  }
}

TEST(UserFace, AStrongPriorKeepsTheMeanFace) {
  Faces f;
  UserFaceSettings s = lambert();
  s.prior = 1e6;
  auto solved = solveUserFace(f.mean, UserFace{}, framesOf(f.user, kLights, 200), nullptr, s);
  ASSERT_TRUE(solved);
  EXPECT_LT(meanAngle(solved->normal, f.mean), 0.01);
}

TEST(UserFace, OneLightLeavesTheUnseenDirectionsToThePrior) {
  // One frontal light only: the data fix b·l (the z component) and say nothing about x and y — the solve must keep
  // the mean face's tilt there (not collapse every normal onto the light), so the error cannot grow.
  Faces f;
  auto solved = solveUserFace(f.mean, UserFace{}, framesOf(f.user, {{0, 0, -1}}, 200), nullptr, lambert());
  ASSERT_TRUE(solved);
  EXPECT_LE(meanAngle(solved->normal, f.user), meanAngle(f.mean.normal, f.user) + 0.5);
  EXPECT_LT(meanAngle(solved->normal, f.mean), 10.0);
}

TEST(UserFace, UnlitPixelsKeepTheMeanFace) {
  Faces f;
  // Lights from the right only: the far left of the face is in attached shadow in every frame.
  auto solved =
      solveUserFace(f.mean, UserFace{}, framesOf(f.user, {{1, 0, -0.2}, {1, 0.3, -0.3}}, 200), nullptr, lambert());
  ASSERT_TRUE(solved);
  int kept = 0;
  for (std::size_t i = 0; i < solved->normal.size(); ++i) {
    if (!f.mean.valid[i] || f.mean.normal[i].x() > -0.6) continue;
    EXPECT_EQ(solved->samples[i], 0);
    EXPECT_EQ(solved->normal[i], f.mean.normal[i]);
    EXPECT_EQ(solved->albedo[i], f.mean.albedo[i]);
    ++kept;
  }
  EXPECT_GT(kept, 10);
}

TEST(UserFace, SaturatedAndMissingSamplesAreIgnored) {
  Faces f;
  const auto frames = framesOf(f.user, kLights, 200);
  auto clean = solveUserFace(f.mean, UserFace{}, frames, nullptr, lambert());
  auto spoilt = frames;
  UserFaceFrame white = spoilt.front(), missing = spoilt.front();
  std::fill(white.samples.gray.begin(), white.samples.gray.end(), 255.f);
  std::fill(missing.samples.gray.begin(), missing.samples.gray.end(), std::nanf(""));
  spoilt.push_back(white);
  spoilt.push_back(missing);
  // The extra frames copy the first one's light, so the prior's unit S (the mean light energy) is unchanged.
  auto dirty = solveUserFace(f.mean, UserFace{}, spoilt, nullptr, lambert());
  ASSERT_TRUE(clean && dirty);
  EXPECT_NEAR(meanAngle(dirty->normal, f.user), meanAngle(clean->normal, f.user), 0.05);
}

TEST(UserFace, AlternatingWithTheShadingFitFindsTheLightsBetter) {
  // The loop the unit runs: estimate each frame's light with the mean face, solve the face, estimate again. On the
  // rendered user face the second round's lights are closer to the truth.
  Faces f;
  ShadingSettings ss = lambertianRenderSettings();  // renders of the model itself
  ss.shapeModes = 0;
  ss.stride = 1;
  ss.coarseStride = 2;
  ShadingEstimator est(f.mean, ss);
  const std::vector<Vec3> truth = {{0.6, 0.2, -1},  {-0.5, -0.3, -1}, {0.1, 0.7, -1}, {-0.2, -0.6, -1},
                                   {0.7, -0.5, -1}, {0, 0, -1},       {-0.7, 0.4, -1}};
  std::vector<std::vector<std::uint8_t>> images;
  for (const Vec3& l : truth) images.push_back(render(f.user, l.normalized(), 180, 10));
  const FaceObservation obs = alignedCropObservation();
  auto round = [&](double& err) {
    std::vector<UserFaceFrame> frames;
    err = 0;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const ImageView v = testing::grayView(images[k], f.user.width, f.user.height);
      const LightEstimate e = est.estimate(v, obs);
      EXPECT_TRUE(e.valid) << e.failure;
      if (!e.valid) continue;
      err += radToDeg(angleBetween(e.lights.front().direction, truth[k].normalized())) / truth.size();
      auto samples = prepareFaceSamples(v, obs, f.mean, {});
      auto frame = userFaceFrame(e, obs, std::move(*samples));
      EXPECT_TRUE(frame);
      if (frame) frames.push_back(std::move(*frame));
    }
    UserFaceSettings s;
    s.terminatorOffset = 0;
    auto solved = solveUserFace(f.mean, est.userFace(), frames, &est.horizon(), s);
    EXPECT_TRUE(solved);
    if (solved) {
      EXPECT_TRUE(est.setUserFace(std::move(*solved)));
    }
  };
  double first = 0, second = 0, third = 0;
  round(first);
  round(second);
  round(third);
  // Measured: 14.9° → 14.5° → 13.3° (and ~12.3° after eight rounds): the light errors that the mean face causes are
  // partly self-consistent with a face bent to match them — the ambiguity the prior holds only as well as the mean
  // face is right — so the loop improves, it does not converge to the truth.
  EXPECT_LT(second, first);
  EXPECT_LT(third, first - 1.0) << first << "° → " << second << "° → " << third << "°";
}

TEST(UserFace, TheEstimatorReadsTheUserFace) {
  // With the user's own face set (normals, albedo, depth), the shading fit of the user's renders is exact but for
  // 8-bit rounding; with the mean face it is not.
  Faces f;
  ShadingSettings ss = lambertianRenderSettings();
  ss.shapeModes = 0;
  ShadingEstimator est(f.mean, ss);
  const Vec3 l = Vec3(0.5, -0.3, -1).normalized();
  const std::vector<std::uint8_t> px = render(f.user, l, 180, 10);
  const ImageView v = testing::grayView(px, f.user.width, f.user.height);
  const LightEstimate withMean = est.estimate(v, alignedCropObservation());
  UserFace own;
  own.width = f.user.width;
  own.height = f.user.height;
  own.normal = f.user.normal;
  own.albedo = f.user.albedo;
  own.depth = f.user.depth;
  ASSERT_TRUE(est.setUserFace(own));
  const LightEstimate withOwn = est.estimate(v, alignedCropObservation());
  ASSERT_TRUE(withMean.valid && withOwn.valid);
  const double eMean = radToDeg(angleBetween(withMean.lights.front().direction, l));
  const double eOwn = radToDeg(angleBetween(withOwn.lights.front().direction, l));
  EXPECT_LT(eOwn, 1.0);
  EXPECT_GT(eMean, eOwn + 1.0) << eMean << "° with the mean face, " << eOwn << "° with the user's";
}

TEST(UserFace, TheEstimatorRefusesAFaceOfAnotherGrid) {
  Faces f;
  ShadingEstimator est(f.mean, {});
  UserFace other;
  other.width = 10;
  other.height = 10;
  other.normal.assign(100, Vec3f(0, 0, -1));
  other.albedo.assign(100, 1.f);
  EXPECT_FALSE(est.setUserFace(other));
  EXPECT_TRUE(est.userFace().empty());
  EXPECT_TRUE(est.setUserFace(UserFace{}));
}

TEST(UserFace, BadInputIsAClearError) {
  Faces f;
  const auto good = framesOf(f.user, kLights, 200);
  EXPECT_FALSE(solveUserFace(f.mean, UserFace{}, {}, nullptr, lambert()));
  auto s = lambert();
  s.prior = 0;
  EXPECT_FALSE(solveUserFace(f.mean, UserFace{}, good, nullptr, s));
  s = lambert();
  s.maxAlbedoChange = 0.5;
  EXPECT_FALSE(solveUserFace(f.mean, UserFace{}, good, nullptr, s));
  auto bad = good;
  bad[1].light = Vec3(0, 0, -2);
  const auto e = solveUserFace(f.mean, UserFace{}, bad, nullptr, lambert());
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("frame 1"), std::string::npos) << e.error().message;
  bad = good;
  bad[2].intensity = -1;
  EXPECT_FALSE(solveUserFace(f.mean, UserFace{}, bad, nullptr, lambert()));
  bad = good;
  bad[0].samples.gray.resize(10);
  EXPECT_FALSE(solveUserFace(f.mean, UserFace{}, bad, nullptr, lambert()));
  LightEstimate none;
  none.failure = "the face is black";
  const auto frame = userFaceFrame(none, alignedCropObservation(), {});
  ASSERT_FALSE(frame);
  EXPECT_NE(frame.error().message.find("black"), std::string::npos);
}

TEST(UserFace, DepthIsIntegratedFromTheSolvedNormals) {
  Faces f;
  UserFaceSettings s = lambert();
  s.integrateDepth = true;
  auto solved = solveUserFace(f.mean, UserFace{}, framesOf(f.user, kLights, 200), nullptr, s);
  ASSERT_TRUE(solved);
  ASSERT_EQ(solved->depth.size(), f.mean.depth.size());
  // The nose stands out of the solved depth (towards the camera, −z) as it does from the user's.
  const auto centre = f.mean.index(f.mean.width / 2, f.mean.height / 2);
  const auto cheek = f.mean.index(f.mean.width / 2 + 14, f.mean.height / 2);
  const double user = f.user.depth[cheek] - f.user.depth[centre];
  const double got = solved->depth[cheek] - solved->depth[centre];
  const double mean = f.mean.depth[cheek] - f.mean.depth[centre];
  EXPECT_GT(got, mean + 0.6 * (user - mean)) << "user " << user << ", mean " << mean << ", solved " << got;
}

}  // namespace
}  // namespace facelight::light
