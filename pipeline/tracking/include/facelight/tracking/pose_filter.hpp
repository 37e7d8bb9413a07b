#pragma once
// Temporal smoothing of the marker pose: a constant-velocity Kalman filter on SE(3) (rotation and translation with
// their rates, an error-state filter with the rotation error a left perturbation about the camera axes, as the
// PoseEstimate covariance). A constant-velocity model has no steady-state lag on steady motion (the velocity is
// part of the state), unlike a low-pass filter; the measurement covariance comes from the solver, so a far or
// grazing tag is trusted less than a near frontal one.
//
// Process model (white-noise acceleration, Bar-Shalom, Li & Kirubarajan, "Estimation with Applications to Tracking
// and Navigation", 2001, §6.2.2): per axis, Q = q [dt^3/3, dt^2/2; dt^2/2, dt]. Rotation propagates as
// R <- Exp(omega dt) R (omega about camera axes); the error-state transition uses the first-order (small omega dt)
// Jacobian.
//
// Outliers: an innovation whose Mahalanobis distance exceeds the gate is not fused; after `resetAfterRejects`
// consecutive rejections the filter re-initialises on the measurement (the marker or the device really moved).
// Timestamps are explicit; a non-increasing one is an error and changes nothing; a gap longer than `maxGap`
// re-initialises.
//
// Threads: one instance per tracking thread (a small state struct with an update step).
#include <Eigen/Core>
#include <optional>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/tracking/tag_pose.hpp"

namespace facelight::tracking {

struct PoseFilterSettings {
  double angularAccelNoise = 0.5;  ///< q for rotation, (rad/s^2)^2 / Hz: how hard the hand may turn the unit
  double linearAccelNoise = 0.05;  ///< q for translation, (m/s^2)^2 / Hz
  double gateChi2 = 22.46;         ///< chi^2(6 dof) at 0.999
  int resetAfterRejects = 3;
  Duration maxGap = std::chrono::milliseconds(500);
  [[nodiscard]] Status validate() const;
};

struct FilteredPose {
  Timestamp stamp;
  Iso3 T_cam_layout = Iso3::Identity();
  Vec3 angularVelocity = Vec3::Zero();  ///< rad/s about camera axes
  Vec3 linearVelocity = Vec3::Zero();   ///< m/s in camera coordinates
  Mat6 covariance = Mat6::Identity();   ///< of [delta_theta, delta_t], as PoseEstimate::covariance
  bool fused = false;                   ///< false when this measurement was gated out (the prediction is returned)
  bool reset = false;                   ///< the filter (re)started on this measurement
};

class PoseFilter {
 public:
  [[nodiscard]] static Result<PoseFilter> create(const PoseFilterSettings& settings);
  /// Fuse one measurement (stamped with its frame). Returns the filtered pose at the measurement's time.
  [[nodiscard]] Result<FilteredPose> update(const PoseEstimate& measurement);
  /// Extrapolate the state to `t` (e.g. the display time) without changing it; nullopt before the first update.
  [[nodiscard]] std::optional<FilteredPose> predict(Timestamp t) const;
  [[nodiscard]] bool initialised() const { return initialised_; }
  void reset() { initialised_ = false; }

 private:
  using Mat12 = Eigen::Matrix<double, 12, 12>;
  explicit PoseFilter(const PoseFilterSettings& s) : settings_(s) {}
  void start(const PoseEstimate& m);
  void propagate(double dt, Mat3& r, Vec3& p, Mat12& cov) const;
  [[nodiscard]] FilteredPose output(bool fused, bool reset) const;

  PoseFilterSettings settings_;
  bool initialised_ = false;
  Timestamp stamp_;
  Mat3 r_ = Mat3::Identity();      // R_cam_layout
  Vec3 p_ = Vec3::Zero();          // t_cam_layout
  Vec3 w_ = Vec3::Zero();          // angular velocity, camera axes
  Vec3 v_ = Vec3::Zero();          // linear velocity
  Mat12 cov_ = Mat12::Identity();  // state order: dtheta, dp, omega, v
  int rejects_ = 0;
};

}  // namespace facelight::tracking
