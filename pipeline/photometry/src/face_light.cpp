#include "facelight/photometry/face_light.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace facelight::photometry {

Status AlbedoPrior::validate() const {
  if (!std::isfinite(mean) || mean <= 0 || mean > 1)
    return makeError("albedo prior mean " + std::to_string(mean) + " is not in (0, 1]: no light follows from it");
  if (!std::isfinite(sigma) || sigma < 0 || sigma >= mean)
    return makeError("albedo prior sigma " + std::to_string(sigma) + " is not in [0, mean)");
  return {};
}

Status SkinColourPrior::validate() const {
  if (!tint.allFinite() || tint.minCoeff() <= 0) return makeError("skin tint must be finite and > 0 in every channel");
  if (!std::isfinite(sigmaLogRedBlue) || sigmaLogRedBlue < 0 || sigmaLogRedBlue > 1)
    return makeError("skin colour sigma " + std::to_string(sigmaLogRedBlue) + " is not in [0, 1]");
  return {};
}

Result<Vec3> lightColourFromFace(const Vec3& faceBalanced, const WhiteBalanceGains& wb, const SkinColourPrior& skin,
                                 double tiltLogRedBlue) {
  if (Status s = skin.validate(); !s) return s.error();
  if (!faceBalanced.allFinite() || faceBalanced.minCoeff() < 0 || faceBalanced.maxCoeff() <= 0)
    return makeError("the face's colour must be finite, ≥ 0 and not black");
  if (!std::isfinite(tiltLogRedBlue)) return makeError("the skin tilt must be finite");
  auto raw = removeWhiteBalance(faceBalanced, wb);
  if (!raw) return raw.error();
  const Vec3 tint = skin.tint.cwiseProduct(Vec3(std::exp(tiltLogRedBlue / 2), 1.0, std::exp(-tiltLogRedBlue / 2)));
  const Vec3 light = raw->cwiseQuotient(tint);
  const double y = linearSrgbToXyz(light).y();
  if (!(y > 0)) return makeError("the light's colour has no luminance");
  return Vec3(light / y);
}

namespace {

// CCT of the light behind a face colour, with the 1-σ the skin prior's red/blue spread gives it.
void colourOf(const Vec3& face, const WhiteBalanceGains& wb, const SkinColourPrior& skin, Vec3& rgb, Cct& cct,
              double& sigma_K, std::string& why, const char* what) {
  auto mean = lightColourFromFace(face, wb, skin);
  if (!mean) {
    why += std::string(why.empty() ? "" : "; ") + what + ": " + mean.error().message;
    return;
  }
  rgb = *mean;
  auto c = cctOfCameraRgb_K(rgb.cwiseMax(0.0), {});
  if (!c || !c->inRange) {
    why += std::string(why.empty() ? "" : "; ") + what + ": " + (c ? c->note : c.error().message);
    return;
  }
  cct = *c;
  double lo = c->cct_K, hi = c->cct_K;
  for (double tilt : {-skin.sigmaLogRedBlue, skin.sigmaLogRedBlue}) {
    auto t = lightColourFromFace(face, wb, skin, tilt);
    if (!t) continue;
    if (auto ct = cctOfCameraRgb_K(t->cwiseMax(0.0), {}); ct && ct->cct_K > 0) {
      lo = std::min(lo, ct->cct_K);
      hi = std::max(hi, ct->cct_K);
    }
  }
  sigma_K = (hi - lo) / 2;
}

}  // namespace

double Uncertain::sigma_stops() const {
  if (value == 0) return std::numeric_limits<double>::infinity();
  return std::log2(1 + sigma / std::abs(value));
}

Result<double> intensitySigmaFromResidual(double residualRms, int samples, double rmsRegressor) {
  if (samples < 1) return makeError("no samples");
  if (!std::isfinite(residualRms) || residualRms < 0) return makeError("residual RMS must be finite and ≥ 0");
  if (!std::isfinite(rmsRegressor) || rmsRegressor <= 0) return makeError("regressor RMS must be finite and > 0");
  return residualRms / (std::sqrt(static_cast<double>(samples)) * rmsRegressor);
}

