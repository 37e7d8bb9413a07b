#include "facelight/face/pose.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <string>

namespace facelight::face {
namespace {

bool finite(const Vec2& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

}  // namespace

PinholeIntrinsics PinholeIntrinsics::fromHorizontalFov(int width, int height, double hfov) {
  const double f = 0.5 * width / std::tan(0.5 * hfov);
  return PinholeIntrinsics{f, f, 0.5 * (width - 1), 0.5 * (height - 1)};
}

Status PinholeIntrinsics::validate() const {
  if (!(fx > 0 && fy > 0 && std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy)))
    return makeError("face: camera intrinsics fx=" + std::to_string(fx) + " fy=" + std::to_string(fy) +
                     " are not positive and finite");
  return {};
}

Quat rotationFromYawPitchRoll(double yaw, double pitch, double roll) {
  return Quat(Eigen::AngleAxisd(roll, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitX()) *
              Eigen::AngleAxisd(yaw, Vec3::UnitY()));
}

YawPitchRoll yawPitchRoll(const Quat& q) {
  const Mat3 R = q.normalized().toRotationMatrix();
  YawPitchRoll a;
  a.pitch = std::asin(std::clamp(R(2, 1), -1.0, 1.0));
  if (std::hypot(R(2, 0), R(2, 2)) < 1e-12) {  // gimbal lock: cos(pitch) = 0
    a.yaw = 0;
    a.roll = std::atan2(R(1, 0), R(0, 0));
    return a;
  }
  a.yaw = std::atan2(-R(2, 0), R(2, 2));
  a.roll = std::atan2(-R(0, 1), R(1, 1));
  return a;
}

Result<Quat> shrinkHeadPose(const Quat& R_cam_head, double yawGain, double pitchGain) {
  if (!(yawGain >= 0 && yawGain <= 1) || !(pitchGain >= 0 && pitchGain <= 1))
    return makeError("face: head pose gains must be in [0, 1]");
  if (!R_cam_head.coeffs().allFinite() || !(R_cam_head.norm() > 0)) return makeError("face: head pose is not finite");
  const YawPitchRoll a = yawPitchRoll(R_cam_head);
  return rotationFromYawPitchRoll(yawGain * a.yaw, pitchGain * a.pitch, a.roll);
}

Result<WeakPerspectivePose> solveWeakPerspectivePose(const std::vector<Vec2>& landmarks, const LandmarkTemplate& model,
                                                     const std::vector<double>& weights) {
  const std::size_t n = landmarks.size();
  if (model.points.size() != n || weights.size() != n)
    return makeError("face: weak-perspective pose needs one template point and one weight per landmark, got " +
                     std::to_string(n) + " landmarks, " + std::to_string(model.points.size()) + " points, " +
                     std::to_string(weights.size()) + " weights");
  double wsum = 0;
  Vec3 pc = Vec3::Zero();
  Vec2 qc = Vec2::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(weights[i] >= 0) || !std::isfinite(weights[i]))
      return makeError("face: weak-perspective pose: weight " + std::to_string(i) + " is negative or not finite");
    if (weights[i] == 0) continue;
    if (!finite(landmarks[i]) || !model.points[i].allFinite())
      return makeError("face: weak-perspective pose: landmark or template point " + std::to_string(i) +
                       " is not finite");
    wsum += weights[i];
    pc += weights[i] * model.points[i];
    qc += weights[i] * landmarks[i];
    ++used;
  }
  if (used < 4) return makeError("face: weak-perspective pose needs at least 4 weighted landmarks");
  pc /= wsum;
  qc /= wsum;
  // Affine camera: q − q̄ = M (P − P̄), M = (Σ w q̃ P̃ᵀ)(Σ w P̃ P̃ᵀ)⁻¹.
  Mat3 A = Mat3::Zero();
  Eigen::Matrix<double, 2, 3> B = Eigen::Matrix<double, 2, 3>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (weights[i] == 0) continue;
    const Vec3 p = model.points[i] - pc;
    A += weights[i] * p * p.transpose();
    B += weights[i] * (landmarks[i] - qc) * p.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> spread(A);
  if (!(spread.eigenvalues()(0) > 1e-9 * std::max(1e-300, spread.eigenvalues()(2))))
    return makeError("face: weak-perspective pose: the template's weighted points are coplanar (no depth)");
  const Eigen::Matrix<double, 2, 3> M = B * A.inverse();
  const Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (!(svd.singularValues()(1) > 0)) return makeError("face: weak-perspective pose: the landmarks are degenerate");
  Mat3 R;
  R.topRows<2>() = svd.matrixU() * Eigen::Matrix<double, 2, 3>::Identity() * svd.matrixV().transpose();
  R.row(2) = R.row(0).cross(R.row(1));
  double s = 0.5 * (svd.singularValues()(0) + svd.singularValues()(1));
  Vec2 t = qc - s * (R * pc).head<2>();
  // Gauss–Newton on x = (ω, s, t) with R ← exp([ω]×)·R: ∂(s·(RP)_xy)/∂ω = −s·([RP]×)_xy, ∂/∂s = (RP)_xy.
  auto cost = [&](const Mat3& r, double sc, const Vec2& tt) {
    double c = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (weights[i] > 0) c += weights[i] * (sc * (r * model.points[i]).head<2>() + tt - landmarks[i]).squaredNorm();
    return c;
  };
  double c0 = cost(R, s, t);
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> Jtr = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      if (weights[i] == 0) continue;
      const Vec3 rp = R * model.points[i];
      const Vec2 r = s * rp.head<2>() + t - landmarks[i];
      Mat3 cross;
      cross << 0, -rp.z(), rp.y(), rp.z(), 0, -rp.x(), -rp.y(), rp.x(), 0;
      Eigen::Matrix<double, 2, 6> J;
      J.block<2, 3>(0, 0) = -s * cross.topRows<2>();
      J.col(3) = rp.head<2>();
      J.block<2, 2>(0, 4) = Eigen::Matrix2d::Identity();
      JtJ += weights[i] * J.transpose() * J;
      Jtr += weights[i] * J.transpose() * r;
    }
    const Eigen::Matrix<double, 6, 1> dx = -JtJ.ldlt().solve(Jtr);
    if (!dx.allFinite()) break;
    const Vec3 w = dx.head<3>();
    const Mat3 Rn = (w.norm() > 0 ? Mat3(Eigen::AngleAxisd(w.norm(), w.normalized())) : Mat3::Identity()) * R;
    const double sn = s + dx(3);
    const Vec2 tn = t + dx.tail<2>();
    const double c1 = cost(Rn, sn, tn);
    if (!(c1 <= c0)) break;  // Gauss–Newton from the closed-form start: stop at the first step that does not help
    const bool done = c0 - c1 <= 1e-12 * std::max(1.0, c0);
    R = Rn, s = sn, t = tn, c0 = c1;
    if (done) break;
  }
  if (!(s > 0) || !R.allFinite()) return makeError("face: weak-perspective pose: no valid solution");
  WeakPerspectivePose out;
  out.R_cam_head = Quat(R).normalized();
  out.scale = s;
  out.offset = t;
  out.rms_px = std::sqrt(c0 / wsum);
  return out;
}

