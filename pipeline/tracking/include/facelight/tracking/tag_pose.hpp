#pragma once
// Pose of AprilTags and of a site layout of several tags.
//
// Marker frame (every tag, and a layout's frame when it holds one tag): origin at the tag centre, x right and y up
// as the tag is printed, z out of the tag towards the viewer — a tag lying on the ground has z up. `T_cam_tag`
// maps tag points into the camera frame (OpenCV camera axes, conventions.hpp).
//
// One square tag has two poses that explain its four corners almost equally well (the planar ambiguity,
// Schweighofer & Pinz, PAMI 2006). Both are kept: IPPE (Collins & Bartoli, "Infinitesimal Plane-based Pose
// Estimation", IJCV 2014) gives both in closed form through cv::solvePnPGeneric(SOLVEPNP_IPPE_SQUARE), each is
// refined by Levenberg–Marquardt on the reprojection error, and the choice uses the error ratio and, when the ratio
// is not decisive, the pose closest to the previous one (temporal continuity).
//
// A layout of several tags is solved jointly: every candidate of every visible tag seeds a PnP over ALL visible
// corners, the best seed is refined by LM. The covariance is the Gauss–Newton one, sigma^2 (J^T J)^-1, mapped from
// OpenCV's rotation vector to a rotation perturbation (see PoseEstimate::covariance).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/tracking/camera_model.hpp"
#include "facelight/tracking/tag_detector.hpp"

namespace facelight::tracking {

using Mat6 = Eigen::Matrix<double, 6, 6>;

struct PoseCandidate {
  Iso3 T_cam_tag = Iso3::Identity();
  double reprojRms_px = 0;
};

struct TagPoseCandidates {
  int id = -1;
  std::vector<PoseCandidate> candidates;  ///< 1 or 2, sorted by reprojection error (best first)
  /// error(second) / error(best); large = unambiguous. Infinity with a single candidate.
  double ambiguityRatio = 0;
};

/// Tag corners in the marker frame, in the detector's corner order (tag_detector.hpp).
[[nodiscard]] std::array<Vec3, 4> tagCornerPoints(double tagSize_m);

/// Both IPPE candidates for one detection (lens distortion handled by OpenCV's undistortion of the corners).
[[nodiscard]] Result<TagPoseCandidates> estimateTagPose(const TagDetection& detection, const CameraIntrinsics& camera,
                                                        double tagSize_m);

// ---- site layout ---------------------------------------------------------------------------------------------
struct LayoutTag {
  int id = -1;
  double size_m = 0;                     ///< black-border edge
  Iso3 T_layout_tag = Iso3::Identity();  ///< maps tag points into the layout (site) frame
};

struct TagLayout {
  std::string family = "tag36h11";
  std::vector<LayoutTag> tags;
  [[nodiscard]] const LayoutTag* find(int id) const;
  [[nodiscard]] Status validate() const;  ///< sizes > 0 and finite, ids unique and >= 0, at least one tag
};

/// A layout of one tag whose frame is the layout frame.
[[nodiscard]] TagLayout singleTagLayout(int id, double size_m, std::string family = "tag36h11");

/// Parse a layout file (TOML):
///   family = "tag36h11"
///   [[tag]]
///   id = 0
///   size_m = 0.16
///   position_m = [0.0, 0.0, 0.0]        # tag centre in the layout frame
///   rotation_rpy_deg = [0.0, 0.0, 90.0] # R = Rz(yaw) Ry(pitch) Rx(roll), optional
/// Errors name `sourceName`, the line and the key.
[[nodiscard]] Result<TagLayout> parseTagLayoutToml(std::string_view text, std::string_view sourceName);

struct PoseSolverSettings {
  /// Below this error ratio a single tag's pose is "ambiguous" and the previous pose decides.
  double ambiguityRatio = 3.0;
  /// Floor of the per-coordinate corner noise (px) used in the covariance; the residual estimate is used when larger.
  double cornerNoise_px = 0.3;
  /// Solutions with a larger RMS reprojection error are rejected (a mis-decoded or mislaid tag).
  double maxReprojRms_px = 4.0;
  /// Tags whose shortest image edge is shorter than this are ignored (too small to trust).
  double minTagEdge_px = 6.0;
  [[nodiscard]] Status validate() const;
};

struct PoseEstimate {
  Timestamp stamp;                       ///< the back frame's timestamp
  Iso3 T_cam_layout = Iso3::Identity();  ///< maps layout (marker) points into the camera frame
  /// Covariance of [delta_theta (rad), delta_t (m)] where the true pose is Exp(delta_theta) R, t + delta_t: a
  /// rotation perturbation about the CAMERA axes (left) and a translation in camera coordinates.
  Mat6 covariance = Mat6::Identity();
  double reprojRms_px = 0;
  double ambiguityRatio = 0;  ///< best alternative seed's error / chosen error (inf when only one pose exists)
  bool ambiguous = false;     ///< ratio below settings.ambiguityRatio: the choice relied on continuity
  int tagsUsed = 0;
  int pointsUsed = 0;
  [[nodiscard]] double positionStd_m() const { return std::sqrt(covariance.bottomRightCorner<3, 3>().trace()); }
  [[nodiscard]] double rotationStd_rad() const { return std::sqrt(covariance.topLeftCorner<3, 3>().trace()); }
};

/// Solve the layout's pose from one frame's detections. `previous` (the last good T_cam_layout, e.g. the filter's
/// prediction) breaks the planar ambiguity when the reprojection error does not. Errors: no layout tag visible,
/// reprojection too large, degenerate geometry.
[[nodiscard]] Result<PoseEstimate> solveLayoutPose(const TagDetections& detections, const TagLayout& layout,
                                                   const CameraIntrinsics& camera, const PoseSolverSettings& settings,
                                                   const std::optional<Iso3>& previous = std::nullopt);

/// Angle (rad) of the relative rotation between two poses.
[[nodiscard]] double rotationDistance(const Iso3& a, const Iso3& b);
/// SO(3) exponential and logarithm (rotation vectors), and the left Jacobian J_l(phi) with
/// Exp(phi + d) ~= Exp(J_l d) Exp(phi) (Barfoot, "State Estimation for Robotics", 2017, eqs. 7.85-7.86).
[[nodiscard]] Mat3 expSo3(const Vec3& phi);
[[nodiscard]] Vec3 logSo3(const Mat3& r);
[[nodiscard]] Mat3 leftJacobianSo3(const Vec3& phi);

}  // namespace facelight::tracking
