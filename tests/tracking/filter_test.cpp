#include <gtest/gtest.h>

#include <random>

#include "facelight/tracking/marker_tracker.hpp"
#include "facelight/tracking/pose_filter.hpp"
#include "test_scene.hpp"

namespace facelight::tracking {
namespace {

using namespace std::chrono_literals;

Timestamp at(double seconds) { return Timestamp{std::chrono::nanoseconds(static_cast<std::int64_t>(seconds * 1e9))}; }

/// Truth: the marker 1.5 m ahead, turning at `w` rad/s about camera y and sliding at `v` m/s along camera x.
Iso3 truthAt(double t, const Vec3& w, const Vec3& v) {
  Iso3 p = lookAtTarget(1.5, degToRad(30), 0);
  p.linear() = expSo3(w * t) * p.linear();
  p.translation() += v * t;
  return p;
}

PoseEstimate noisyMeasurement(const Iso3& truth, Timestamp t, double rotSigma, double posSigma, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  PoseEstimate m;
  m.stamp = t;
  m.T_cam_layout = truth;
  m.T_cam_layout.linear() = expSo3(rotSigma * Vec3(n(rng), n(rng), n(rng))) * truth.linear();
  m.T_cam_layout.translation() += posSigma * Vec3(n(rng), n(rng), n(rng));
  m.covariance.setZero();
  m.covariance.topLeftCorner<3, 3>() = rotSigma * rotSigma * Mat3::Identity();
  m.covariance.bottomRightCorner<3, 3>() = posSigma * posSigma * Mat3::Identity();
  return m;
}

struct RunStats {
  double rawPos = 0, filtPos = 0, rawRot = 0, filtRot = 0;
  Vec3 meanPosBias = Vec3::Zero();
};

RunStats run(PoseFilter& f, const Vec3& w, const Vec3& v, int frames, double fps, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  RunStats s;
  int counted = 0;
  for (int i = 0; i < frames; ++i) {
    const double t = i / fps;
    const Iso3 truth = truthAt(t, w, v);
    const PoseEstimate m = noisyMeasurement(truth, at(t), degToRad(1.0), 0.004, rng);
    Result<FilteredPose> out = f.update(m);
    EXPECT_TRUE(out.ok());
    if (i < frames / 3) continue;  // converge first
    ++counted;
    s.rawPos += (m.T_cam_layout.translation() - truth.translation()).squaredNorm();
    s.filtPos += (out->T_cam_layout.translation() - truth.translation()).squaredNorm();
    s.rawRot += std::pow(rotationDistance(m.T_cam_layout, truth), 2);
    s.filtRot += std::pow(rotationDistance(out->T_cam_layout, truth), 2);
    s.meanPosBias += out->T_cam_layout.translation() - truth.translation();
  }
  s.rawPos = std::sqrt(s.rawPos / counted);
  s.filtPos = std::sqrt(s.filtPos / counted);
  s.rawRot = std::sqrt(s.rawRot / counted);
  s.filtRot = std::sqrt(s.filtRot / counted);
  s.meanPosBias /= counted;
  return s;
}

TEST(PoseFilter, StaticMarkerJitterIsReduced) {
  Result<PoseFilter> f = PoseFilter::create({});
  ASSERT_TRUE(f.ok());
  const RunStats s = run(*f, Vec3::Zero(), Vec3::Zero(), 300, 30.0, 1);
  // Default tuning (follows a hand's accelerations): a modest reduction, as the steady-state gain predicts
  // (tracking index ~0.3 for 4 mm noise at 30 Hz, Kalata 1984).
  EXPECT_LT(s.filtPos, 0.75 * s.rawPos);
  EXPECT_LT(s.filtRot, 0.75 * s.rawRot);
  // A stiller setting for a unit on a tripod smooths far more.
  PoseFilterSettings still;
  still.linearAccelNoise = 0.001;
  still.angularAccelNoise = 0.01;
  Result<PoseFilter> g = PoseFilter::create(still);
  ASSERT_TRUE(g.ok());
  const RunStats t = run(*g, Vec3::Zero(), Vec3::Zero(), 300, 30.0, 1);
  EXPECT_LT(t.filtPos, 0.55 * t.rawPos);
  EXPECT_LT(t.filtRot, 0.55 * t.rawRot);
}

TEST(PoseFilter, SteadyMotionHasNoLag) {
  // 0.5 m/s and 60 deg/s: a low-pass filter would trail by v * tau; the constant-velocity state does not.
  Result<PoseFilter> f = PoseFilter::create({});
  ASSERT_TRUE(f.ok());
  const Vec3 w(0, degToRad(60), 0), v(0.5, 0, 0);
  const RunStats s = run(*f, w, v, 300, 30.0, 2);
  EXPECT_LT(s.filtPos, s.rawPos);
  EXPECT_LT(s.filtRot, s.rawRot);
  // Lag would show as a bias against the direction of motion: 1 frame of lag is 0.5/30 = 17 mm.
  EXPECT_LT(std::abs(s.meanPosBias.x()), 0.002) << "bias " << s.meanPosBias.transpose();
  // The velocity is estimated.
  std::optional<FilteredPose> p = f->predict(at(300 / 30.0));
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->linearVelocity.x(), 0.5, 0.05);
  EXPECT_NEAR(p->angularVelocity.y(), degToRad(60), degToRad(6));
}

TEST(PoseFilter, PredictExtrapolatesToDisplayTime) {
  Result<PoseFilter> f = PoseFilter::create({});
  ASSERT_TRUE(f.ok());
  const Vec3 w(0, 0, degToRad(30)), v(0, 0.2, 0);
  run(*f, w, v, 120, 30.0, 3);
  const double tLast = 119 / 30.0, tShow = tLast + 0.1;
  std::optional<FilteredPose> p = f->predict(at(tShow));
  std::optional<FilteredPose> hold = f->predict(at(tLast));
  ASSERT_TRUE(p.has_value() && hold.has_value());
  const Iso3 truth = truthAt(tShow, w, v);
  // Holding the last pose is ~20 mm and ~3 deg off; the extrapolation is closer.
  EXPECT_LT((p->T_cam_layout.translation() - truth.translation()).norm(),
            0.75 * (hold->T_cam_layout.translation() - truth.translation()).norm());
  EXPECT_LT(rotationDistance(p->T_cam_layout, truth), 0.75 * rotationDistance(hold->T_cam_layout, truth));
}

TEST(PoseFilter, OutliersAreGatedAndRealJumpsReset) {
  PoseFilterSettings settings;
  settings.resetAfterRejects = 3;
  Result<PoseFilter> f = PoseFilter::create(settings);
  ASSERT_TRUE(f.ok());
  run(*f, Vec3::Zero(), Vec3::Zero(), 60, 30.0, 4);
  std::mt19937_64 rng(5);
  // One wild measurement (a flipped pose, say) is not fused.
  const Iso3 truth = truthAt(0, Vec3::Zero(), Vec3::Zero());
  Iso3 jumped = truth;
  jumped.translation() += Vec3(0.3, 0, 0);
  double t = 60 / 30.0;
  Result<FilteredPose> r1 = f->update(noisyMeasurement(jumped, at(t), 0.01, 0.002, rng));
  ASSERT_TRUE(r1.ok());
  EXPECT_FALSE(r1->fused);
  EXPECT_LT((r1->T_cam_layout.translation() - truth.translation()).norm(), 0.01);
  // The marker really moved: after `resetAfterRejects` consecutive rejections the filter follows.
  Result<FilteredPose> r2 = f->update(noisyMeasurement(jumped, at(t += 1 / 30.0), 0.01, 0.002, rng));
  Result<FilteredPose> r3 = f->update(noisyMeasurement(jumped, at(t += 1 / 30.0), 0.01, 0.002, rng));
  ASSERT_TRUE(r2.ok() && r3.ok());
  EXPECT_TRUE(r3->reset);
  EXPECT_LT((r3->T_cam_layout.translation() - jumped.translation()).norm(), 0.01);
}

TEST(PoseFilter, TimestampsAreChecked) {
  Result<PoseFilter> f = PoseFilter::create({});
  ASSERT_TRUE(f.ok());
  std::mt19937_64 rng(6);
  const Iso3 truth = truthAt(0, Vec3::Zero(), Vec3::Zero());
  ASSERT_TRUE(f->update(noisyMeasurement(truth, at(1.0), 0.01, 0.002, rng)).ok());
  Result<FilteredPose> same = f->update(noisyMeasurement(truth, at(1.0), 0.01, 0.002, rng));
  ASSERT_FALSE(same.ok());
  EXPECT_NE(same.error().message.find("not after"), std::string::npos);
  EXPECT_FALSE(f->update(noisyMeasurement(truth, at(0.5), 0.01, 0.002, rng)).ok());
  // A long gap restarts rather than extrapolating a stale velocity.
  Result<FilteredPose> later = f->update(noisyMeasurement(truth, at(3.0), 0.01, 0.002, rng));
  ASSERT_TRUE(later.ok());
  EXPECT_TRUE(later->reset);
  PoseEstimate nan = noisyMeasurement(truth, at(3.1), 0.01, 0.002, rng);
  nan.T_cam_layout.translation().x() = std::nan("");
  EXPECT_FALSE(f->update(nan).ok());
  PoseFilterSettings bad;
  bad.linearAccelNoise = 0;
  EXPECT_FALSE(PoseFilter::create(bad).ok());
}

TEST(MarkerTracker, RenderedSequenceStampedWithTheFrame) {
  const CameraIntrinsics cam = pinholeFromFov(640, 480, degToRad(60));
  Result<MarkerTracker> tracker = MarkerTracker::create(singleTagLayout(4, 0.16), cam);
  ASSERT_TRUE(tracker.ok()) << tracker.error().message;
  TagDetectorSettings ds;
  ds.decimate = 1.0f;
  AprilTagDetector& det = testing::sharedDetector(ds);
  const Vec3 w(degToRad(20), 0, 0), v(0.1, 0, 0);
  double rawErr = 0, smoothErr = 0;
  for (int i = 0; i < 20; ++i) {
    const double t = 10.0 + i / 30.0;
    const Iso3 truth = truthAt(i / 30.0, w, v);
    const cv::Mat img = testing::renderTag(cam, 4, 0.16, truth, 2);
    Result<TagDetections> d = det.detect(viewOf(img), at(t));
    ASSERT_TRUE(d.ok());
    Result<MarkerPose> p = tracker->track(*d);
    ASSERT_TRUE(p.ok()) << p.error().message;
    EXPECT_EQ(p->stamp, at(t)) << "T_backcam_marker carries the back frame's timestamp";
    EXPECT_TRUE(p->smoothed);
    EXPECT_EQ(p->tagsUsed, 1);
    if (i >= 5) {
      rawErr += (p->T_backcam_marker_raw.translation() - truth.translation()).norm();
      smoothErr += (p->T_backcam_marker.translation() - truth.translation()).norm();
    }
  }
  EXPECT_LT(smoothErr / 15, 0.01);
  EXPECT_LT(rawErr / 15, 0.01);
  // A frame without the tag is an error and leaves the tracker usable.
  cv::Mat empty(480, 640, CV_8UC1, cv::Scalar(128));
  Result<TagDetections> none = det.detect(viewOf(empty), at(11.0));
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(tracker->track(*none).ok());
}

}  // namespace
}  // namespace facelight::tracking
