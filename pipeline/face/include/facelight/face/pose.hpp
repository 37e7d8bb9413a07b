#pragma once
// Head pose from 2-D landmarks: full 3-D rotation against a 3-D landmark template (perspective-n-point), and the
// in-image similarity (scale, roll, offset) that maps the face model's 168x192 crop frame onto the image.
#include <optional>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace facelight::face {

/// 3-D landmark positions in the face-model frame: x right (towards the image's right for a frontal face), y down,
/// z into the head (away from the camera), in pixel units of the model's crop (168x192 for the Yale-B mean face).
/// For the dlib path the 68 iBUG points in iBUG order (0-16 jaw, 17-26 brows, 27-35 nose, 36-47 eyes, 48-67 mouth).
struct LandmarkTemplate {
  std::vector<Vec3> points;
};

/// An approximate built-in template (68 iBUG points; see generic_template.cpp for where the numbers come from). For
/// tests and as a fallback; the face model built by facelight-facemodel supplies the measured one.
[[nodiscard]] const LandmarkTemplate& genericLandmarkTemplate();

/// Pinhole camera without distortion (undistort landmarks before calling if the lens needs it). Pixels.
struct PinholeIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  /// A camera whose horizontal field of view is `hfov` radians, principal point at the image centre.
  [[nodiscard]] static PinholeIntrinsics fromHorizontalFov(int width, int height, double hfov);
  /// The camera assumed when none is given: 60° horizontal field of view (a typical phone/board front camera).
  [[nodiscard]] static PinholeIntrinsics assumed(int width, int height) {
    return fromHorizontalFov(width, height, degToRad(60));
  }
  [[nodiscard]] Status validate() const;
};

struct HeadPose {
  Quat R_cam_head = Quat::Identity();  ///< head (model) frame → camera frame
  Vec3 t_cam_head = Vec3::Zero();      ///< model origin in the camera frame, in the template's units
  double rmsReprojection_px = 0;       ///< RMS distance between the landmarks and the re-projected template
};

/// Perspective-n-point: finds R, t minimising the re-projection error of `model` onto `landmarks` (Levenberg–
/// Marquardt, cv::SOLVEPNP_ITERATIVE, seeded by EPnP: Lepetit, Moreno-Noguer & Fua, IJCV 2009). Needs ≥ 6 finite,
/// corresponding points; rejects a solution with the head behind the camera.
[[nodiscard]] Result<HeadPose> solveHeadPose(const std::vector<Vec2>& landmarks, const LandmarkTemplate& model,
                                             const PinholeIntrinsics& camera);

/// Head pose under the scaled-orthographic (weak-perspective) camera: minimises Σ w_i |s·(R·P_i)_xy + t − q_i|² over
/// R, s, t — the right model when the camera's intrinsics are unknown (a face crop of unknown provenance) or the face
/// is far compared with its depth, and the same mapping FaceObservation uses with poseFromLandmarks. Started from the
/// least-squares affine camera q ≈ M·P + t made a scaled rotation (the nearest 2x3 with orthonormal rows, by SVD;
/// Tomasi & Kanade 1992), then refined by Gauss–Newton on (rotation, s, t). The depth sign is fixed by the
/// template's z, so there is no mirror (Necker) ambiguity unless the template is flat. Needs ≥ 4 points with w > 0
/// (finite; points with w = 0 are ignored and may be non-finite), a template that is not coplanar and weights finite
/// and ≥ 0. Returns R, s, t and the weighted RMS residual in image pixels.
struct WeakPerspectivePose {
  Quat R_cam_head = Quat::Identity();
  double scale = 1;
  Vec2 offset{0, 0};
  double rms_px = 0;
};
[[nodiscard]] Result<WeakPerspectivePose> solveWeakPerspectivePose(const std::vector<Vec2>& landmarks,
                                                                   const LandmarkTemplate& model,
                                                                   const std::vector<double>& weights);

/// Rotation from yaw (about the head's y, down), pitch (about x, right) and roll (about z, forward), radians:
/// R = Rz(roll) · Rx(pitch) · Ry(yaw), each right-handed about its axis of the camera frame (x right, y down,
/// z forward). Used to build test poses and to report them.
[[nodiscard]] Quat rotationFromYawPitchRoll(double yaw, double pitch, double roll);

