// The weighted and robust similarity fits against oracles (subset fits, duplicated points, a known similarity with a
// planted outlier), the landmark group weights and the coordinate-wise median of landmark fits.
#include <gtest/gtest.h>

#include <random>

#include "facelight/face/detector.hpp"
#include "facelight/face/pose.hpp"

namespace facelight::face {
namespace {

void expectSame(const Similarity2& a, const Similarity2& b, double tol) {
  EXPECT_NEAR(a.scale, b.scale, tol);
  EXPECT_NEAR(std::remainder(a.roll - b.roll, 2 * kPi), 0.0, tol);
  EXPECT_NEAR((a.offset - b.offset).norm(), 0.0, tol * 100);
}

/// The generic template's (x, y) through `truth`, with Gaussian noise.
std::vector<Vec2> noisyImage(const std::vector<Vec2>& model, const Similarity2& truth, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  std::vector<Vec2> image;
  for (const Vec2& p : model) image.push_back(truth.apply(p) + Vec2(n(rng), n(rng)));
  return image;
}

TEST(WeightedSimilarity, UnitWeightsEqualThePlainFitAndNoiseFreeDataIsRecoveredExactly) {
  const std::vector<Vec2> model = templateXY(genericLandmarkTemplate());
  const Similarity2 truth{1.31, -0.4, Vec2(240.5, 130.25)};
  const auto noisy = noisyImage(model, truth, 2.0, 7);
  auto plain = fitSimilarity(model, noisy);
  auto weighted = fitWeightedSimilarity(model, noisy, std::vector<double>(model.size(), 3.5));
  ASSERT_TRUE(plain.ok() && weighted.ok());
  expectSame(*weighted, *plain, 1e-12);
  EXPECT_NEAR(weighted->rms_px, plain->rms_px, 1e-9);
  // Without noise any positive weights give the truth.
  const auto exact = noisyImage(model, truth, 0.0, 7);
  std::vector<double> w(model.size());
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 0.1 + static_cast<double>(i % 5);
  auto fit = fitWeightedSimilarity(model, exact, w);
  ASSERT_TRUE(fit.ok());
  expectSame(*fit, truth, 1e-12);
  EXPECT_LT(fit->rms_px, 1e-9);
}

TEST(WeightedSimilarity, ZeroWeightsAreASubsetAndIntegerWeightsAreDuplicates) {
  const std::vector<Vec2> model = templateXY(genericLandmarkTemplate());
  const auto image = noisyImage(model, Similarity2{0.8, 0.25, Vec2(-3, 40)}, 3.0, 11);
  // Subset oracle: the plain fit on points 17-67 only; the zero-weight jaw may even be non-finite.
  std::vector<Vec2> subModel(model.begin() + 17, model.end()), subImage(image.begin() + 17, image.end());
  auto sub = fitSimilarity(subModel, subImage);
  std::vector<double> w(68, 1.0);
  auto broken = image;
  for (std::size_t i = 0; i < 17; ++i) w[i] = 0, broken[i] = Vec2(std::nan(""), 1e300);
  auto weighted = fitWeightedSimilarity(model, broken, w);
  ASSERT_TRUE(sub.ok() && weighted.ok()) << weighted.error().message;
  expectSame(*weighted, *sub, 1e-12);
  // Duplicate oracle: weight 3 on the eyes equals the plain fit with each eye point listed three times.
  std::vector<Vec2> dupModel, dupImage;
  std::vector<double> w3(68, 1.0);
  for (std::size_t i = 0; i < 68; ++i) {
    const int copies = i >= 36 && i <= 47 ? 3 : 1;
    if (copies == 3) w3[i] = 3.0;
    for (int c = 0; c < copies; ++c) dupModel.push_back(model[i]), dupImage.push_back(image[i]);
  }
  auto dup = fitSimilarity(dupModel, dupImage);
  auto w3fit = fitWeightedSimilarity(model, image, w3);
  ASSERT_TRUE(dup.ok() && w3fit.ok());
  expectSame(*w3fit, *dup, 1e-12);
  // And the eye weighting does change the answer (the test would not notice a fit that ignores weights otherwise).
  auto unweighted = fitSimilarity(model, image);
  ASSERT_TRUE(unweighted.ok());
  EXPECT_GT(std::abs(unweighted->scale - w3fit->scale) + (unweighted->offset - w3fit->offset).norm(), 1e-4);
}

TEST(WeightedSimilarity, BadInputsAreErrors) {
  const std::vector<Vec2> m{{0, 0}, {10, 0}, {0, 10}}, im{{1, 1}, {11, 1}, {1, 11}};
  EXPECT_FALSE(fitWeightedSimilarity(m, im, {1, 1}).ok());                            // sizes
  EXPECT_FALSE(fitWeightedSimilarity(m, im, {1, -1, 1}).ok());                        // negative
  EXPECT_FALSE(fitWeightedSimilarity(m, im, {1, std::nan(""), 1}).ok());              // not finite
  EXPECT_FALSE(fitWeightedSimilarity(m, im, {0, 0, 1}).ok());                         // one point left
  EXPECT_FALSE(fitWeightedSimilarity({{1, 1}, {1, 1}, {5, 5}}, im, {1, 1, 0}).ok());  // coincident
  EXPECT_FALSE(fitWeightedSimilarity(m, {{1, 1}, {1, 1}, {1, 1}}, {1, 1, 1}).ok());   // no scale
  EXPECT_FALSE(fitWeightedSimilarity(m, {{1, 1}, {1e308 * 10, 1}, {1, 1}}, {1, 1, 1}).ok());
  EXPECT_TRUE(fitWeightedSimilarity(m, im, {1, 1, 0}).ok());
}

TEST(RobustSimilarity, APlantedOutlierBarelyMovesTheRobustFit) {
  const std::vector<Vec2> model = templateXY(genericLandmarkTemplate());
  const Similarity2 truth{1.1, 0.1, Vec2(230, 150)};
  auto image = noisyImage(model, truth, 0.5, 3);
  for (std::size_t i : {36u, 37u, 38u, 39u}) image[i] += Vec2(25, -18);  // one eye badly placed
  const std::vector<double> w(68, 1.0);
  auto ls = fitWeightedSimilarity(model, image, w);
  auto robust = fitRobustSimilarity(model, image, w, 2.0);
  ASSERT_TRUE(ls.ok() && robust.ok());
  const double lsErr = (ls->offset - truth.offset).norm() + 100 * std::abs(ls->scale - truth.scale);
  const double robErr = (robust->offset - truth.offset).norm() + 100 * std::abs(robust->scale - truth.scale);
  EXPECT_GT(lsErr, 1.0);
  EXPECT_LT(robErr, 0.3 * lsErr);
  EXPECT_NEAR(robust->scale, truth.scale, 0.01);
  EXPECT_NEAR(robust->roll, truth.roll, 0.01);
  // Clean data: the robust fit equals least squares when no residual exceeds the threshold.
  const auto clean = noisyImage(model, truth, 0.1, 5);
  auto a = fitWeightedSimilarity(model, clean, w);
  auto b = fitRobustSimilarity(model, clean, w, 50.0);
  ASSERT_TRUE(a.ok() && b.ok());
  expectSame(*a, *b, 1e-12);
  EXPECT_FALSE(fitRobustSimilarity(model, clean, w, 0.0).ok());
  EXPECT_FALSE(fitRobustSimilarity(model, clean, w, 1.0, 0).ok());
}

TEST(SimilarityFit, GroupWeightsFollowTheIbugGroups) {
  SimilarityFit f;
  f.jaw = 0.5, f.brows = 2, f.nose = 3, f.eyes = 4, f.mouth = 5;
  const auto w = f.weights68();
  ASSERT_EQ(w.size(), 68u);
  EXPECT_EQ(w[0], 0.5);
  EXPECT_EQ(w[16], 0.5);
  EXPECT_EQ(w[17], 2);
  EXPECT_EQ(w[26], 2);
  EXPECT_EQ(w[27], 3);
  EXPECT_EQ(w[35], 3);
  EXPECT_EQ(w[36], 4);
  EXPECT_EQ(w[47], 4);
  EXPECT_EQ(w[48], 5);
  EXPECT_EQ(w[67], 5);
  EXPECT_TRUE(f.validate().ok());
  f.eyes = -1;
  EXPECT_FALSE(f.validate().ok());
  f.eyes = 1;
  f.huber_px = std::nan("");
  EXPECT_FALSE(f.validate().ok());
  // The default (inner points, least squares) is the old fit on 17-67.
  const std::vector<Vec2> model = templateXY(genericLandmarkTemplate());
  const auto image = noisyImage(model, Similarity2{1.2, 0.05, Vec2(200, 100)}, 2.0, 9);
  auto def = fitLandmarkSimilarity(image, genericLandmarkTemplate());
  auto old = fitSimilarity(std::vector<Vec2>(model.begin() + 17, model.end()),
                           std::vector<Vec2>(image.begin() + 17, image.end()));
  ASSERT_TRUE(def.ok() && old.ok());
  expectSame(*def, *old, 1e-12);
}

TEST(MedianLandmarks, CoordinateWiseMedian) {
  const std::vector<std::vector<Vec2>> odd{{{1, 9}, {0, 0}}, {{5, 2}, {1, 1}}, {{3, 100}, {-7, 2}}};
  auto m = medianLandmarks(odd);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ((*m)[0], Vec2(3, 9));
  EXPECT_EQ((*m)[1], Vec2(0, 1));
  const std::vector<std::vector<Vec2>> even{{{1, 4}}, {{3, 0}}, {{10, 2}}, {{2, 100}}};
  auto e = medianLandmarks(even);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ((*e)[0], Vec2(2.5, 3));
  EXPECT_FALSE(medianLandmarks({}).ok());
  EXPECT_FALSE(medianLandmarks({{{1, 1}}, {{1, 1}, {2, 2}}}).ok());
}

TEST(CompleteFromLandmarks, WeakPerspectivePoseIsShrunkAndItsViewFitted) {
  // A turned template seen through the scaled-orthographic camera: the pose comes back with yaw and pitch times their
  // gains (roll kept), and the view (viewScale, viewOffset) is the least-squares one for that shrunk rotation.
  const LandmarkTemplate& model = genericLandmarkTemplate();
  const Quat truth = rotationFromYawPitchRoll(degToRad(10), degToRad(-12), degToRad(4));
  FaceObservation face;
  for (const Vec3& p : model.points) face.landmarks.push_back(1.2 * (truth * p).head<2>() + Vec2(250, 140));
  HeadPoseOptions pose;
  pose.weakPerspective = true;
  pose.yawGain = 0;
  pose.pitchGain = 0.75;
  ASSERT_TRUE(completeFromLandmarks(face, model, std::nullopt, {}, pose).ok());  // weak perspective needs no camera
  ASSERT_TRUE(face.poseFromLandmarks);
  const YawPitchRoll a = yawPitchRoll(face.R_cam_head);
  EXPECT_NEAR(radToDeg(a.yaw), 0, 1e-6);
  EXPECT_NEAR(radToDeg(a.pitch), -9, 1e-6);
  EXPECT_NEAR(radToDeg(a.roll), 4, 1e-6);
  auto view = fitWeakPerspective(model, face.landmarks, face.R_cam_head, SimilarityFit{}.weights68());
  ASSERT_TRUE(view.ok());
  EXPECT_NEAR(face.viewScale, view->scale, 1e-12);
  EXPECT_NEAR((face.viewOffset - view->offset).norm(), 0, 1e-9);
  // Unshrunk, the rotation is the truth exactly.
  ASSERT_TRUE(completeFromLandmarks(face, model, std::nullopt, {}, HeadPoseOptions{true, 1, 1}).ok());
  EXPECT_LT(radToDeg(face.R_cam_head.angularDistance(truth)), 1e-6);
  EXPECT_FALSE(completeFromLandmarks(face, model, std::nullopt, {}, HeadPoseOptions{true, 1.5, 1}).ok());
  // Perspective-n-point still needs a camera: without one the face is roll-only.
  ASSERT_TRUE(completeFromLandmarks(face, model, std::nullopt, {}, HeadPoseOptions{}).ok());
  EXPECT_FALSE(face.poseFromLandmarks);
}

}  // namespace
}  // namespace facelight::face
