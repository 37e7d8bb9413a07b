#include "facelight/tracking/pose_filter.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace facelight::tracking {
namespace {
constexpr double kInitialAngularVelVar = 1.0;  // (rad/s)^2 before any velocity has been observed
constexpr double kInitialLinearVelVar = 1.0;   // (m/s)^2
}  // namespace

Status PoseFilterSettings::validate() const {
  if (!(angularAccelNoise > 0) || !std::isfinite(angularAccelNoise))
    return makeError("pose filter: angular acceleration noise must be > 0");
  if (!(linearAccelNoise > 0) || !std::isfinite(linearAccelNoise))
    return makeError("pose filter: linear acceleration noise must be > 0");
  if (!(gateChi2 > 0)) return makeError("pose filter: gate must be > 0");
  if (resetAfterRejects < 1) return makeError("pose filter: reset-after-rejects must be >= 1");
  if (maxGap <= Duration::zero()) return makeError("pose filter: max gap must be > 0");
  return {};
}

Result<PoseFilter> PoseFilter::create(const PoseFilterSettings& settings) {
  if (Status s = settings.validate(); !s) return s.error();
  return PoseFilter(settings);
}

void PoseFilter::start(const PoseEstimate& m) {
  initialised_ = true;
  stamp_ = m.stamp;
  r_ = m.T_cam_layout.linear();
  p_ = m.T_cam_layout.translation();
  w_.setZero();
  v_.setZero();
  cov_.setZero();
  cov_.topLeftCorner<6, 6>() = m.covariance;
  cov_.block<3, 3>(6, 6) = kInitialAngularVelVar * Mat3::Identity();
  cov_.block<3, 3>(9, 9) = kInitialLinearVelVar * Mat3::Identity();
  rejects_ = 0;
}

void PoseFilter::propagate(double dt, Mat3& r, Vec3& p, Mat12& cov) const {
  r = expSo3(w_ * dt) * r;
  p = p + v_ * dt;
  Mat12 f = Mat12::Identity();
  f.block<3, 3>(0, 6) = dt * Mat3::Identity();
  f.block<3, 3>(3, 9) = dt * Mat3::Identity();
  Mat12 q = Mat12::Zero();
  const double a = dt * dt * dt / 3.0, b = dt * dt / 2.0;
  const double qr = settings_.angularAccelNoise, qt = settings_.linearAccelNoise;
  q.block<3, 3>(0, 0) = qr * a * Mat3::Identity();
  q.block<3, 3>(0, 6) = q.block<3, 3>(6, 0) = qr * b * Mat3::Identity();
  q.block<3, 3>(6, 6) = qr * dt * Mat3::Identity();
  q.block<3, 3>(3, 3) = qt * a * Mat3::Identity();
  q.block<3, 3>(3, 9) = q.block<3, 3>(9, 3) = qt * b * Mat3::Identity();
  q.block<3, 3>(9, 9) = qt * dt * Mat3::Identity();
  cov = f * cov * f.transpose() + q;
}

FilteredPose PoseFilter::output(bool fused, bool reset) const {
  FilteredPose o;
  o.stamp = stamp_;
  o.T_cam_layout = Iso3::Identity();
  o.T_cam_layout.linear() = r_;
  o.T_cam_layout.translation() = p_;
  o.angularVelocity = w_;
  o.linearVelocity = v_;
  o.covariance = cov_.topLeftCorner<6, 6>();
  o.fused = fused;
  o.reset = reset;
  return o;
}

Result<FilteredPose> PoseFilter::update(const PoseEstimate& m) {
  if (!m.T_cam_layout.matrix().allFinite() || !m.covariance.allFinite())
    return makeError("pose filter: measurement is not finite");
  if (!initialised_ || m.stamp - stamp_ > settings_.maxGap) {
    start(m);
    return output(true, true);
  }
  if (m.stamp <= stamp_)
    return makeError("pose filter: timestamp " + std::to_string(m.stamp.seconds()) + " s is not after the last one (" +
                     std::to_string(stamp_.seconds()) + " s)");
  const double dt = (m.stamp - stamp_).count() * 1e-9;
  Mat3 r = r_;
  Vec3 p = p_;
  Mat12 cov = cov_;
  propagate(dt, r, p, cov);

  Eigen::Matrix<double, 6, 1> z;
  z.head<3>() = logSo3(m.T_cam_layout.linear() * r.transpose());
  z.tail<3>() = m.T_cam_layout.translation() - p;
  const Mat6 s = cov.topLeftCorner<6, 6>() + m.covariance;
  const Eigen::LDLT<Mat6> sl(s);
  const double d2 = z.dot(sl.solve(z));
  if (!(d2 <= settings_.gateChi2)) {
    if (++rejects_ >= settings_.resetAfterRejects) {
      start(m);
      return output(true, true);
    }
    // Keep the prediction as the state at this time so the next frame's dt is right.
    r_ = r;
    p_ = p;
    cov_ = cov;
    stamp_ = m.stamp;
    return output(false, false);
  }
  rejects_ = 0;
  // K = P H^T S^-1 with H = [I6 0].
  const Eigen::Matrix<double, 12, 6> pht = cov.leftCols<6>();
  const Eigen::Matrix<double, 12, 6> k = sl.solve(pht.transpose()).transpose();
  const Eigen::Matrix<double, 12, 1> dx = k * z;
  r_ = expSo3(dx.segment<3>(0)) * r;
  p_ = p + dx.segment<3>(3);
  w_ += dx.segment<3>(6);
  v_ += dx.segment<3>(9);
  Mat12 ikh = Mat12::Identity();
  ikh.leftCols<6>() -= k;
  cov_ = ikh * cov * ikh.transpose() + k * m.covariance * k.transpose();  // Joseph form
  cov_ = 0.5 * (cov_ + cov_.transpose());
  stamp_ = m.stamp;
  return output(true, false);
}

std::optional<FilteredPose> PoseFilter::predict(Timestamp t) const {
  if (!initialised_) return std::nullopt;
  PoseFilter copy = *this;
  const double dt = (t - stamp_).count() * 1e-9;
  if (dt > 0) copy.propagate(dt, copy.r_, copy.p_, copy.cov_);
  copy.stamp_ = t;
  return copy.output(false, false);
}

}  // namespace facelight::tracking
