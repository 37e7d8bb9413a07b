#pragma once
// The frame chain of thesis §3.3 ("Light Direction Projection"): front camera → device → world (ENU) → back
// camera, built from the board's mount extrinsics (T_device_front, T_device_back; conventions.hpp: T_a_b maps
// frame-b points into frame a) and the device orientation R_world_device from the AHRS at the frame's timestamp.
//
// Light directions are free vectors: only rotations act on them. Uncertainty is carried as a 3×3 covariance in
// the tangent plane of the direction (rad², rank 2, d·Σ = 0); the scalar `spread` of a DirectionalLight is the
// per-axis 1-σ angle, spread = sqrt(trace Σ / 2), so an isotropic spread σ is Σ = σ²(I − ddᵀ).
//
// Orientation error is modelled as a small rotation in the world frame, R_true = Exp(δθ)·R_est, δθ ~ N(0, Σθ).
// A direction d_w = R d then moves by δd = δθ × d_w, so it gains [d_w]× Σθ [d_w]×ᵀ (first order). Notes:
//  * front → back camera does NOT pass through the orientation: R_back_front = R_back_device·R_device_front, so
//    the face-derived light in the back camera carries no orientation error (projectToBack).
//  * a light known in the world (the astronomical sun, a world-filtered estimate) gains it on the way into the
//    back camera (worldToBack).
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/core/result.hpp"

namespace facelight::geo {

struct DeviceOrientation {
  Quat R_world_device = Quat::Identity();  ///< unit quaternion (|q| = 1 ± 1e-6, else rejected)
  Mat3 covariance_rad2 = Mat3::Zero();     ///< Σθ of the world-frame rotation error, rad²; symmetric PSD
};

/// Orientation covariance of independent tilt (about east and north) and heading (about up) errors, 1-σ radians.
[[nodiscard]] Mat3 orientationCovariance(double tiltSigma, double headingSigma);

struct UncertainDirection {
  Vec3 direction{0, 0, 1};              ///< unit
  Mat3 covariance = Mat3::Zero();       ///< tangent-plane covariance, rad²
  [[nodiscard]] double spread() const;  ///< sqrt(trace/2), radians
};

/// Σ = σ²(I − ddᵀ): the isotropic tangent covariance of a direction with per-axis 1-σ spread `sigma` (radians).
[[nodiscard]] Mat3 isotropicTangentCovariance(const Vec3& direction, double sigma);

/// A LightEstimate re-expressed in another frame, with each light's full tangent covariance alongside.
struct ProjectedLightEstimate {
  LightEstimate estimate;             ///< lights[i].direction/spread and ambient in the target frame
  std::vector<Mat3> lightCovariance;  ///< one per estimate.lights[i], rad²
};

class FrameChain {
 public:
  /// Validates the mounts (orthonormal rotations, det +1, finite) and the orientation (unit quaternion,
  /// symmetric PSD finite covariance). Messages name the offending input.
  [[nodiscard]] static Result<FrameChain> create(const Iso3& T_device_front, const Iso3& T_device_back,
                                                 const DeviceOrientation& orientation);

  [[nodiscard]] const Mat3& R_world_front() const { return R_world_front_; }
  [[nodiscard]] const Mat3& R_world_back() const { return R_world_back_; }
  [[nodiscard]] const Mat3& R_back_front() const { return R_back_front_; }
  [[nodiscard]] const Mat3& orientationCovariance() const { return orientationCov_; }

  /// Front-camera direction (with tangent covariance) into the world frame, adding the orientation error.
  [[nodiscard]] UncertainDirection frontToWorld(const UncertainDirection& front) const;
  /// World direction into the back camera, adding the orientation error (for lights known in the world).
  [[nodiscard]] UncertainDirection worldToBack(const UncertainDirection& world) const;
  /// Front camera straight to the back camera through the device mounts: no orientation error.
  [[nodiscard]] UncertainDirection frontToBack(const UncertainDirection& front) const;

  /// The whole estimate into the world frame (lights + ambient SH rotated, spreads grown by the orientation).
  [[nodiscard]] ProjectedLightEstimate projectToWorld(const LightEstimate& front) const;
  /// The whole estimate into the back camera (through the mounts only).
  [[nodiscard]] ProjectedLightEstimate projectToBack(const LightEstimate& front) const;

 private:
  Mat3 R_world_front_ = Mat3::Identity();
  Mat3 R_world_back_ = Mat3::Identity();
  Mat3 R_back_front_ = Mat3::Identity();
  Mat3 orientationCov_ = Mat3::Zero();
};

/// Rotates 2nd-order real SH (conventions.hpp, CS phase) so that g(s) = f(Rᵀs): the radiance arriving from
/// direction d in the old frame arrives from R·d in the new one. Band 1 is the vector v = (−c₁₁, −c₁₋₁, c₁₀)
/// (f₁(s) = √(3/4π) v·s), rotated as v' = Rv; band 2 is the symmetric traceless form f₂(s) = sᵀQs, rotated as
/// Q' = RQRᵀ (the l = 2 harmonics span exactly the traceless quadratic forms on the sphere). Exact, no recursion.
[[nodiscard]] Sh9 rotateSh9(const Sh9& coefficients, const Mat3& R);
[[nodiscard]] ShRgb rotateShRgb(const ShRgb& sh, const Mat3& R);
/// The whole estimate turned by R (within one frame, or into another without added uncertainty): every light's
/// direction (re-normalised) and the ambient SH; spreads, intensities and everything else kept.
[[nodiscard]] LightEstimate rotateEstimate(const LightEstimate& estimate, const Mat3& R);

}  // namespace facelight::geo
