// Head pose against synthetic projections of a template with known rotation, and the similarity round trip.
#include "facelight/face/pose.hpp"

#include <gtest/gtest.h>

#include <random>

namespace facelight::face {
namespace {

const PinholeIntrinsics kCam = PinholeIntrinsics::fromHorizontalFov(640, 480, degToRad(60));

/// Projects the template with R, t (t chosen so the face sits ~50 cm away: the template is in crop pixels, ~0.65 mm
/// each, so ~770 units) and adds Gaussian pixel noise.
std::vector<Vec2> project(const LandmarkTemplate& model, const Quat& r, const Vec3& t, double noise_px,
                          std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, noise_px);
  std::vector<Vec2> out;
  for (const Vec3& p : model.points) {
    const Vec3 c = r * p + t;
    out.emplace_back(kCam.fx * c.x() / c.z() + kCam.cx + (noise_px > 0 ? n(rng) : 0.0),
                     kCam.fy * c.y() / c.z() + kCam.cy + (noise_px > 0 ? n(rng) : 0.0));
  }
  return out;
}

/// t such that the template's centre (≈ (82, 110, 0)) lands on the optical axis at depth z.
Vec3 centredAt(const Quat& r, double z) { return Vec3(0, 0, z) - r * Vec3(82, 110, 0); }

TEST(GenericTemplate, Has68PlausiblePoints) {
  const LandmarkTemplate& t = genericLandmarkTemplate();
  ASSERT_EQ(t.points.size(), 68u);
  for (const Vec3& p : t.points) EXPECT_TRUE(p.allFinite());
  // Nose tip (30) in front of the eye corners (36, 45), which are in front of the ears (0, 16): z into the head.
  EXPECT_LT(t.points[30].z(), t.points[36].z());
  EXPECT_LT(t.points[36].z(), t.points[0].z());
  // Left-right: the image-left eye (36-41) has smaller x than the image-right (42-47); eyes above the mouth (y down).
  EXPECT_LT(t.points[39].x(), t.points[42].x());
  EXPECT_LT(t.points[37].y(), t.points[51].y());
}

TEST(HeadPose, RecoversKnownRotationsExactly) {
  const LandmarkTemplate& model = genericLandmarkTemplate();
  std::mt19937 rng(1);
  for (double yaw : {-40.0, -20.0, 0.0, 25.0, 40.0})
    for (double pitch : {-30.0, 0.0, 30.0})
      for (double roll : {-40.0, 0.0, 15.0, 40.0}) {
        const Quat r = rotationFromYawPitchRoll(degToRad(yaw), degToRad(pitch), degToRad(roll));
        const Vec3 t = centredAt(r, 800);
        auto pose = solveHeadPose(project(model, r, t, 0.0, rng), model, kCam);
        ASSERT_TRUE(pose.ok()) << pose.error().message;
        EXPECT_LT(radToDeg(pose->R_cam_head.angularDistance(r)), 1e-3) << yaw << " " << pitch << " " << roll;
        EXPECT_LT((pose->t_cam_head - t).norm(), 1e-2);
        EXPECT_LT(pose->rmsReprojection_px, 1e-4);
      }
}

TEST(HeadPose, YawPitchRollInvertsTheComposition) {
  for (double yaw : {-170.0, -40.0, 0.0, 25.0, 179.0})
    for (double pitch : {-89.0, -30.0, 0.0, 12.5, 89.0})
      for (double roll : {-179.0, -40.0, 0.0, 15.0}) {
        const YawPitchRoll a = yawPitchRoll(rotationFromYawPitchRoll(degToRad(yaw), degToRad(pitch), degToRad(roll)));
        EXPECT_NEAR(radToDeg(a.yaw), yaw, 1e-6) << yaw << " " << pitch << " " << roll;
        EXPECT_NEAR(radToDeg(a.pitch), pitch, 1e-6);
        EXPECT_NEAR(radToDeg(a.roll), roll, 1e-6);
      }
  // Gimbal lock: yaw and roll are one turn; the decomposition still reproduces the rotation, never NaN.
  for (double pitch : {-90.0, 90.0}) {
    const Quat r = rotationFromYawPitchRoll(degToRad(30), degToRad(pitch), degToRad(10));
    const YawPitchRoll a = yawPitchRoll(r);
    EXPECT_EQ(a.yaw, 0.0);
    EXPECT_NEAR(radToDeg(a.pitch), pitch, 1e-6);
    EXPECT_LT(radToDeg(rotationFromYawPitchRoll(a.yaw, a.pitch, a.roll).angularDistance(r)), 1e-6);
  }
}

TEST(HeadPose, NoisyLandmarksGiveSmallErrors) {
  // 1 px noise on a ~150 px wide face: the rotation error stays within a few degrees; the residual ≈ the noise.
  const LandmarkTemplate& model = genericLandmarkTemplate();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-40, 40);
  double worst = 0;
  for (int k = 0; k < 50; ++k) {
    const Quat r = rotationFromYawPitchRoll(degToRad(u(rng)), degToRad(u(rng)), degToRad(u(rng)));
    const Vec3 t = centredAt(r, 800);
    auto pose = solveHeadPose(project(model, r, t, 1.0, rng), model, kCam);
    ASSERT_TRUE(pose.ok()) << pose.error().message;
    worst = std::max(worst, radToDeg(pose->R_cam_head.angularDistance(r)));
    // σ = 1 px on each axis: the 2-D residual's RMS is ≈ √2, a little less for the 6 fitted degrees of freedom.
    EXPECT_GT(pose->rmsReprojection_px, 1.1);
    EXPECT_LT(pose->rmsReprojection_px, 1.7);
  }
  EXPECT_LT(worst, 5.0);
}

