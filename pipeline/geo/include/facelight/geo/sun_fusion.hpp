#pragma once
// Fusion of the face-derived sun (world frame, FrameChain::frontToWorld) with the astronomical sun
// (solarPosition at the site and clock). Pure code: one function per frame plus a small heading-offset state.
//
//  * night: the astronomical sun is below the horizon → there is no direct sunlight, whatever the face shows.
//  * agreement: the residual from the astronomical sun to the face sun in the tangent plane (log map), with
//    covariance Σ_face + σ_astro² I, gives a squared Mahalanobis distance m² (χ² with 2 dof when they agree).
//    The elevation part is independent of the compass (gravity fixes it); the azimuth part is not.
//  * heading check: with the elevation in agreement, the azimuth offset az_face − az_astro estimates the compass
//    (heading) error, with σ_az = σ_⊥ / cos(e) — unobservable near the zenith.
//  * overcast: the face sees no dominant light (low confidence or the estimator's own flag), or a disagreement
//    with only moderate confidence. A confident disagreement is another strong light (reflection, lamp).
//  * prior: the von Mises–Fisher product of the two directions, κ·μ = κ_face μ_face + κ_astro μ_astro, with
//    κ ≈ 1/σ² (the large-κ limit of the vMF on S², per-axis σ; Mardia & Jupp 2000 §9.3.2), κ_face scaled by the
//    estimator's confidence. When they disagree, the prior is the astronomical sun alone.
//  * health: the disagreement angle and exp(−m²/2), the likelihood ratio against perfect agreement.
#include <string>

#include "facelight/core/conventions.hpp"
#include "facelight/geo/frames.hpp"
#include "facelight/geo/solar.hpp"

namespace facelight::geo {

struct SunFusionSettings {
  double minConfidence = 0.3;                 ///< below: the face sees no dominant light
  double confidentDisagreement = 0.6;         ///< at or above, a disagreement is another light, not overcast
  double chi2TwoDof = 9.2103;                 ///< 99 % quantile of χ²(2): full-residual test (heading trusted)
  double chi2OneDof = 6.6349;                 ///< 99 % quantile of χ²(1): elevation-residual test
  double astronomicalSigma = degToRad(0.27);  ///< spread of the astronomical direction: the solar disc radius
  double maxHeadingElevation = degToRad(75);  ///< above it the azimuth offset is not reported as observable
  bool headingTrusted = false;  ///< true once the compass is calibrated: then azimuth disagreement counts too
};

struct SunFusionInput {
  UncertainDirection faceSunWorld;  ///< strongest face light, world frame, with its tangent covariance
  double faceConfidence = 0;        ///< DirectionalLight::confidence
  bool faceOvercast = false;        ///< LightEstimate::overcast
  bool faceValid = true;            ///< LightEstimate::valid && !lights.empty()
  SunPosition astronomical;         ///< from solarPosition()
};

enum class SunVerdict {
  Night,       ///< sun below the horizon: no direct sunlight
  Overcast,    ///< sun above the horizon but not lighting the face
  Agrees,      ///< the face sun is the astronomical sun (up to the heading offset when untrusted)
  OtherLight,  ///< a confident light that is not the sun
};
[[nodiscard]] const char* sunVerdictName(SunVerdict v);

struct SunFusionResult {
  SunVerdict verdict = SunVerdict::Night;
  Vec3 astronomical{0, 0, 1};    ///< the astronomical sun, unit, ENU (as given, also at night)
  double disagreement = 0;       ///< angle face ↔ astronomical, radians (health figure); 0 when not compared
  double mahalanobis2 = 0;       ///< m² of the full residual
  double health = 0;             ///< exp(−m²/2) in [0, 1]; 0 when not compared
  double elevationResidual = 0;  ///< e_face − e_astro, radians
  double elevationSigma = 0;
  bool headingObservable = false;
  double headingOffset = 0;       ///< az_face − az_astro wrapped to (−π, π], radians, clockwise positive
  double headingOffsetSigma = 0;  ///< radians
  bool hasSunPrior = false;       ///< false at night
  Vec3 priorDirection{0, 0, 1};   ///< unit, ENU
  double priorKappa = 0;          ///< vMF concentration, 1/rad²
  std::string reason;             ///< one line for diagnostics
};

[[nodiscard]] SunFusionResult fuseSun(const SunFusionInput& in, const SunFusionSettings& settings = {});

/// The whole per-frame step for a site with a known clock: the estimate's strongest light into the world through
/// `chain`, the astronomical sun for `site` (its utc is the frame's wall-clock time) with `algorithm`, then fuseSun.
/// An estimate without lights is fused as "no face light" (overcast by day, night by night).
[[nodiscard]] Result<SunFusionResult> fuseEstimateWithSite(const LightEstimate& front, const FrameChain& chain,
                                                           const SpaInput& site,
                                                           SolarAlgorithm algorithm = SolarAlgorithm::Fast,
                                                           const SunFusionSettings& settings = {});

/// The world rotation (about up) that removes a heading offset: apply as R_world_device' = R · R_world_device.
[[nodiscard]] Quat headingCorrection(double headingOffset);

/// Running estimate of the compass error from successive heading offsets: inverse-variance weighted circular
/// mean with exponential forgetting (weight × `retain` per update), so a re-mounted or re-calibrated compass is
/// followed. Caller-owned state, no clock.
class HeadingOffsetEstimator {
 public:
  explicit HeadingOffsetEstimator(double retain = 0.99) : retain_(retain) {}
  void update(double offset, double sigma);
  [[nodiscard]] bool hasEstimate() const { return weight_ > 0; }
  [[nodiscard]] double offset() const;           ///< radians, (−π, π]
  [[nodiscard]] double sigma() const;            ///< radians: 1/sqrt(Σw) (large-κ approximation)
  [[nodiscard]] double resultantLength() const;  ///< R̄ in [0, 1]: 1 when every offset agreed

 private:
  double retain_;
  double sumCos_ = 0, sumSin_ = 0, weight_ = 0;
};

}  // namespace facelight::geo
