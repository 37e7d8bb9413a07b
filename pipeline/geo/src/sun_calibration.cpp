#include "facelight/geo/sun_calibration.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "facelight/geo/frames.hpp"

namespace facelight::geo {
namespace {

Mat3 pitchRotation(double phi) { return Eigen::AngleAxisd(phi, Vec3::UnitX()).toRotationMatrix(); }

}  // namespace

const char* sunCalibrationOutcomeName(SunPitchCalibration::Outcome o) {
  switch (o) {
    case SunPitchCalibration::Outcome::Kept: return "kept";
    case SunPitchCalibration::Outcome::Repeat: return "repeat";
    case SunPitchCalibration::Outcome::SunLow: return "sun-low";
    case SunPitchCalibration::Outcome::NoLight: return "no-light";
    case SunPitchCalibration::Outcome::Diffuse: return "diffuse";
    case SunPitchCalibration::Outcome::TooFar: return "too-far";
    case SunPitchCalibration::Outcome::Invalid: return "invalid";
  }
  return "?";
}

SunPitchCalibration::Outcome SunPitchCalibration::add(const Vec3& headLight, double confidence, bool overcast,
                                                      const Mat3& R_world_head, const Vec3& sunEnu) {
  if (!headLight.allFinite() || !R_world_head.allFinite() || !sunEnu.allFinite() || !(headLight.norm() > 1e-9) ||
      !(sunEnu.norm() > 1e-9) || !std::isfinite(confidence) ||
      (R_world_head * R_world_head.transpose() - Mat3::Identity()).norm() > 1e-6)
    return Outcome::Invalid;
  const Vec3 sun = sunEnu.normalized();
  const double beta = elevationFromEnu(sun);
  if (beta < degToRad(s_.minSunElevation_deg)) return Outcome::SunLow;
  if (overcast) return Outcome::Diffuse;
  if (confidence < s_.minConfidence) return Outcome::NoLight;
  const Vec3 e = headLight.normalized();
  if (std::abs(elevationFromEnu(R_world_head * e) - beta) > degToRad(s_.maxElevationGap_deg)) return Outcome::TooFar;
  const Vec3 sunHead = R_world_head.transpose() * sun;
  if (!pairs_.empty() && angleBetween(pairs_.back().sunHead, sunHead) < degToRad(s_.minDistinct_deg) &&
      angleBetween(pairs_.back().e, e) < degToRad(s_.minDistinct_deg))
    return Outcome::Repeat;
  pairs_.push_back({e, R_world_head, beta, std::min(1.0, confidence), sunHead});
  while (pairs_.size() > s_.maxPairs) pairs_.pop_front();
  solve();
  return Outcome::Kept;
}

void SunPitchCalibration::solve() {
  const double c = degToRad(s_.tukeyC_deg);
  std::vector<double> robust(pairs_.size(), 1.0);
  double phi = 0;
  for (int round = 0; round <= s_.robustRounds; ++round) {
    for (int it = 0; it < 8; ++it) {
      // Gauss–Newton on Σ w r² + λ φ², the residuals nearly linear in φ for the few degrees at stake.
      double h = s_.prior, g = s_.prior * phi;
      const Mat3 rx = pitchRotation(phi);
      for (std::size_t i = 0; i < pairs_.size(); ++i) {
        const Pair& p = pairs_[i];
        const Vec3 he = rx * p.e;
        const Vec3 w = p.R * he;
        const double el = elevationFromEnu(w);
        const double dw = (p.R * Vec3::UnitX().cross(he)).z();
        const double j = dw / std::max(std::cos(el), 1e-6);
        const double wt = p.w * robust[i];
        h += wt * j * j;
        g += wt * j * (el - p.el);
      }
      const double step = g / h;
      phi -= step;
      if (std::abs(step) < 1e-9) break;
    }
    if (round == s_.robustRounds) break;
    const Mat3 rx = pitchRotation(phi);
    for (std::size_t i = 0; i < pairs_.size(); ++i) {
      const double u = (elevationFromEnu(pairs_[i].R * rx * pairs_[i].e) - pairs_[i].el) / c;
      robust[i] = tukeyBiweight(u);
    }
  }
  const double cap = degToRad(s_.maxCorrection_deg);
  pitch_ = std::isfinite(phi) ? std::clamp(phi, -cap, cap) : 0.0;
}

Mat3 SunPitchCalibration::rotation() const { return pitchRotation(pitch_); }

LightEstimate SunPitchCalibration::corrected(const LightEstimate& camera, const Quat& R_cam_head) const {
  if (pairs_.empty()) return camera;
  const Mat3 rch = R_cam_head.normalized().toRotationMatrix();
  return rotateEstimate(camera, rch * rotation() * rch.transpose());
}

void SunPitchCalibration::clear() {
  pairs_.clear();
  pitch_ = 0;
}

}  // namespace facelight::geo
