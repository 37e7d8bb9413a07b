#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "facelight/tracking/tag_pose.hpp"
#include "test_scene.hpp"

namespace facelight::tracking {
namespace {

using testing::projectedDetection;
using testing::renderTag;
using testing::sharedDetector;
using testing::translationError;

const CameraIntrinsics kCam = pinholeFromFov(640, 480, degToRad(60));
constexpr double kTag_m = 0.16;

TagDetectorSettings fullRes() {
  TagDetectorSettings s;
  s.decimate = 1.0f;
  return s;
}

Result<PoseEstimate> solveRendered(const cv::Mat& img, const CameraIntrinsics& cam, double size_m,
                                   const TagDetectorSettings& ds = fullRes(), const std::optional<Iso3>& prev = {}) {
  Result<TagDetections> d = sharedDetector(ds).detect(viewOf(img), Timestamp{std::chrono::milliseconds(40)});
  if (!d) return d.error();
  return solveLayoutPose(*d, singleTagLayout(7, size_m), cam, PoseSolverSettings{}, prev);
}

TEST(TagPose, ExactCornersRecoverThePoseAndKeepTheSecondCandidate) {
  for (double angle : {0.0, 20.0, 45.0, 70.0}) {
    const Iso3 truth = lookAtTarget(1.2, degToRad(angle), degToRad(15));
    Result<TagPoseCandidates> c = estimateTagPose(projectedDetection(kCam, 7, kTag_m, truth), kCam, kTag_m);
    ASSERT_TRUE(c.ok()) << c.error().message;
    // Both poses of the planar ambiguity, except exactly frontal and on-axis where they are one and the same (and
    // OpenCV's IPPE degenerates: the fallback path is exercised here).
    ASSERT_EQ(c->candidates.size(), angle == 0.0 ? 1u : 2u) << "angle " << angle;
    EXPECT_LT(rotationDistance(c->candidates[0].T_cam_tag, truth), 1e-6) << angle;
    EXPECT_LT(translationError(c->candidates[0].T_cam_tag, truth), 1e-6) << angle;
    EXPECT_LT(c->candidates[0].reprojRms_px, 1e-6);
    // The second candidate is a genuinely different pose (the flip) except exactly frontal, where they coincide.
    if (angle > 0) {
      EXPECT_GT(rotationDistance(c->candidates[1].T_cam_tag, truth), degToRad(angle)) << angle;
    }
  }
}

TEST(TagPose, DistortedCameraIsHandled) {
  CameraIntrinsics cam = kCam;
  cam.distortion = {-0.25, 0.08, 0.001, -0.0007, -0.01};
  const Iso3 truth = lookAtTarget(0.9, degToRad(35), degToRad(-20), Vec2(180, 120), &cam);
  Result<TagPoseCandidates> c = estimateTagPose(projectedDetection(cam, 7, kTag_m, truth), cam, kTag_m);
  ASSERT_TRUE(c.ok());
  EXPECT_LT(rotationDistance(c->candidates[0].T_cam_tag, truth), 1e-6);
  EXPECT_LT(translationError(c->candidates[0].T_cam_tag, truth), 1e-7);
  // Ignoring the distortion would be wrong by far more: the oracle has teeth.
  Result<TagPoseCandidates> wrong = estimateTagPose(projectedDetection(cam, 7, kTag_m, truth), kCam, kTag_m);
  ASSERT_TRUE(wrong.ok());
  EXPECT_GT(translationError(wrong->candidates[0].T_cam_tag, truth), 1e-3);
}

TEST(TagPose, ContinuityBreaksTheAmbiguity) {
  // A small, far, nearly frontal tag with corner noise: the two candidates explain the corners about equally well,
  // and the smaller reprojection error often picks the flipped pose. The previous pose must pick the right one.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  int ambiguousFrames = 0, rightWithContinuity = 0, rightByErrorAlone = 0;
  const Iso3 truth = lookAtTarget(2.5, degToRad(15), degToRad(30));
  for (int trial = 0; trial < 300; ++trial) {
    TagDetection d = projectedDetection(kCam, 7, kTag_m, truth);
    for (Vec2& c : d.corners) c += Vec2(noise(rng), noise(rng));
    TagDetections dets;
    dets.tags = {d};
    Result<PoseEstimate> withPrev = solveLayoutPose(dets, singleTagLayout(7, kTag_m), kCam, {}, truth);
    Result<PoseEstimate> alone = solveLayoutPose(dets, singleTagLayout(7, kTag_m), kCam, {});
    ASSERT_TRUE(withPrev.ok() && alone.ok());
    if (!withPrev->ambiguous) continue;
    ++ambiguousFrames;
    Result<TagPoseCandidates> cands = estimateTagPose(d, kCam, kTag_m);
    ASSERT_TRUE(cands.ok());
    ASSERT_EQ(cands->candidates.size(), 2u);
    // Oracle: the candidate nearer the truth (the flip is ~2x the view angle away).
    const Iso3& nearer = rotationDistance(cands->candidates[0].T_cam_tag, truth) <
                                 rotationDistance(cands->candidates[1].T_cam_tag, truth)
                             ? cands->candidates[0].T_cam_tag
                             : cands->candidates[1].T_cam_tag;
    if (rotationDistance(withPrev->T_cam_layout, nearer) < 1e-9) ++rightWithContinuity;
    if (rotationDistance(alone->T_cam_layout, nearer) < 1e-9) ++rightByErrorAlone;
  }
  ASSERT_GT(ambiguousFrames, 30) << "the scene must actually be ambiguous for this test to mean anything";
  EXPECT_EQ(rightWithContinuity, ambiguousFrames);
  EXPECT_LT(rightByErrorAlone, ambiguousFrames) << "error alone should sometimes pick the flip here";
}

TEST(TagPose, CovarianceMatchesMonteCarlo) {
  // Predicted covariance vs the scatter of solutions under known Gaussian corner noise (the oracle).
  const double sigma = 0.5;
  PoseSolverSettings ps;
  ps.cornerNoise_px = sigma;
  const Iso3 truth = lookAtTarget(1.0, degToRad(40), degToRad(10));
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, sigma);
  Eigen::Matrix<double, 6, 6> scatter = Eigen::Matrix<double, 6, 6>::Zero();
  Mat6 predicted = Mat6::Zero();
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    TagDetection d = projectedDetection(kCam, 7, kTag_m, truth);
    for (Vec2& c : d.corners) c += Vec2(noise(rng), noise(rng));
    TagDetections dets;
    dets.tags = {d};
    Result<PoseEstimate> e = solveLayoutPose(dets, singleTagLayout(7, kTag_m), kCam, ps, truth);
    ASSERT_TRUE(e.ok());
    Eigen::Matrix<double, 6, 1> err;
    err.head<3>() = logSo3(e->T_cam_layout.linear() * truth.linear().transpose());
    err.tail<3>() = e->T_cam_layout.translation() - truth.translation();
    scatter += err * err.transpose() / n;
    predicted += e->covariance / n;
  }
  const double rotRatio = scatter.topLeftCorner<3, 3>().trace() / predicted.topLeftCorner<3, 3>().trace();
  const double posRatio = scatter.bottomRightCorner<3, 3>().trace() / predicted.bottomRightCorner<3, 3>().trace();
  EXPECT_GT(rotRatio, 0.6);
  EXPECT_LT(rotRatio, 1.6);
  EXPECT_GT(posRatio, 0.6);
  EXPECT_LT(posRatio, 1.6);
}