/// The inverse of rotationFromYawPitchRoll: (yaw, pitch, roll) in radians with pitch in [−π/2, π/2]. From the
/// matrix's third row (−cos p sin y, sin p, cos p cos y) and R01 = −sin r cos p, R11 = cos r cos p; at pitch ±π/2
/// (gimbal lock) yaw is reported 0 and the whole turn about the remaining axis goes to roll.
struct YawPitchRoll {
  double yaw = 0, pitch = 0, roll = 0;
};
[[nodiscard]] YawPitchRoll yawPitchRoll(const Quat& R);

/// A landmark pose shrunk towards frontal: yaw times `yawGain`, pitch times `pitchGain` (each in [0, 1]; roll kept; 0:
/// roll only, 1: as measured). Per axis, the posterior mean of a Gaussian prior about frontal (σ_p) under Gaussian
/// landmark pose noise (σ_n) is this shrinkage with gain σ_p² / (σ_p² + σ_n²): a small gain where the heads in front
/// of the camera hardly turn about that axis compared with how noisy the landmarks measure it (measured on yaleb-dev:
/// facelight-eval yaleb --pose-gain). Errors: a gain outside [0, 1] or a rotation that is not finite.
[[nodiscard]] Result<Quat> shrinkHeadPose(const Quat& R_cam_head, double yawGain, double pitchGain);

/// image = scale · Rot(roll) · model + offset, the convention of FaceObservation (face.hpp).
struct Similarity2 {
  double scale = 1;
  double roll = 0;  ///< radians, image plane, y down (positive turns clockwise on screen)
  Vec2 offset{0, 0};
  double rms_px = 0;  ///< RMS residual of the fit, image pixels
  [[nodiscard]] Vec2 apply(const Vec2& model) const;
  [[nodiscard]] Vec2 inverse(const Vec2& image) const;  ///< image pixels → model pixels
};

/// Least-squares similarity from `model` points to `image` points (Umeyama, PAMI 1991, in its 2-D closed form). With
/// `fixedRoll`, only scale and offset are fitted (linear least squares). Needs ≥ 2 distinct finite points.
[[nodiscard]] Result<Similarity2> fitSimilarity(const std::vector<Vec2>& model, const std::vector<Vec2>& image,
                                                std::optional<double> fixedRoll = std::nullopt);

/// Weighted least-squares similarity: minimises Σ w_i |s R model_i + t − image_i|² (Umeyama 1991 with the centroids
/// and cross-covariance weighted). Weights must be finite and ≥ 0, at least 2 distinct points with w > 0; points with
/// w = 0 are ignored (and may be non-finite). rms_px is the weighted RMS residual. With `fixedRoll`, only scale and
/// offset are fitted.
[[nodiscard]] Result<Similarity2> fitWeightedSimilarity(const std::vector<Vec2>& model, const std::vector<Vec2>& image,
                                                        const std::vector<double>& weights,
                                                        std::optional<double> fixedRoll = std::nullopt);

/// Robust similarity: iteratively re-weighted least squares from the weighted fit, each point's weight times the
/// Huber weight min(1, k / r) of its residual r measured in model units (|image − fit| / scale), so that one badly
/// placed landmark pulls with a bounded force (Huber 1964). `iterations` re-weightings (≥ 1); k > 0, model pixels.
[[nodiscard]] Result<Similarity2> fitRobustSimilarity(const std::vector<Vec2>& model, const std::vector<Vec2>& image,
                                                      const std::vector<double>& weights, double huber_k,
                                                      int iterations = 10);

/// The weak-perspective view of a turned head with its rotation known: minimises Σ w_i |s·(R·P_i)_xy + t − image_i|²
/// over scale s and offset t (linear least squares) — FaceObservation's mapping with poseFromLandmarks (face.hpp).
/// Returns s, t (roll 0: it is in R) and the weighted RMS residual: fitWeightedSimilarity of the rotated template's
/// projection with the roll held at 0, so the same point and weight rules.
[[nodiscard]] Result<Similarity2> fitWeakPerspective(const LandmarkTemplate& model, const std::vector<Vec2>& image,
                                                     const Quat& R_cam_head, const std::vector<double>& weights);

/// The (x, y) of a template's points (its orthographic projection onto the crop plane).
[[nodiscard]] std::vector<Vec2> templateXY(const LandmarkTemplate& model);

}  // namespace facelight::face