std::vector<Vec2> templateXY(const LandmarkTemplate& model) {
  std::vector<Vec2> xy;
  xy.reserve(model.points.size());
  for (const Vec3& p : model.points) xy.emplace_back(p.x(), p.y());
  return xy;
}

Result<HeadPose> solveHeadPose(const std::vector<Vec2>& landmarks, const LandmarkTemplate& model,
                               const PinholeIntrinsics& camera) {
  if (Status s = camera.validate(); !s) return s.error();
  if (landmarks.size() != model.points.size())
    return makeError("face: head pose needs one template point per landmark, got " + std::to_string(landmarks.size()) +
                     " landmarks and " + std::to_string(model.points.size()) + " template points");
  if (landmarks.size() < 6)
    return makeError("face: head pose needs at least 6 landmarks, got " + std::to_string(landmarks.size()));
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  obj.reserve(landmarks.size());
  img.reserve(landmarks.size());
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    const Vec3& p = model.points[i];
    if (!finite(landmarks[i]) || !p.allFinite())
      return makeError("face: head pose: landmark or template point " + std::to_string(i) + " is not finite");
    obj.emplace_back(p.x(), p.y(), p.z());
    img.emplace_back(landmarks[i].x(), landmarks[i].y());
  }
  const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  try {
    // EPnP gives a closed-form start; Levenberg–Marquardt then minimises the re-projection error from it.
    if (!cv::solvePnP(obj, img, k, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_EPNP))
      return makeError("face: head pose: EPnP found no solution (degenerate landmarks?)");
    if (!cv::solvePnP(obj, img, k, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE))
      return makeError("face: head pose: iterative PnP did not converge");
  } catch (const cv::Exception& e) {
    return makeError(std::string("face: head pose: OpenCV: ") + e.what());
  }
  cv::Matx33d rcv;
  cv::Rodrigues(rvec, rcv);
  Mat3 r;
  cv::cv2eigen(rcv, r);
  const Vec3 t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  if (!r.allFinite() || !t.allFinite()) return makeError("face: head pose: solution is not finite");

  HeadPose pose;
  pose.R_cam_head = Quat(r).normalized();
  pose.t_cam_head = t;
  double sum2 = 0;
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    const Vec3 pc = r * model.points[i] + t;
    if (pc.z() <= 0)
      return makeError("face: head pose: template point " + std::to_string(i) + " lands behind the camera");
    const Vec2 proj(camera.fx * pc.x() / pc.z() + camera.cx, camera.fy * pc.y() / pc.z() + camera.cy);
    sum2 += (proj - landmarks[i]).squaredNorm();
  }
  pose.rmsReprojection_px = std::sqrt(sum2 / static_cast<double>(landmarks.size()));
  return pose;
}