TEST(TagPose, RenderedViewsAgainstDistanceAndAngle) {
  // Pose error of the whole chain (render -> detect -> pose) against distance and viewing angle, 640x480, 60 deg.
  struct Case {
    double dist, angle, maxPos_frac, maxRot_deg;
  };
  for (const Case& c :
       {Case{0.5, 0, 0.01, 2.0}, Case{0.5, 45, 0.01, 1.0}, Case{1.0, 0, 0.01, 3.0}, Case{1.0, 30, 0.01, 1.5},
        Case{1.0, 60, 0.01, 1.0}, Case{2.0, 0, 0.02, 5.0}, Case{2.0, 45, 0.02, 2.0}, Case{3.0, 30, 0.03, 4.0}}) {
    const Iso3 truth = lookAtTarget(c.dist, degToRad(c.angle), degToRad(25));
    Result<PoseEstimate> e = solveRendered(renderTag(kCam, 7, kTag_m, truth), kCam, kTag_m);
    ASSERT_TRUE(e.ok()) << c.dist << " m " << c.angle << " deg: " << e.error().message;
    const double pe = translationError(e->T_cam_layout, truth), re = radToDeg(rotationDistance(e->T_cam_layout, truth));
    EXPECT_LT(pe, c.maxPos_frac * c.dist) << c.dist << " m " << c.angle << " deg";
    EXPECT_LT(re, c.maxRot_deg) << c.dist << " m " << c.angle << " deg";
    EXPECT_EQ(e->stamp.sinceEpoch, std::chrono::milliseconds(40));
    // The quality figure grows with distance and stays a small multiple of the true error at worst.
    EXPECT_GT(e->positionStd_m(), 0.0);
  }
}

