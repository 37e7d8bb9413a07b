#include "facelight/light/user_calibration.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace facelight::light {

Mat3 nearestRotation(const Mat3& b) {
  if (!(b.norm() > 0) || !b.allFinite()) return Mat3::Identity();
  const Eigen::JacobiSVD<Mat3> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double d = svd.matrixU().determinant() * svd.matrixV().determinant();
  return svd.matrixU() * Vec3(1, 1, d < 0 ? -1 : 1).asDiagonal() * svd.matrixV().transpose();
}

Mat3 wahbaRotation(const std::vector<Vec3>& estimated, const std::vector<Vec3>& reference,
                   const std::vector<double>& weights, double prior) {
  Mat3 b = std::max(0.0, prior) * Mat3::Identity();
  for (std::size_t i = 0; i < estimated.size() && i < reference.size() && i < weights.size(); ++i)
    b += weights[i] * reference[i] * estimated[i].transpose();
  return nearestRotation(b);
}

bool UserCalibration::add(const Vec3& estimated, const Vec3& reference, double weight) {
  if (!estimated.allFinite() || !reference.allFinite() || !(weight > 0) || !std::isfinite(weight)) return false;
  const double ne = estimated.norm(), nr = reference.norm();
  if (!(ne > 1e-12) || !(nr > 1e-12)) return false;
  pairs_.push_back({estimated / ne, reference / nr, weight});
  return true;
}

Mat3 UserCalibration::rotation() const {
  std::vector<Vec3> e, r;
  std::vector<double> w;
  for (const auto& p : pairs_) e.push_back(p.e), r.push_back(p.r), w.push_back(p.w);
  Mat3 c = wahbaRotation(e, r, w, s_.prior);
  const double cap = degToRad(s_.outlierScale_deg);
  for (int round = 0; round < s_.robustRounds && pairs_.size() > 2; ++round) {
    for (std::size_t i = 0; i < pairs_.size(); ++i) {
      const double u = angleBetween(c * e[i], r[i]) / cap;
      w[i] = pairs_[i].w * tukeyBiweight(u);
    }
    c = wahbaRotation(e, r, w, s_.prior);
  }
  return c;
}

double UserCalibration::angle_deg() const {
  const Mat3 c = rotation();
  return radToDeg(Eigen::AngleAxisd(c).angle());  // accurate near 0, unlike acos of the trace
}

}  // namespace facelight::light
