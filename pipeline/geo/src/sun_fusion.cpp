#include "facelight/geo/sun_fusion.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>

namespace facelight::geo {
namespace {

double wrapPi(double a) {
  double r = std::remainder(a, 2 * kPi);
  if (r <= -kPi) r += 2 * kPi;
  return r;
}

}  // namespace

const char* sunVerdictName(SunVerdict v) {
  switch (v) {
    case SunVerdict::Night: return "night";
    case SunVerdict::Overcast: return "overcast";
    case SunVerdict::Agrees: return "agrees";
    case SunVerdict::OtherLight: return "other-light";
  }
  return "?";
}

SunFusionResult fuseSun(const SunFusionInput& in, const SunFusionSettings& st) {
  SunFusionResult out;
  const Vec3 a = in.astronomical.directionEnu.normalized();
  out.astronomical = a;
  if (!in.astronomical.aboveHorizon) {
    out.verdict = SunVerdict::Night;
    out.reason = "sun below the horizon";
    return out;
  }
  out.hasSunPrior = true;
  const double kappaAstro = 1.0 / (st.astronomicalSigma * st.astronomicalSigma);
  out.priorDirection = a;
  out.priorKappa = kappaAstro;

  const bool faceFinite = in.faceSunWorld.direction.allFinite() && in.faceSunWorld.covariance.allFinite() &&
                          in.faceSunWorld.direction.norm() > 0.5 && std::isfinite(in.faceConfidence);
  if (!in.faceValid || !faceFinite || in.faceOvercast || in.faceConfidence < st.minConfidence) {
    out.verdict = SunVerdict::Overcast;
    out.reason = !in.faceValid || !faceFinite ? "no face light estimate"
                 : in.faceOvercast            ? "the face estimator reports diffuse light"
                                              : "face light confidence below the minimum";
    return out;
  }
  const Vec3 f = in.faceSunWorld.direction.normalized();

  // Tangent basis at the astronomical sun: e_az along increasing azimuth (clockwise seen from above; up × a is
  // −∂a/∂az), e_el towards the zenith.
  const Vec3 up(0, 0, 1);
  Vec3 eAz = up.cross(a);
  if (eAz.norm() < 1e-9) eAz = Vec3(1, 0, 0).cross(a);  // sun at the zenith: any horizontal axis
  eAz = -eAz.normalized();
  const Vec3 eEl = -a.cross(eAz).normalized();
  // Log map of f at a: the tangent vector of length angle(a, f) pointing from a towards f.
  const Vec3 v = f - f.dot(a) * a;
  out.disagreement = angleBetween(a, f);
  const Vec3 r3 = v.norm() > 0 ? Vec3(v.normalized() * out.disagreement) : Vec3::Zero();
  Eigen::Matrix<double, 3, 2> basis;
  basis.col(0) = eAz;
  basis.col(1) = eEl;
  const Eigen::Vector2d r = basis.transpose() * r3;
  const Eigen::Matrix2d s = basis.transpose() * in.faceSunWorld.covariance * basis +
                            st.astronomicalSigma * st.astronomicalSigma * Eigen::Matrix2d::Identity();
  out.mahalanobis2 = r.dot(s.ldlt().solve(r));
  out.health = std::exp(-out.mahalanobis2 / 2);

  out.elevationResidual = elevationFromEnu(f) - elevationFromEnu(a);
  out.elevationSigma = std::sqrt(s(1, 1));
  const double cosElFace = std::cos(elevationFromEnu(f));
  out.headingOffset = wrapPi(azimuthZenithFromEnu(f).azimuth - in.astronomical.azimuth);
  // The azimuth spread of the face sun along its own azimuth tangent (not the astronomical one's).
  Vec3 eAzFace = -up.cross(f);
  eAzFace = eAzFace.norm() > 1e-9 ? Vec3(eAzFace.normalized()) : eAz;
  const double varAz = eAzFace.dot(in.faceSunWorld.covariance * eAzFace) + st.astronomicalSigma * st.astronomicalSigma;
  out.headingOffsetSigma = std::sqrt(varAz) / std::max(cosElFace, 1e-9);
  out.headingObservable = elevationFromEnu(f) < st.maxHeadingElevation && elevationFromEnu(a) < st.maxHeadingElevation;

  const bool elevationDisagrees = out.elevationResidual * out.elevationResidual / s(1, 1) > st.chi2OneDof;
  const bool fullDisagrees = st.headingTrusted && out.mahalanobis2 > st.chi2TwoDof;
  char buf[160];
  if (elevationDisagrees || fullDisagrees) {
    out.headingObservable = false;  // the azimuth offset of another light says nothing about the compass
    const bool confident = in.faceConfidence >= st.confidentDisagreement;
    out.verdict = confident ? SunVerdict::OtherLight : SunVerdict::Overcast;
    std::snprintf(buf, sizeof buf, "face light %.2f° from the sun (elevation %+.2f°, m² %.1f), confidence %.2f",
                  radToDeg(out.disagreement), radToDeg(out.elevationResidual), out.mahalanobis2, in.faceConfidence);
    out.reason = buf;
    return out;
  }
  out.verdict = SunVerdict::Agrees;
  // vMF product. With an untrusted heading, first turn the face sun onto the astronomical azimuth.
  Vec3 fAligned = f;
  if (!st.headingTrusted && out.headingObservable) fAligned = headingCorrection(out.headingOffset) * f;
  const double sigma2Face = std::max(in.faceSunWorld.covariance.trace() / 2, 1e-12);
  const double kappaFace = in.faceConfidence / sigma2Face;
  const Vec3 m = kappaFace * fAligned + kappaAstro * a;
  out.priorKappa = m.norm();
  out.priorDirection = m.normalized();
  std::snprintf(buf, sizeof buf, "face light %.2f° from the sun, heading offset %+.2f° ± %.2f°",
                radToDeg(out.disagreement), radToDeg(out.headingOffset), radToDeg(out.headingOffsetSigma));
  out.reason = buf;
  return out;
}

Result<SunFusionResult> fuseEstimateWithSite(const LightEstimate& front, const FrameChain& chain, const SpaInput& site,
                                             SolarAlgorithm algorithm, const SunFusionSettings& settings) {
  Result<SunPosition> sun = solarPosition(site, algorithm);
  if (!sun) return sun.error();
  SunFusionInput in;
  in.astronomical = *sun;
  in.faceValid = front.valid && !front.lights.empty();
  in.faceOvercast = front.overcast;
  if (in.faceValid) {
    const DirectionalLight& strongest = front.lights.front();
    UncertainDirection d;
    d.direction = strongest.direction.normalized();
    d.covariance = isotropicTangentCovariance(d.direction, strongest.spread);
    in.faceSunWorld = chain.frontToWorld(d);
    in.faceConfidence = strongest.confidence;
  }
  return fuseSun(in, settings);
}

Quat headingCorrection(double headingOffset) {
  // Azimuth is clockwise from north, a rotation about +z (up) by +θ is counter-clockwise seen from above and so
  // lowers every azimuth by θ: rotating by +offset removes the offset.
  return Quat(Eigen::AngleAxisd(headingOffset, Vec3::UnitZ()));
}

void HeadingOffsetEstimator::update(double offset, double sigma) {
  if (!std::isfinite(offset) || !std::isfinite(sigma) || sigma <= 0) return;
  const double w = 1.0 / (sigma * sigma);
  sumCos_ = retain_ * sumCos_ + w * std::cos(offset);
  sumSin_ = retain_ * sumSin_ + w * std::sin(offset);
  weight_ = retain_ * weight_ + w;
}

double HeadingOffsetEstimator::offset() const { return weight_ > 0 ? std::atan2(sumSin_, sumCos_) : 0.0; }

double HeadingOffsetEstimator::sigma() const { return weight_ > 0 ? 1.0 / std::sqrt(weight_) : INFINITY; }

double HeadingOffsetEstimator::resultantLength() const {
  return weight_ > 0 ? std::hypot(sumCos_, sumSin_) / weight_ : 0.0;
}

}  // namespace facelight::geo
