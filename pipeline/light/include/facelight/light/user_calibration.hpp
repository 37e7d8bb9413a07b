#pragma once
// Per-user calibration of the face's frame. The estimators read the light in the frame of the mean face model; a
// real user's face sits in it rotated by a few degrees (head pitch as the user holds it, face shape): measured on
// yaleb-dev, per-subject biases of up to ±9° in elevation dominate the error. Where the true direction of the same
// light is known for some frames — in the field the sun from the ephemeris (pipeline/geo) and the IMU while the sky is
// clear, on the bench a known lamp — the rotation C that best maps the estimates onto it is Wahba's problem
// (Wahba 1965), solved by SVD (Markley 1988):
//   C = argmin Σ wᵢ ‖rᵢ − C eᵢ‖²  over rotations;  B = Σ wᵢ rᵢ eᵢᵀ + λ I,  B = U S Vᵀ,  C = U diag(1, 1, det U det V)
//   Vᵀ
// λ is a prior towards the identity (λ pair-equivalents of "no correction"), so one or two pairs give a cautious,
// well-defined answer (one pair alone leaves the roll about it free: the prior picks the smallest rotation). Pairs
// whose residual is far beyond the rest (a bad estimate, a cloud) are down-weighted by Tukey's biweight, re-solved.
//
// Pairs are in the head frame (estimate before R_cam_head, reference rotated by R_cam_headᵀ), so the correction
// holds as the head turns: corrected camera direction = R_cam_head · C · l_head. Pure; not thread-safe per instance.
#include <vector>

#include "facelight/core/conventions.hpp"

namespace facelight::light {

struct UserCalibrationSettings {
  double prior = 0.2;              ///< λ, in pair-equivalents of weight
  double outlierScale_deg = 15.0;  ///< Tukey's c for the angular residuals
  int robustRounds = 2;
};

class UserCalibration {
 public:
  explicit UserCalibration(UserCalibrationSettings s = {}) : s_(s) {}
  /// Adds one pair of unit (or any non-zero, finite) directions; others are ignored and return false.
  bool add(const Vec3& estimated, const Vec3& reference, double weight = 1.0);
  [[nodiscard]] std::size_t count() const { return pairs_.size(); }
  /// The correction C (identity without pairs).
  [[nodiscard]] Mat3 rotation() const;
  [[nodiscard]] Vec3 apply(const Vec3& estimated) const { return rotation() * estimated; }
  /// Angle of C, degrees.
  [[nodiscard]] double angle_deg() const;
  void clear() { pairs_.clear(); }

 private:
  struct Pair {
    Vec3 e, r;
    double w;
  };
  UserCalibrationSettings s_;
  std::vector<Pair> pairs_;
};

/// The rotation nearest a 3×3 in the Frobenius norm, U diag(1, 1, det UVᵀ) Vᵀ (Wahba's problem by SVD; Markley
/// 1988); the identity for a zero or non-finite matrix.
[[nodiscard]] Mat3 nearestRotation(const Mat3& b);

/// Wahba's rotation for weighted pairs plus λ·I (exposed for tests).
[[nodiscard]] Mat3 wahbaRotation(const std::vector<Vec3>& estimated, const std::vector<Vec3>& reference,
                                 const std::vector<double>& weights, double prior);

}  // namespace facelight::light