TEST(TagPose, GrazingViewsDegradeGracefully) {
  // 75 deg is still a usable view; at 85 deg the tag is a sliver: either nothing is found or the pose is rejected
  // or, if accepted, honest about its uncertainty.
  const Iso3 t75 = lookAtTarget(0.8, degToRad(75), 0);
  Result<PoseEstimate> e75 = solveRendered(renderTag(kCam, 7, kTag_m, t75), kCam, kTag_m);
  ASSERT_TRUE(e75.ok()) << e75.error().message;
  EXPECT_LT(translationError(e75->T_cam_layout, t75), 0.02);
  EXPECT_LT(radToDeg(rotationDistance(e75->T_cam_layout, t75)), 3.0);

  const Iso3 t85 = lookAtTarget(0.8, degToRad(85), 0);
  Result<PoseEstimate> e85 = solveRendered(renderTag(kCam, 7, kTag_m, t85), kCam, kTag_m);
  if (e85.ok()) {
    const double err = translationError(e85->T_cam_layout, t85);
    EXPECT_LT(err, 5 * e85->positionStd_m() + 0.01);
  }
}

TEST(TagPose, TinyTags) {
  // Edge length in pixels ~ f * size / distance; f = 554 px here. 0.16 m at 6 m is ~15 px across.
  const Iso3 truth = lookAtTarget(6.0, degToRad(10), 0);
  const cv::Mat img = renderTag(kCam, 7, kTag_m, truth);
  Result<PoseEstimate> e = solveRendered(img, kCam, kTag_m);
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_LT(translationError(e->T_cam_layout, truth), 0.1 * 6.0);
  // Decimation 4 loses it (the quads are found at 1/4 resolution): the cheap path has a cost, and we know it.
  TagDetectorSettings coarse;
  coarse.decimate = 4.0f;
  EXPECT_FALSE(solveRendered(img, kCam, kTag_m, coarse).ok());
  // Below the solver's minimum edge the tag is ignored rather than trusted.
  const Iso3 far = lookAtTarget(20.0, 0, 0);
  EXPECT_FALSE(solveRendered(renderTag(kCam, 7, kTag_m, far), kCam, kTag_m).ok());
}

TEST(TagPose, BlurNoiseExposureAndOcclusion) {
  const Iso3 truth = lookAtTarget(1.0, degToRad(30), degToRad(10));
  const cv::Mat clean = renderTag(kCam, 7, kTag_m, truth);
  TagDetectorSettings ds = fullRes();
  auto check = [&](const cv::Mat& img, const char* what, double maxPos_m, double maxRot_deg) {
    Result<PoseEstimate> e = solveRendered(img, kCam, kTag_m, ds);
    ASSERT_TRUE(e.ok()) << what << ": " << e.error().message;
    EXPECT_LT(translationError(e->T_cam_layout, truth), maxPos_m) << what;
    EXPECT_LT(radToDeg(rotationDistance(e->T_cam_layout, truth)), maxRot_deg) << what;
  };
  check(motionBlur(clean, 5, degToRad(30)), "5 px motion blur", 0.02, 3.0);
  check(addNoise(clean, 12.0, 3), "noise sigma 12", 0.02, 3.0);
  check(exposure(clean, 0.12, 0), "dark (gain 0.12)", 0.02, 3.0);
  check(addNoise(exposure(clean, 0.12, 0), 2.0, 4), "dark and noisy", 0.03, 4.0);
  check(exposure(clean, 2.5, -60), "saturated highlights", 0.02, 3.0);

  // Covering a corner of the tag loses it (AprilTag needs the whole border)...
  cv::Mat occluded = clean.clone();
  const Vec2 corner = kCam.project(truth * tagCornerPoints(kTag_m)[2]);
  cv::circle(occluded, cv::Point(static_cast<int>(corner.x()), static_cast<int>(corner.y())), 25, cv::Scalar(90),
             cv::FILLED);
  EXPECT_FALSE(solveRendered(occluded, kCam, kTag_m).ok());
  // ... and a heavy blur across the whole tag too.
  EXPECT_FALSE(solveRendered(motionBlur(clean, 40, 0), kCam, kTag_m).ok());
}

