#include "facelight/tracking/tag_pose.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <set>

namespace facelight::tracking {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Mat3 skew(const Vec3& v) {
  Mat3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

cv::Mat cameraMatrix(const CameraIntrinsics& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, c.skew, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}
cv::Mat distortion(const CameraIntrinsics& c) { return c.distortion.empty() ? cv::Mat() : cv::Mat(c.distortion, true); }

Iso3 isoFromRt(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  Iso3 t = Iso3::Identity();
  t.linear() = expSo3(Vec3(rvec[0], rvec[1], rvec[2]));
  t.translation() = Vec3(tvec[0], tvec[1], tvec[2]);
  return t;
}
void rtFromIso(const Iso3& t, cv::Vec3d& rvec, cv::Vec3d& tvec) {
  const Vec3 r = logSo3(t.linear());
  rvec = cv::Vec3d(r.x(), r.y(), r.z());
  tvec = cv::Vec3d(t.translation().x(), t.translation().y(), t.translation().z());
}

struct Correspondences {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
};

/// RMS over points of the reprojection error |x - pi(T X)| (px), with distortion, via cv::projectPoints.
double reprojRms(const Correspondences& c, const Iso3& T, const CameraIntrinsics& cam) {
  cv::Vec3d r, t;
  rtFromIso(T, r, t);
  std::vector<cv::Point2d> proj;
  cv::projectPoints(c.object, r, t, cameraMatrix(cam), distortion(cam), proj);
  double ss = 0;
  for (std::size_t i = 0; i < proj.size(); ++i) {
    const cv::Point2d d = proj[i] - c.image[i];
    ss += d.dot(d);
  }
  return std::sqrt(ss / static_cast<double>(proj.size()));
}

bool inFront(const Correspondences& c, const Iso3& T) {
  for (const cv::Point3d& p : c.object)
    if ((T * Vec3(p.x, p.y, p.z)).z() <= 0) return false;
  return true;
}

Iso3 refineLm(const Correspondences& c, const Iso3& seed, const CameraIntrinsics& cam) {
  cv::Vec3d r, t;
  rtFromIso(seed, r, t);
  cv::Mat rv(r), tv(t);
  cv::solvePnPRefineLM(c.object, c.image, cameraMatrix(cam), distortion(cam), rv, tv,
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-10));
  return isoFromRt(cv::Vec3d(rv), cv::Vec3d(tv));
}

/// Gauss–Newton covariance of [rvec, tvec] from the projection Jacobian, mapped to the left rotation perturbation.
Mat6 poseCovariance(const Correspondences& c, const Iso3& T, const CameraIntrinsics& cam, double rms_px,
                    double noiseFloor_px) {
  cv::Vec3d r, t;
  rtFromIso(T, r, t);
  std::vector<cv::Point2d> proj;
  cv::Mat jac;  // 2N x (6 + 4 + ndist): d(u,v)/d(rvec, tvec, f, c, dist)
  cv::projectPoints(c.object, r, t, cameraMatrix(cam), distortion(cam), proj, jac);
  const int n = static_cast<int>(c.object.size());
  Eigen::MatrixXd j(2 * n, 6);
  for (int i = 0; i < 2 * n; ++i)
    for (int k = 0; k < 6; ++k) j(i, k) = jac.at<double>(i, k);
  // sigma^2: the residual variance per coordinate (2N - 6 degrees of freedom) when it exceeds the floor.
  const int dof = 2 * n - 6;
  const double residualVar = dof > 0 ? rms_px * rms_px * (2.0 * n) / (2.0 * dof) : 0.0;
  const double sigma2 = std::max(residualVar, noiseFloor_px * noiseFloor_px);
  const Mat6 info = j.transpose() * j;
  Mat6 covRt = sigma2 * info.completeOrthogonalDecomposition().pseudoInverse();
  // d theta = J_l(rvec) d rvec (Barfoot 2017, eq. 7.86): rotate the rotation block and the cross terms.
  Mat6 a = Mat6::Identity();
  a.topLeftCorner<3, 3>() = leftJacobianSo3(Vec3(r[0], r[1], r[2]));
  Mat6 cov = a * covRt * a.transpose();
  return 0.5 * (cov + cov.transpose());
}

}  // namespace

Mat3 expSo3(const Vec3& phi) {
  const double th = phi.norm();
  if (th < 1e-12) return Mat3::Identity() + skew(phi);
  return Eigen::AngleAxisd(th, phi / th).toRotationMatrix();
}

Vec3 logSo3(const Mat3& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle();
}

Mat3 leftJacobianSo3(const Vec3& phi) {
  const double th = phi.norm();
  const Mat3 s = skew(phi);
  if (th < 1e-6) return Mat3::Identity() + 0.5 * s + s * s / 6.0;
  const double th2 = th * th;
  return Mat3::Identity() + (1 - std::cos(th)) / th2 * s + (th - std::sin(th)) / (th2 * th) * s * s;
}