TEST(HeadPose, BadInputsAreClearErrors) {
  const LandmarkTemplate& model = genericLandmarkTemplate();
  std::mt19937 rng(3);
  auto pts = project(model, Quat::Identity(), centredAt(Quat::Identity(), 800), 0.0, rng);
  {
    auto r = solveHeadPose({pts.begin(), pts.begin() + 10}, model, kCam);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("one template point per landmark"), std::string::npos);
  }
  {
    LandmarkTemplate small{{model.points.begin(), model.points.begin() + 5}};
    auto r = solveHeadPose({pts.begin(), pts.begin() + 5}, small, kCam);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("at least 6"), std::string::npos);
  }
  {
    auto bad = pts;
    bad[17].x() = std::numeric_limits<double>::quiet_NaN();
    auto r = solveHeadPose(bad, model, kCam);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("17"), std::string::npos);
  }
  {
    auto r = solveHeadPose(pts, model, PinholeIntrinsics{0, 0, 320, 240});
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("intrinsics"), std::string::npos);
  }
}

TEST(Similarity, RoundTripRecoversScaleRollOffset) {
  const std::vector<Vec2> model = templateXY(genericLandmarkTemplate());
  for (double roll : {-kPi + 0.01, -0.7, 0.0, 0.3, kPi / 2, kPi - 0.01}) {
    Similarity2 truth{1.7, roll, Vec2(231.5, -12.25)};
    std::vector<Vec2> image;
    for (const Vec2& p : model) image.push_back(truth.apply(p));
    auto fit = fitSimilarity(model, image);
    ASSERT_TRUE(fit.ok()) << fit.error().message;
    EXPECT_NEAR(fit->scale, truth.scale, 1e-12);
    EXPECT_NEAR(std::remainder(fit->roll - truth.roll, 2 * kPi), 0.0, 1e-12);
    EXPECT_NEAR((fit->offset - truth.offset).norm(), 0.0, 1e-9);
    EXPECT_LT(fit->rms_px, 1e-9);
    for (std::size_t i = 0; i < model.size(); ++i) EXPECT_NEAR((fit->inverse(image[i]) - model[i]).norm(), 0, 1e-9);
  }
}

TEST(Similarity, FixedRollFitsScaleAndOffsetOnly) {
  const std::vector<Vec2> model{{10, 20}, {90, 25}};
  Similarity2 truth{0.5, 0.2, Vec2(3, 4)};
  const std::vector<Vec2> image{truth.apply(model[0]), truth.apply(model[1])};
  auto fit = fitSimilarity(model, image, 0.2);
  ASSERT_TRUE(fit.ok());
  EXPECT_NEAR(fit->scale, 0.5, 1e-12);
  EXPECT_NEAR((fit->offset - truth.offset).norm(), 0, 1e-12);
  // With the wrong roll imposed, the residual shows it.
  auto wrong = fitSimilarity(model, image, 0.0);
  ASSERT_TRUE(wrong.ok());
  EXPECT_EQ(wrong->roll, 0.0);
  EXPECT_GT(wrong->rms_px, 1.0);
}

TEST(Similarity, DegenerateInputsAreErrors) {
  EXPECT_FALSE(fitSimilarity({{1, 1}}, {{2, 2}}).ok());
  EXPECT_FALSE(fitSimilarity({{1, 1}, {1, 1}, {1, 1}}, {{2, 2}, {3, 3}, {4, 4}}).ok());  // coincident model points
  EXPECT_FALSE(fitSimilarity({{1, 1}, {2, 2}}, {{2, 2}}).ok());
  EXPECT_FALSE(fitSimilarity({{1, 1}, {2, 2}}, {{2, 2}, {std::numeric_limits<double>::infinity(), 0}}).ok());
  EXPECT_FALSE(fitSimilarity({{0, 0}, {1, 0}}, {{5, 5}, {5, 5}}).ok());  // image points collapse: no positive scale
}