Result<AbsoluteFaceLight> absoluteFaceLight(const FaceShadingFit& fit, const Exposure& e, const SensorCalibration& c,
                                            const AlbedoPrior& prior, const WhiteBalanceGains& wb,
                                            const SkinColourPrior& skin) {
  if (auto s = prior.validate(); !s) return s.error();
  if (auto s = skin.validate(); !s) return s.error();
  if (!std::isfinite(fit.directIntensity) || fit.directIntensity < 0)
    return makeError("direct intensity " + std::to_string(fit.directIntensity) + " must be finite and ≥ 0");
  if (!std::isfinite(fit.directIntensitySigma) || fit.directIntensitySigma < 0 || !std::isfinite(fit.ambientSigma) ||
      fit.ambientSigma < 0)
    return makeError("the fit's sigmas must be finite and ≥ 0");
  for (double v : fit.ambient)
    if (!std::isfinite(v)) return makeError("an ambient SH coefficient is not finite");
  if (!std::isfinite(fit.levelsFullScale) || fit.levelsFullScale <= 0)
    return makeError("the fit's full-scale level must be finite and > 0");
  auto k = signalPerLuminance(e, c);
  if (!k) return k.error();
  const double factor = kPi / (fit.levelsFullScale * *k * prior.mean);
  if (!std::isfinite(factor)) return makeError("π/(F·k·ρ̄) overflows a double (exposure too small)");

  AbsoluteFaceLight out;
  out.albedoRelSigma = prior.sigma / prior.mean;
  const double eDirect = factor * fit.directIntensity;
  const double noiseAbs = factor * fit.directIntensitySigma;
  out.noiseRelSigma = fit.directIntensity > 0
                          ? fit.directIntensitySigma / fit.directIntensity
                          : (fit.directIntensitySigma > 0 ? std::numeric_limits<double>::infinity() : 0.0);
  out.directIlluminance_lux = {eDirect, std::hypot(noiseAbs, eDirect * out.albedoRelSigma)};
  for (std::size_t j = 0; j < 9; ++j) out.ambientLuminance_cdm2[j] = factor * fit.ambient[j];
  const double l00 = out.ambientLuminance_cdm2[0];
  out.ambientL00_cdm2 = {l00, std::hypot(factor * fit.ambientSigma, l00 * out.albedoRelSigma)};
  const double toE = std::sqrt(kPi) / 2;  // π · Y_00 = π/(2√π)
  out.ambientMeanIlluminance_lux = {toE * out.ambientL00_cdm2.value, toE * out.ambientL00_cdm2.sigma};
  out.albedoDominates = out.albedoRelSigma >= out.noiseRelSigma;
  {
    char b[160];
    std::snprintf(b, sizeof b, "%s dominates: albedo %.3g %% vs pixel noise %.3g %% (total %.2f stop, 1-sigma)",
                  out.albedoDominates ? "the albedo prior" : "the pixel noise", 100 * out.albedoRelSigma,
                  100 * out.noiseRelSigma, out.directIlluminance_lux.sigma_stops());
    out.note = b;
  }
  if (fit.colourKnown) {
    if (Status s = wb.validate(); !s) return s.error();
    if (!fit.lightColour.allFinite() || !fit.ambientColour.allFinite())
      return makeError("a fitted colour is not finite");
    colourOf(fit.lightColour, wb, skin, out.directColourRgb, out.directCct, out.directCctSigma_K, out.colourNote,
             "direct light");
    colourOf(fit.ambientColour, wb, skin, out.ambientColourRgb, out.ambientCct, out.ambientCctSigma_K, out.colourNote,
             "ambient");
    if (out.directCct.cct_K > 0 && out.ambientCct.cct_K > 0)
      out.directMinusAmbient_mired = 1e6 / out.directCct.cct_K - 1e6 / out.ambientCct.cct_K;
  } else {
    out.colourNote = "grey front camera: no colour";
  }
  return out;
}

Result<double> toFitLevels(double code, const PixelEncoding& enc, double levelsFullScale) {
  if (!std::isfinite(levelsFullScale) || levelsFullScale <= 0) return makeError("full-scale level must be > 0");
  auto s = linearFromCode(code, enc);
  if (!s) return s.error();
  return levelsFullScale * s->value;
}

}  // namespace facelight::photometry