double rotationDistance(const Iso3& a, const Iso3& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

std::array<Vec3, 4> tagCornerPoints(double s) {
  const double h = 0.5 * s;
  return {Vec3(-h, -h, 0), Vec3(h, -h, 0), Vec3(h, h, 0), Vec3(-h, h, 0)};
}

Result<TagPoseCandidates> estimateTagPose(const TagDetection& det, const CameraIntrinsics& cam, double tagSize_m) {
  if (!(tagSize_m > 0) || !std::isfinite(tagSize_m))
    return makeError("tag pose: tag size " + std::to_string(tagSize_m) + " m must be positive");
  if (Status s = cam.validate(); !s) return s.error();
  for (const Vec2& c : det.corners)
    if (!c.allFinite()) return makeError("tag pose: tag " + std::to_string(det.id) + " has a non-finite corner");
  // SOLVEPNP_IPPE_SQUARE wants the object points (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2): our corners
  // 3, 2, 1, 0.
  const std::array<Vec3, 4> obj = tagCornerPoints(tagSize_m);
  Correspondences c;
  for (int i : {3, 2, 1, 0}) {
    const auto k = static_cast<std::size_t>(i);
    c.object.emplace_back(obj[k].x(), obj[k].y(), obj[k].z());
    c.image.emplace_back(det.corners[k].x(), det.corners[k].y());
  }
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    cv::solvePnPGeneric(c.object, c.image, cameraMatrix(cam), distortion(cam), rvecs, tvecs, false,
                        cv::SOLVEPNP_IPPE_SQUARE);
  } catch (const cv::Exception& e) {
    return makeError("tag pose: tag " + std::to_string(det.id) + ": IPPE failed: " + e.msg);
  }
  TagPoseCandidates out;
  out.id = det.id;
  std::vector<Iso3> raw;
  for (std::size_t i = 0; i < rvecs.size(); ++i) {
    // OpenCV 4.6's IPPE_SQUARE breaks down for an exactly frontal view (both solutions coincide and it returns
    // rotation vectors of norm ~1e7 with tens of px of error): such output is not a pose.
    const cv::Vec3d r(rvecs[i]);
    if (!(cv::norm(r) < 4 * kPi)) continue;
    const Iso3 t = isoFromRt(r, cv::Vec3d(tvecs[i]));
    if (t.matrix().allFinite() && inFront(c, t)) raw.push_back(t);
  }
  if (raw.empty()) {
    // Fallback: OpenCV's iterative planar PnP (homography initialisation + LM), and the ambiguity's other pose
    // built by reflecting the tag normal about the line of sight (Schweighofer & Pinz 2006, §3: the two minima are
    // mirror images about the viewing ray), refined below like IPPE's.
    cv::Mat rv, tv;
    try {
      if (!cv::solvePnP(c.object, c.image, cameraMatrix(cam), distortion(cam), rv, tv, false, cv::SOLVEPNP_ITERATIVE))
        return makeError("tag pose: tag " + std::to_string(det.id) + ": PnP failed");
    } catch (const cv::Exception& e) {
      return makeError("tag pose: tag " + std::to_string(det.id) + ": PnP failed: " + e.msg);
    }
    const Iso3 t = isoFromRt(cv::Vec3d(rv), cv::Vec3d(tv));
    if (!t.matrix().allFinite() || !inFront(c, t))
      return makeError("tag pose: tag " + std::to_string(det.id) + ": no pose with the tag in front of the camera");
    raw.push_back(t);
    const Vec3 d = t.translation().normalized();
    const Vec3 n = t.linear().col(2);
    const Vec3 nFlip = 2 * n.dot(d) * d - n;
    const Vec3 axis = n.cross(nFlip);
    if (axis.norm() > 1e-9) {
      Iso3 f = t;
      f.linear() =
          Eigen::AngleAxisd(std::atan2(axis.norm(), n.dot(nFlip)), axis.normalized()).toRotationMatrix() * t.linear();
      if (inFront(c, f)) raw.push_back(f);
    }
  }
  for (std::size_t i = 0; i < raw.size(); ++i) {
    // LM polishes IPPE's homography-based pose on the true reprojection error; when the second solution is not a
    // local minimum LM slides into the first, which would erase the ambiguity: then the raw IPPE pose is kept.
    Iso3 t = refineLm(c, raw[i], cam);
    const bool slid = raw.size() == 2 && rotationDistance(t, raw[1 - i]) < rotationDistance(t, raw[i]);
    if (slid || !t.matrix().allFinite()) t = raw[i];
    if (!inFront(c, t)) continue;
    out.candidates.push_back({t, reprojRms(c, t, cam)});
  }
  if (out.candidates.empty())
    return makeError("tag pose: tag " + std::to_string(det.id) + ": no pose with the tag in front of the camera");
  std::sort(out.candidates.begin(), out.candidates.end(),
            [](const PoseCandidate& a, const PoseCandidate& b) { return a.reprojRms_px < b.reprojRms_px; });
  out.ambiguityRatio = out.candidates.size() < 2
                           ? kInf
                           : out.candidates[1].reprojRms_px / std::max(out.candidates[0].reprojRms_px, 1e-9);
  return out;
}

