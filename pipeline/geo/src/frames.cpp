#include "facelight/geo/frames.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

namespace facelight::geo {
namespace {

Mat3 skew(const Vec3& v) {
  Mat3 s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

Status checkRotation(const Mat3& r, const char* name) {
  if (!r.allFinite()) return makeError(std::string("frames: ") + name + " has a non-finite rotation");
  const double orth = (r * r.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-6)
    return makeError(std::string("frames: ") + name +
                     " rotation is not orthonormal (|RRᵀ − I| = " + std::to_string(orth) + ")");
  if (r.determinant() < 0) return makeError(std::string("frames: ") + name + " rotation is a reflection (det < 0)");
  return {};
}

Status checkCovariance(const Mat3& c, const char* name) {
  if (!c.allFinite()) return makeError(std::string("frames: ") + name + " covariance is not finite");
  if ((c - c.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, c.cwiseAbs().maxCoeff()))
    return makeError(std::string("frames: ") + name + " covariance is not symmetric");
  Eigen::SelfAdjointEigenSolver<Mat3> eig(c, Eigen::EigenvaluesOnly);
  if (eig.eigenvalues().minCoeff() < -1e-15)
    return makeError(std::string("frames: ") + name + " covariance is not positive semi-definite");
  return {};
}

UncertainDirection rotate(const UncertainDirection& in, const Mat3& r) {
  UncertainDirection out;
  out.direction = (r * in.direction).normalized();
  out.covariance = r * in.covariance * r.transpose();
  return out;
}

void addOrientation(UncertainDirection& d, const Mat3& orientationCov) {
  const Mat3 s = skew(d.direction);
  d.covariance += s * orientationCov * s.transpose();
}

// SH constants (conventions.hpp basis, numerics.md §1.1).
constexpr double kC2xy = 1.0925484305920791;  // √(15/π)/2   : Y2,−2 = c xy, Y2,−1 = −c yz, Y2,1 = −c xz
constexpr double kC20 = 0.31539156525252001;  // √(5/π)/4    : Y2,0 = c (3z² − 1) = c (2z² − x² − y²)
constexpr double kC22 = 0.54627421529603954;  // √(15/π)/4   : Y2,2 = c (x² − y²)

}  // namespace

Mat3 orientationCovariance(double tiltSigma, double headingSigma) {
  return Vec3(tiltSigma * tiltSigma, tiltSigma * tiltSigma, headingSigma * headingSigma).asDiagonal();
}

double UncertainDirection::spread() const { return std::sqrt(std::max(0.0, covariance.trace() / 2.0)); }

Mat3 isotropicTangentCovariance(const Vec3& direction, double sigma) {
  const Vec3 d = direction.normalized();
  return sigma * sigma * (Mat3::Identity() - d * d.transpose());
}

Result<FrameChain> FrameChain::create(const Iso3& T_device_front, const Iso3& T_device_back,
                                      const DeviceOrientation& orientation) {
  if (Status s = checkRotation(T_device_front.linear(), "T_device_front"); !s) return s.error();
  if (Status s = checkRotation(T_device_back.linear(), "T_device_back"); !s) return s.error();
  const double n = orientation.R_world_device.norm();
  if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-6)
    return makeError("frames: R_world_device is not a unit quaternion (|q| = " + std::to_string(n) + ")");
  if (Status s = checkCovariance(orientation.covariance_rad2, "orientation"); !s) return s.error();
  FrameChain c;
  const Mat3 rwd = orientation.R_world_device.normalized().toRotationMatrix();
  c.R_world_front_ = rwd * T_device_front.linear();
  c.R_world_back_ = rwd * T_device_back.linear();
  c.R_back_front_ = T_device_back.linear().transpose() * T_device_front.linear();
  c.orientationCov_ = orientation.covariance_rad2;
  return c;
}

UncertainDirection FrameChain::frontToWorld(const UncertainDirection& front) const {
  UncertainDirection w = rotate(front, R_world_front_);
  addOrientation(w, orientationCov_);
  return w;
}

UncertainDirection FrameChain::worldToBack(const UncertainDirection& world) const {
  UncertainDirection w = world;
  addOrientation(w, orientationCov_);  // the error is a world-frame rotation: add it before leaving the world
  return rotate(w, R_world_back_.transpose());
}

UncertainDirection FrameChain::frontToBack(const UncertainDirection& front) const {
  return rotate(front, R_back_front_);
}

namespace {

template <class Map>
ProjectedLightEstimate projectEstimate(const LightEstimate& in, const Mat3& r, Map map) {
  ProjectedLightEstimate out;
  out.estimate = in;
  out.estimate.ambient = rotateShRgb(in.ambient, r);
  for (auto& light : out.estimate.lights) {
    UncertainDirection d;
    d.direction = light.direction.normalized();
    d.covariance = isotropicTangentCovariance(d.direction, light.spread);
    const UncertainDirection p = map(d);
    light.direction = p.direction;
    light.spread = p.spread();
    out.lightCovariance.push_back(p.covariance);
  }
  return out;
}

}  // namespace

ProjectedLightEstimate FrameChain::projectToWorld(const LightEstimate& front) const {
  return projectEstimate(front, R_world_front_, [this](const UncertainDirection& d) { return frontToWorld(d); });
}

ProjectedLightEstimate FrameChain::projectToBack(const LightEstimate& front) const {
  return projectEstimate(front, R_back_front_, [this](const UncertainDirection& d) { return frontToBack(d); });
}

Sh9 rotateSh9(const Sh9& c, const Mat3& r) {
  Sh9 out{};
  out[0] = c[0];
  // Band 1: f₁(s) = c₁,₋₁(−C y) + c₁,₀(C z) + c₁,₁(−C x) = C v·s with v = (−c₁₁, −c₁₋₁, c₁₀).
  const Vec3 v = r * Vec3(-c[3], -c[1], c[2]);
  out[1] = -v.y();
  out[2] = v.z();
  out[3] = -v.x();
  // Band 2 as sᵀQs (Q symmetric, traceless):
  //   Q_xy = c₂,₋₂ C_xy/2, Q_yz = −c₂,₋₁ C_xy/2, Q_xz = −c₂,₁ C_xy/2,
  //   Q_xx = −c₂₀ C₂₀ + c₂₂ C₂₂, Q_yy = −c₂₀ C₂₀ − c₂₂ C₂₂, Q_zz = 2 c₂₀ C₂₀.
  Mat3 q;
  q(0, 1) = q(1, 0) = c[4] * kC2xy / 2;
  q(1, 2) = q(2, 1) = -c[5] * kC2xy / 2;
  q(0, 2) = q(2, 0) = -c[7] * kC2xy / 2;
  q(0, 0) = -c[6] * kC20 + c[8] * kC22;
  q(1, 1) = -c[6] * kC20 - c[8] * kC22;
  q(2, 2) = 2 * c[6] * kC20;
  const Mat3 qr = r * q * r.transpose();
  out[4] = 2 * qr(0, 1) / kC2xy;
  out[5] = -2 * qr(1, 2) / kC2xy;
  out[7] = -2 * qr(0, 2) / kC2xy;
  out[6] = qr(2, 2) / (2 * kC20);
  out[8] = (qr(0, 0) - qr(1, 1)) / (2 * kC22);
  return out;
}

ShRgb rotateShRgb(const ShRgb& sh, const Mat3& r) {
  ShRgb out;
  for (int i = 0; i < 3; ++i) out.channel[i] = rotateSh9(sh.channel[i], r);
  return out;
}

LightEstimate rotateEstimate(const LightEstimate& estimate, const Mat3& r) {
  LightEstimate out = estimate;
  for (auto& l : out.lights) l.direction = (r * l.direction).normalized();
  out.ambient = rotateShRgb(estimate.ambient, r);
  return out;
}

}  // namespace facelight::geo