Vec2 Similarity2::apply(const Vec2& model) const { return scale * (Eigen::Rotation2Dd(roll) * model) + offset; }

Vec2 Similarity2::inverse(const Vec2& image) const { return Eigen::Rotation2Dd(-roll) * (image - offset) / scale; }

Result<Similarity2> fitSimilarity(const std::vector<Vec2>& model, const std::vector<Vec2>& image,
                                  std::optional<double> fixedRoll) {
  if (model.size() != image.size())
    return makeError("face: similarity fit needs as many model points as image points, got " +
                     std::to_string(model.size()) + " and " + std::to_string(image.size()));
  if (model.size() < 2)
    return makeError("face: similarity fit needs at least 2 points, got " + std::to_string(model.size()));
  const auto n = static_cast<Eigen::Index>(model.size());
  Eigen::Matrix2Xd src(2, n), dst(2, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!finite(model[k]) || !finite(image[k]))
      return makeError("face: similarity fit: point " + std::to_string(k) + " is not finite");
    src.col(i) = model[k];
    dst.col(i) = image[k];
  }
  const Vec2 ms = src.rowwise().mean();
  const Vec2 md = dst.rowwise().mean();
  const Eigen::Matrix2Xd cs = src.colwise() - ms;
  const Eigen::Matrix2Xd cd = dst.colwise() - md;
  const double var = cs.squaredNorm();
  if (!(var > 1e-12 * (1.0 + ms.squaredNorm())))
    return makeError("face: similarity fit: the model points coincide (no scale or rotation to fit)");

  Similarity2 out;
  if (fixedRoll) {
    // Rotation given: image − md = s R (model − ms) is linear in s.
    const Eigen::Matrix2d rot = Eigen::Rotation2Dd(*fixedRoll).toRotationMatrix();
    out.roll = *fixedRoll;
    out.scale = (rot * cs).cwiseProduct(cd).sum() / var;
  } else {
    // Umeyama 1991 in 2-D: with centred a (model) and b (image), the rotation that maximises Σ b·R a has
    // tan(roll) = Σ (a × b) / Σ (a · b), and the scale is |(Σ a·b, Σ a×b)| / Σ |a|². No reflection can arise.
    const double dot = cs.cwiseProduct(cd).sum();
    const double cross = (cs.row(0).cwiseProduct(cd.row(1)) - cs.row(1).cwiseProduct(cd.row(0))).sum();
    out.roll = std::atan2(cross, dot);
    out.scale = std::hypot(dot, cross) / var;
  }
  if (!(out.scale > 0) || !std::isfinite(out.scale))
    return makeError("face: similarity fit: the image points give no positive scale");
  out.offset = md - out.scale * (Eigen::Rotation2Dd(out.roll) * ms);
  double sum2 = 0;
  for (Eigen::Index i = 0; i < n; ++i) sum2 += (out.apply(src.col(i)) - dst.col(i)).squaredNorm();
  out.rms_px = std::sqrt(sum2 / static_cast<double>(n));
  return out;
}