const LayoutTag* TagLayout::find(int id) const {
  for (const LayoutTag& t : tags)
    if (t.id == id) return &t;
  return nullptr;
}

Status TagLayout::validate() const {
  if (tags.empty()) return makeError("tag layout: no tags");
  std::set<int> ids;
  for (const LayoutTag& t : tags) {
    if (t.id < 0) return makeError("tag layout: negative tag id " + std::to_string(t.id));
    if (!ids.insert(t.id).second) return makeError("tag layout: tag id " + std::to_string(t.id) + " appears twice");
    if (!(t.size_m > 0) || !std::isfinite(t.size_m))
      return makeError("tag layout: tag " + std::to_string(t.id) + " size " + std::to_string(t.size_m) +
                       " m must be positive");
    if (!t.T_layout_tag.matrix().allFinite())
      return makeError("tag layout: tag " + std::to_string(t.id) + " pose is not finite");
  }
  return {};
}

TagLayout singleTagLayout(int id, double size_m, std::string family) {
  TagLayout l;
  l.family = std::move(family);
  l.tags.push_back({id, size_m, Iso3::Identity()});
  return l;
}

Result<TagLayout> parseTagLayoutToml(std::string_view text, std::string_view source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    return makeError(std::string(source) + ":" + std::to_string(e.source().begin.line) + ": " +
                     std::string(e.description()));
  }
  auto at = [&](const toml::node& n, const std::string& key) {
    return std::string(source) + ":" + std::to_string(n.source().begin.line) + ": key '" + key + "'";
  };
  TagLayout layout;
  if (const toml::node* fam = root.get("family")) {
    if (!fam->is_string()) return makeError(at(*fam, "family") + " must be a string");
    layout.family = fam->value_or(std::string("tag36h11"));
  }
  const toml::array* arr = root["tag"].as_array();
  if (arr == nullptr) return makeError(std::string(source) + ": no [[tag]] entries");
  for (const toml::node& n : *arr) {
    const toml::table* t = n.as_table();
    if (t == nullptr) return makeError(at(n, "tag") + " must be a table ([[tag]])");
    LayoutTag lt;
    const toml::node* id = t->get("id");
    if (id == nullptr || !id->is_integer()) return makeError(at(n, "id") + " is missing or not an integer");
    lt.id = static_cast<int>(id->value_or<std::int64_t>(-1));
    const toml::node* size = t->get("size_m");
    if (size == nullptr || !(size->is_floating_point() || size->is_integer()))
      return makeError(at(n, "size_m") + " is missing or not a number");
    lt.size_m = size->value_or(0.0);
    auto vec3 = [&](const char* key, Vec3& out) -> Status {
      const toml::node* v = t->get(key);
      if (v == nullptr) return {};
      const toml::array* a = v->as_array();
      if (a == nullptr || a->size() != 3) return makeError(at(*v, key) + " must be an array of 3 numbers");
      for (std::size_t i = 0; i < 3; ++i) {
        const toml::node& e = (*a)[i];
        if (!(e.is_floating_point() || e.is_integer())) return makeError(at(*v, key) + " must hold numbers");
        out[static_cast<Eigen::Index>(i)] = e.value_or(0.0);
      }
      return {};
    };
    Vec3 pos = Vec3::Zero(), rpy = Vec3::Zero();
    if (Status s = vec3("position_m", pos); !s) return s.error();
    if (Status s = vec3("rotation_rpy_deg", rpy); !s) return s.error();
    lt.T_layout_tag = Iso3::Identity();
    lt.T_layout_tag.linear() =
        (Eigen::AngleAxisd(degToRad(rpy.z()), Vec3::UnitZ()) * Eigen::AngleAxisd(degToRad(rpy.y()), Vec3::UnitY()) *
         Eigen::AngleAxisd(degToRad(rpy.x()), Vec3::UnitX()))
            .toRotationMatrix();
    lt.T_layout_tag.translation() = pos;
    if (Status s = TagLayout{layout.family, {lt}}.validate(); !s)
      return makeError(at(n, "tag") + ": " + s.error().message);
    layout.tags.push_back(lt);
  }
  if (Status s = layout.validate(); !s) return makeError(std::string(source) + ": " + s.error().message);
  return layout;
}