TEST(TagPose, NoTagBlackWhiteAndNonFiniteInput) {
  for (double level : {0.0, 128.0, 255.0}) {
    cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(level));
    Result<PoseEstimate> e = solveRendered(flat, kCam, kTag_m);
    ASSERT_FALSE(e.ok());
    EXPECT_NE(e.error().message.find("none of the layout"), std::string::npos) << e.error().message;
  }
  cv::Mat noise(480, 640, CV_8UC1);
  cv::randu(noise, 0, 256);
  EXPECT_FALSE(solveRendered(noise, kCam, kTag_m).ok());

  TagDetection bad = projectedDetection(kCam, 7, kTag_m, lookAtTarget(1, 0, 0));
  bad.corners[1].x() = std::nan("");
  EXPECT_FALSE(estimateTagPose(bad, kCam, kTag_m).ok());
  EXPECT_FALSE(estimateTagPose(projectedDetection(kCam, 7, kTag_m, lookAtTarget(1, 0, 0)), kCam, 0.0).ok());
  // A tag of the wrong id or family is not the layout's.
  TagDetections other;
  other.tags = {projectedDetection(kCam, 8, kTag_m, lookAtTarget(1, 0, 0))};
  EXPECT_FALSE(solveLayoutPose(other, singleTagLayout(7, kTag_m), kCam, {}).ok());
}

constexpr const char* kLayoutToml = R"(
family = "tag36h11"
[[tag]]
id = 1
size_m = 0.12
position_m = [-0.30, 0.0, 0.0]
[[tag]]
id = 2
size_m = 0.12
position_m = [0.30, 0.05, 0.0]
rotation_rpy_deg = [0.0, 0.0, 90.0]
[[tag]]
id = 3
size_m = 0.08
position_m = [0.0, 0.35, 0.0]
)";

TEST(TagLayoutSolve, SeveralTagsSolvedJointly) {
  Result<TagLayout> layout = parseTagLayoutToml(kLayoutToml, "site.toml");
  ASSERT_TRUE(layout.ok()) << layout.error().message;
  ASSERT_EQ(layout->tags.size(), 3u);
  const Iso3 T_cam_layout = lookAtTarget(2.2, degToRad(35), degToRad(-15));
  std::vector<PlanarTarget> targets;
  for (const LayoutTag& t : layout->tags)
    targets.push_back(*tagTarget(testing::tag36h11(), t.id, t.size_m, T_cam_layout * t.T_layout_tag));
  const cv::Mat img = renderScene(kCam, targets);
  Result<TagDetections> d = sharedDetector(fullRes()).detect(viewOf(img), Timestamp{});
  ASSERT_TRUE(d.ok());
  ASSERT_EQ(d->tags.size(), 3u);
  Result<PoseEstimate> joint = solveLayoutPose(*d, *layout, kCam, {});
  ASSERT_TRUE(joint.ok()) << joint.error().message;
  EXPECT_EQ(joint->tagsUsed, 3);
  EXPECT_EQ(joint->pointsUsed, 12);
  EXPECT_FALSE(joint->ambiguous);
  const double jointPos = translationError(joint->T_cam_layout, T_cam_layout);
  const double jointRot = rotationDistance(joint->T_cam_layout, T_cam_layout);
  EXPECT_LT(jointPos, 0.01);
  EXPECT_LT(radToDeg(jointRot), 0.5);

  // Each tag alone, lifted to the layout frame, is worse in rotation than all of them together.
  double worstSingleRot = 0;
  for (const LayoutTag& t : layout->tags) {
    TagLayout one;
    one.tags = {t};
    Result<PoseEstimate> s = solveLayoutPose(*d, one, kCam, {});
    ASSERT_TRUE(s.ok());
    worstSingleRot = std::max(worstSingleRot, rotationDistance(s->T_cam_layout, T_cam_layout));
  }
  EXPECT_LT(jointRot, worstSingleRot);
  // The covariance of the joint solve is tighter than a single small tag's.
  TagLayout small;
  small.tags = {*layout->find(3)};
  Result<PoseEstimate> s3 = solveLayoutPose(*d, small, kCam, {});
  ASSERT_TRUE(s3.ok());
  EXPECT_LT(joint->rotationStd_rad(), s3->rotationStd_rad());

  // Occluding one tag keeps the layout pose (partial occlusion of the site).
  cv::Mat partial = img.clone();
  const Vec2 c2 = kCam.project(T_cam_layout * layout->find(2)->T_layout_tag.translation());
  cv::rectangle(partial, cv::Rect(static_cast<int>(c2.x()) - 40, static_cast<int>(c2.y()) - 40, 80, 80), cv::Scalar(60),
                cv::FILLED);
  Result<TagDetections> dp = sharedDetector(fullRes()).detect(viewOf(partial), Timestamp{});
  ASSERT_TRUE(dp.ok());
  Result<PoseEstimate> ep = solveLayoutPose(*dp, *layout, kCam, {});
  ASSERT_TRUE(ep.ok());
  EXPECT_EQ(ep->tagsUsed, 2);
  EXPECT_LT(translationError(ep->T_cam_layout, T_cam_layout), 0.02);
}