Result<Similarity2> fitWeightedSimilarity(const std::vector<Vec2>& model, const std::vector<Vec2>& image,
                                          const std::vector<double>& weights, std::optional<double> fixedRoll) {
  if (model.size() != image.size() || model.size() != weights.size())
    return makeError("face: weighted similarity fit needs one model point, image point and weight each, got " +
                     std::to_string(model.size()) + ", " + std::to_string(image.size()) + " and " +
                     std::to_string(weights.size()));
  double wsum = 0;
  Vec2 ms = Vec2::Zero(), md = Vec2::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < model.size(); ++i) {
    const double w = weights[i];
    if (!(w >= 0) || !std::isfinite(w))
      return makeError("face: weighted similarity fit: weight " + std::to_string(i) + " is negative or not finite");
    if (w == 0) continue;
    if (!finite(model[i]) || !finite(image[i]))
      return makeError("face: weighted similarity fit: point " + std::to_string(i) + " is not finite");
    wsum += w;
    ms += w * model[i];
    md += w * image[i];
    ++used;
  }
  if (used < 2) return makeError("face: weighted similarity fit needs at least 2 points with a positive weight");
  ms /= wsum;
  md /= wsum;
  double var = 0, dot = 0, cross = 0;
  for (std::size_t i = 0; i < model.size(); ++i) {
    const double w = weights[i];
    if (w == 0) continue;
    const Vec2 a = model[i] - ms, b = image[i] - md;
    var += w * a.squaredNorm();
    dot += w * a.dot(b);
    cross += w * (a.x() * b.y() - a.y() * b.x());
  }
  if (!(var > 1e-12 * wsum * (1.0 + ms.squaredNorm())))
    return makeError("face: weighted similarity fit: the weighted model points coincide");
  Similarity2 out;
  if (fixedRoll) {  // Σ w (R a)·b = cos θ·Σ w a·b + sin θ·Σ w a×b: linear in the scale
    out.roll = *fixedRoll;
    out.scale = (std::cos(out.roll) * dot + std::sin(out.roll) * cross) / var;
  } else {
    out.roll = std::atan2(cross, dot);
    out.scale = std::hypot(dot, cross) / var;
  }
  if (!(out.scale > 0) || !std::isfinite(out.scale))
    return makeError("face: weighted similarity fit: the image points give no positive scale");
  out.offset = md - out.scale * (Eigen::Rotation2Dd(out.roll) * ms);
  double sum2 = 0;
  for (std::size_t i = 0; i < model.size(); ++i)
    if (weights[i] > 0) sum2 += weights[i] * (out.apply(model[i]) - image[i]).squaredNorm();
  out.rms_px = std::sqrt(sum2 / wsum);
  return out;
}

Result<Similarity2> fitRobustSimilarity(const std::vector<Vec2>& model, const std::vector<Vec2>& image,
                                        const std::vector<double>& weights, double huber_k, int iterations) {
  if (!(huber_k > 0) || !std::isfinite(huber_k))
    return makeError("face: robust similarity fit: the Huber threshold must be positive and finite");
  if (iterations < 1) return makeError("face: robust similarity fit needs at least one re-weighting");
  auto fit = fitWeightedSimilarity(model, image, weights);
  if (!fit) return fit;
  std::vector<double> w(weights.size());
  for (int it = 0; it < iterations; ++it) {
    for (std::size_t i = 0; i < weights.size(); ++i) {
      if (weights[i] == 0) {
        w[i] = 0;
        continue;
      }
      const double r = (fit->apply(model[i]) - image[i]).norm() / fit->scale;
      w[i] = weights[i] * (r <= huber_k ? 1.0 : huber_k / r);
    }
    auto next = fitWeightedSimilarity(model, image, w);
    if (!next) return next;
    const bool converged = std::abs(next->scale - fit->scale) < 1e-9 * fit->scale &&
                           std::abs(next->roll - fit->roll) < 1e-9 && (next->offset - fit->offset).norm() < 1e-7;
    fit = next;
    if (converged) break;
  }
  return fit;
}

Result<Similarity2> fitWeakPerspective(const LandmarkTemplate& model, const std::vector<Vec2>& image,
                                       const Quat& R_cam_head, const std::vector<double>& weights) {
  if (model.points.size() != image.size())
    return makeError("face: weak-perspective fit needs one template point per image point, got " +
                     std::to_string(model.points.size()) + " and " + std::to_string(image.size()));
  const Mat3 R = R_cam_head.normalized().toRotationMatrix();
  if (!R.allFinite()) return makeError("face: weak-perspective fit: the head rotation is not finite");
  // The rotated template's projection, then a similarity with the roll held at 0 (the rotation is all in R).
  std::vector<Vec2> view;
  view.reserve(model.points.size());
  for (const Vec3& p : model.points) view.push_back((R * p).head<2>());
  return fitWeightedSimilarity(view, image, weights, 0.0);
}

}  // namespace facelight::face