Status PoseSolverSettings::validate() const {
  if (!(ambiguityRatio >= 1) || !std::isfinite(ambiguityRatio))
    return makeError("pose solver: ambiguity ratio must be >= 1");
  if (!(cornerNoise_px > 0) || !std::isfinite(cornerNoise_px))
    return makeError("pose solver: corner noise must be > 0 px");
  if (!(maxReprojRms_px > 0)) return makeError("pose solver: max reprojection error must be > 0 px");
  if (!(minTagEdge_px >= 0)) return makeError("pose solver: min tag edge must be >= 0 px");
  return {};
}

Result<PoseEstimate> solveLayoutPose(const TagDetections& detections, const TagLayout& layout,
                                     const CameraIntrinsics& camera, const PoseSolverSettings& settings,
                                     const std::optional<Iso3>& previous) {
  if (Status s = settings.validate(); !s) return s.error();
  if (Status s = camera.validate(); !s) return s.error();
  Correspondences all;
  std::vector<Iso3> seeds;  // T_cam_layout candidates
  int tagsUsed = 0;
  std::set<int> seen;
  for (const TagDetection& d : detections.tags) {
    if (d.family != layout.family) continue;
    const LayoutTag* lt = layout.find(d.id);
    if (lt == nullptr) continue;
    if (!seen.insert(d.id).second) continue;  // a second copy of the same id is ambiguous: first (by corner) wins
    double minEdge = kInf;
    for (std::size_t i = 0; i < 4; ++i) minEdge = std::min(minEdge, (d.corners[i] - d.corners[(i + 1) % 4]).norm());
    if (minEdge < settings.minTagEdge_px) continue;
    Result<TagPoseCandidates> cands = estimateTagPose(d, camera, lt->size_m);
    if (!cands) continue;
    const std::array<Vec3, 4> corners = tagCornerPoints(lt->size_m);
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec3 p = lt->T_layout_tag * corners[i];
      all.object.emplace_back(p.x(), p.y(), p.z());
      all.image.emplace_back(d.corners[i].x(), d.corners[i].y());
    }
    for (const PoseCandidate& c : cands->candidates) {
      seeds.push_back(c.T_cam_tag * lt->T_layout_tag.inverse());
    }
    ++tagsUsed;
  }
  if (tagsUsed == 0)
    return makeError("pose solver: none of the layout's " + std::to_string(layout.tags.size()) + " " + layout.family +
                     " tags is visible (" + std::to_string(detections.tags.size()) + " detections)");

  // Score every seed on all corners (refined when there is more than one tag); keep the best and the best
  // seed that is a genuinely different pose (the alternative of the ambiguity).
  struct Scored {
    Iso3 T;
    double rms;
  };
  std::vector<Scored> scored;
  for (const Iso3& s : seeds) {
    const Iso3 t = tagsUsed > 1 ? refineLm(all, s, camera) : s;
    if (!t.matrix().allFinite() || !inFront(all, t)) continue;
    scored.push_back({t, reprojRms(all, t, camera)});
  }
  if (scored.empty()) return makeError("pose solver: no solution puts the tags in front of the camera");
  std::sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.rms < b.rms; });
  constexpr double kSamePose_rad = 0.02;
  const Scored* alternative = nullptr;
  for (const Scored& s : scored)
    if (rotationDistance(s.T, scored[0].T) > kSamePose_rad) {
      alternative = &s;
      break;
    }
  PoseEstimate est;
  est.stamp = detections.stamp;
  est.ambiguityRatio = alternative == nullptr ? kInf : alternative->rms / std::max(scored[0].rms, 1e-9);
  est.ambiguous = est.ambiguityRatio < settings.ambiguityRatio;
  const Scored* chosen = &scored[0];
  if (est.ambiguous && previous.has_value() && alternative != nullptr &&
      rotationDistance(alternative->T, *previous) < rotationDistance(scored[0].T, *previous))
    chosen = alternative;  // temporal continuity decides what the corners cannot
  est.T_cam_layout = chosen->T;
  est.reprojRms_px = chosen->rms;
  est.tagsUsed = tagsUsed;
  est.pointsUsed = static_cast<int>(all.object.size());
  if (est.reprojRms_px > settings.maxReprojRms_px)
    return makeError("pose solver: reprojection error " + std::to_string(est.reprojRms_px) + " px exceeds " +
                     std::to_string(settings.maxReprojRms_px) + " px");
  est.covariance = poseCovariance(all, est.T_cam_layout, camera, est.reprojRms_px, settings.cornerNoise_px);
  if (!est.covariance.allFinite()) return makeError("pose solver: degenerate geometry (covariance not finite)");
  return est;
}

}  // namespace facelight::tracking