TEST(WeakPerspective, RecoversScaleAndOffsetOfATurnedHead) {
  const LandmarkTemplate& model = genericLandmarkTemplate();
  const std::vector<double> w(model.points.size(), 1.0);
  for (double yaw : {-35.0, 0.0, 20.0})
    for (double pitch : {-25.0, 10.0}) {
      const Quat r = rotationFromYawPitchRoll(degToRad(yaw), degToRad(pitch), degToRad(12));
      const double scale = 1.35;
      const Vec2 offset(204.5, 97.25);
      std::vector<Vec2> image;
      for (const Vec3& p : model.points) image.push_back(scale * (r * p).head<2>() + offset);
      auto fit = fitWeakPerspective(model, image, r, w);
      ASSERT_TRUE(fit.ok()) << fit.error().message;
      EXPECT_NEAR(fit->scale, scale, 1e-12);
      EXPECT_NEAR((fit->offset - offset).norm(), 0, 1e-9);
      EXPECT_EQ(fit->roll, 0.0);
      EXPECT_LT(fit->rms_px, 1e-9);
      // The in-plane similarity cannot explain the turned template: its residual shows the depth parallax.
      auto flat = fitWeightedSimilarity(templateXY(model), image, w);
      ASSERT_TRUE(flat.ok());
      if (yaw != 0.0) {
        EXPECT_GT(flat->rms_px, 1.0) << yaw << " " << pitch;
      }
    }
}

TEST(WeakPerspective, PureRollIsTheSimilarity) {
  const LandmarkTemplate& model = genericLandmarkTemplate();
  const std::vector<double> w(model.points.size(), 1.0);
  const Similarity2 truth{0.8, 0.4, Vec2(31, -7)};
  std::vector<Vec2> image;
  for (const Vec2& p : templateXY(model)) image.push_back(truth.apply(p));
  auto fit = fitWeakPerspective(model, image, Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ())), w);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  EXPECT_NEAR(fit->scale, truth.scale, 1e-12);
  EXPECT_NEAR((fit->offset - truth.offset).norm(), 0, 1e-9);
}

TEST(WeakPerspective, BadInputsAreClearErrors) {
  const LandmarkTemplate& model = genericLandmarkTemplate();
  const std::vector<Vec2> image = templateXY(model);
  const std::vector<double> w(model.points.size(), 1.0);
  EXPECT_FALSE(fitWeakPerspective(model, {image.begin(), image.end() - 1}, Quat::Identity(), w).ok());
  const Quat nanQ(std::nan(""), 0, 0, 0);
  auto bad = fitWeakPerspective(model, image, nanQ, w);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("rotation"), std::string::npos);
  std::vector<double> neg = w;
  neg[3] = -1;
  EXPECT_FALSE(fitWeakPerspective(model, image, Quat::Identity(), neg).ok());
  LandmarkTemplate same;
  same.points.assign(model.points.size(), Vec3(1, 2, 3));
  EXPECT_FALSE(fitWeakPerspective(same, image, Quat::Identity(), w).ok());  // coincident points: no scale
  const std::vector<Vec2> collapsed(image.size(), Vec2(5, 5));
  EXPECT_FALSE(fitWeakPerspective(model, collapsed, Quat::Identity(), w).ok());
}

TEST(WeakPerspectivePose, RecoversKnownRotationsExactly) {
  const LandmarkTemplate& model = genericLandmarkTemplate();
  const std::vector<double> w(model.points.size(), 1.0);
  for (double yaw : {-40.0, 0.0, 25.0})
    for (double pitch : {-30.0, -4.0, 0.0, 12.0, 30.0})
      for (double roll : {-20.0, 0.0, 35.0}) {
        const Quat r = rotationFromYawPitchRoll(degToRad(yaw), degToRad(pitch), degToRad(roll));
        std::vector<Vec2> image;
        for (const Vec3& p : model.points) image.push_back(0.9 * (r * p).head<2>() + Vec2(300, 180));
        auto pose = solveWeakPerspectivePose(image, model, w);
        ASSERT_TRUE(pose.ok()) << pose.error().message;
        EXPECT_LT(radToDeg(pose->R_cam_head.angularDistance(r)), 1e-6) << yaw << " " << pitch << " " << roll;
        EXPECT_NEAR(pose->scale, 0.9, 1e-9);
        EXPECT_NEAR((pose->offset - Vec2(300, 180)).norm(), 0, 1e-6);
        EXPECT_LT(pose->rms_px, 1e-6);
      }
}