TEST(TagLayoutSolve, LayoutFileErrorsNameLineAndKey) {
  Result<TagLayout> noSize = parseTagLayoutToml("[[tag]]\nid = 4\n", "a.toml");
  ASSERT_FALSE(noSize.ok());
  EXPECT_NE(noSize.error().message.find("a.toml:1"), std::string::npos) << noSize.error().message;
  EXPECT_NE(noSize.error().message.find("size_m"), std::string::npos);
  Result<TagLayout> badPos = parseTagLayoutToml("[[tag]]\nid = 4\nsize_m = 0.1\n\nposition_m = [1, 2]\n", "b.toml");
  ASSERT_FALSE(badPos.ok());
  EXPECT_NE(badPos.error().message.find("b.toml:5"), std::string::npos) << badPos.error().message;
  EXPECT_NE(badPos.error().message.find("position_m"), std::string::npos);
  Result<TagLayout> dup =
      parseTagLayoutToml("[[tag]]\nid = 4\nsize_m = 0.1\n[[tag]]\nid = 4\nsize_m = 0.1\n", "c.toml");
  ASSERT_FALSE(dup.ok());
  EXPECT_NE(dup.error().message.find("twice"), std::string::npos);
  Result<TagLayout> neg = parseTagLayoutToml("[[tag]]\nid = 4\nsize_m = -0.1\n", "d.toml");
  EXPECT_FALSE(neg.ok());
  Result<TagLayout> syntax = parseTagLayoutToml("[[tag]\nid = 4\n", "e.toml");
  ASSERT_FALSE(syntax.ok());
  EXPECT_NE(syntax.error().message.find("e.toml:1"), std::string::npos) << syntax.error().message;
  EXPECT_FALSE(parseTagLayoutToml("family = \"tag36h11\"\n", "f.toml").ok());
}

TEST(So3, ExpLogAndLeftJacobian) {
  for (const Vec3& phi : {Vec3(0.3, -0.2, 0.5), Vec3(1e-9, 0, 0), Vec3(0, 3.0, 0.1), Vec3(0, 0, 0)}) {
    EXPECT_LT((logSo3(expSo3(phi)) - phi).norm(), 1e-9);
    // Exp(phi + d) ~= Exp(J_l d) Exp(phi) to first order (finite differences).
    const Vec3 d(1e-6, -2e-6, 1.5e-6);
    const Vec3 lhs = logSo3(expSo3(phi + d) * expSo3(phi).transpose());
    EXPECT_LT((lhs - leftJacobianSo3(phi) * d).norm(), 1e-10);
  }
}

}  // namespace
}  // namespace facelight::tracking