TEST(WeakPerspectivePose, NoiseAndZeroWeightsBehave) {
  // 1 px noise on a ~150 px face: a few degrees at most. Zero-weight points are ignored even when they are NaN.
  const LandmarkTemplate& model = genericLandmarkTemplate();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> w(model.points.size(), 1.0);
  for (std::size_t i = 0; i <= 16; ++i) w[i] = 0;  // the jaw left out, as the detector's similarity weights do
  const Quat r = rotationFromYawPitchRoll(degToRad(15), degToRad(-10), degToRad(5));
  std::vector<Vec2> image;
  for (const Vec3& p : model.points) image.push_back((r * p).head<2>() + Vec2(noise(rng), noise(rng)));
  image[3] = Vec2(std::nan(""), 0);
  auto pose = solveWeakPerspectivePose(image, model, w);
  ASSERT_TRUE(pose.ok()) << pose.error().message;
  EXPECT_LT(radToDeg(pose->R_cam_head.angularDistance(r)), 4.0);
  EXPECT_GT(pose->rms_px, 0.7);
  EXPECT_LT(pose->rms_px, 1.4);
  // The refinement is the least-squares optimum: no small turn of the answer lowers the residual.
  auto cost = [&](const Quat& q) {
    double c = 0;
    for (std::size_t i = 0; i < image.size(); ++i)
      if (w[i] > 0) c += (pose->scale * (q * model.points[i]).head<2>() + pose->offset - image[i]).squaredNorm();
    return c;
  };
  const double c0 = cost(pose->R_cam_head);
  for (int k = 0; k < 3; ++k)
    for (double d : {-1e-3, 1e-3})
      EXPECT_GE(cost(Quat(Eigen::AngleAxisd(d, Vec3::Unit(k))) * pose->R_cam_head), c0 - 1e-9);
}

TEST(WeakPerspectivePose, BadInputsAreClearErrors) {
  const LandmarkTemplate& model = genericLandmarkTemplate();
  const std::vector<Vec2> image = templateXY(model);
  const std::vector<double> w(model.points.size(), 1.0);
  EXPECT_FALSE(solveWeakPerspectivePose({image.begin(), image.end() - 1}, model, w).ok());
  EXPECT_FALSE(solveWeakPerspectivePose(image, model, {w.begin(), w.end() - 1}).ok());
  std::vector<double> neg = w;
  neg[5] = -1;
  EXPECT_FALSE(solveWeakPerspectivePose(image, model, neg).ok());
  std::vector<Vec2> nan = image;
  nan[7] = Vec2(std::nan(""), 1);
  EXPECT_FALSE(solveWeakPerspectivePose(nan, model, w).ok());
  std::vector<double> three(w.size(), 0.0);
  three[0] = three[8] = three[16] = 1;
  EXPECT_FALSE(solveWeakPerspectivePose(image, model, three).ok());  // fewer than 4 weighted points
  LandmarkTemplate flat = model;
  for (Vec3& p : flat.points) p.z() = 0;
  auto coplanar = solveWeakPerspectivePose(image, flat, w);
  ASSERT_FALSE(coplanar.ok());
  EXPECT_NE(coplanar.error().message.find("coplanar"), std::string::npos);
  const std::vector<Vec2> collapsed(image.size(), Vec2(5, 5));
  EXPECT_FALSE(solveWeakPerspectivePose(collapsed, model, w).ok());
}

TEST(ShrinkHeadPose, ScalesYawAndPitchKeepsRoll) {
  const Quat r = rotationFromYawPitchRoll(degToRad(30), degToRad(-20), degToRad(10));
  auto half = shrinkHeadPose(r, 0.5, 0.25);
  ASSERT_TRUE(half.ok());
  const YawPitchRoll a = yawPitchRoll(*half);
  EXPECT_NEAR(radToDeg(a.yaw), 15, 1e-9);
  EXPECT_NEAR(radToDeg(a.pitch), -5, 1e-9);
  EXPECT_NEAR(radToDeg(a.roll), 10, 1e-9);
  auto same = shrinkHeadPose(r, 1, 1);
  ASSERT_TRUE(same.ok());
  EXPECT_LT(same->angularDistance(r), 1e-9);
  auto none = shrinkHeadPose(r, 0, 0);
  ASSERT_TRUE(none.ok());
  EXPECT_LT(none->angularDistance(Quat(Eigen::AngleAxisd(degToRad(10), Vec3::UnitZ()))), 1e-9);
  EXPECT_FALSE(shrinkHeadPose(r, -0.1, 1).ok());
  EXPECT_FALSE(shrinkHeadPose(r, 1, 1.5).ok());
  EXPECT_FALSE(shrinkHeadPose(r, std::nan(""), 1).ok());
  EXPECT_FALSE(shrinkHeadPose(Quat(std::nan(""), 0, 0, 0), 1, 1).ok());
}

}  // namespace
}  // namespace facelight::face
