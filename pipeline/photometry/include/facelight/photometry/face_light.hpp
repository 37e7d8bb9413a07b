#pragma once
// Absolute light from the face (issue 28, front). The shading fit (pipeline/light shading_estimator.hpp) models the
// face's linearised pixel levels as
//
//   I(p) = ρ_rel(p) · ( s · max(n·l, 0) + Σ_j A_l(j) · L_j · Y_j(n) )
//
// with ρ_rel the face model's *relative* albedo (median 1 over the face), s = LightEstimate::lights[0].intensity and
// L_j = LightEstimate::ambient.channel[c][j] (radiance SH), both in the fit's units: levels of the linearised image on
// a `levelsFullScale` (255) scale. A Lambertian face of absolute albedo ρ = ρ_rel · ρ̄ (ρ̄ the median skin's albedo)
// under illuminance E facing the light has luminance ρ E/π, which the camera turns into the relative signal k·ρE/π,
// k = t·g/(N²·C) (exposure.hpp). So, with F = levelsFullScale,
//
//   E_direct = π · s / (F · k · ρ̄)   (lux, on a plane facing the light)
//   L_j,abs  = π · L_j / (F · k · ρ̄)  (cd/m², SH of incident luminance, same basis and frame as the estimate's)
//
// Both scale with 1/ρ̄, so the albedo prior's relative spread σ_ρ/ρ̄ passes into both unchanged (first order); the
// pixel noise adds σ_s/s. The default prior (0.40 ± 0.10) gives 25 % (0.32 stop) from the albedo alone; the fit's
// noise on a face of a few thousand samples is ~1 %: the albedo dominates by ~20×. docs/photometry.md §2.
//
// The fit's levels are linear only if its input linearisation (PrepareSettings::inputGamma) matches the camera's
// response; toFitLevels() gives the linearisation the fit should have been fed.
#include <string>

#include "facelight/core/light_estimate.hpp"
#include "facelight/core/result.hpp"
#include "facelight/photometry/colour.hpp"
#include "facelight/photometry/exposure.hpp"

namespace facelight::photometry {

/// The absolute albedo of the skin at the face model's relative albedo 1 (its median), as a prior over people:
/// luminous diffuse reflectance. 0.40 ± 0.10 covers light to medium skin (≈ 0.3–0.5 in the visible band, e.g. the
/// spectra of Jacquez et al. 1955, J. Appl. Physiol. 8:297, and NIST's set, Cooksey, Allen & Tsai 2019, CIE x046);
/// very dark skin (≈ 0.1–0.2) sits 2–3 σ below: a user's own albedo, once known (a grey card, the marker's cells),
/// replaces the prior. The field-session simulator renders skin at 0.4 (firmware/sim/session.cpp).
struct AlbedoPrior {
  double mean = 0.40;
  double sigma = 0.10;
  [[nodiscard]] Status validate() const;  ///< mean in (0, 1], sigma in [0, mean)
};

/// The skin's colour as a prior over people, in the camera's linear RGB (taken as linear sRGB, as colour.hpp's
/// cctOfCameraRgb_K does): the face's RGB is skin × light per channel, so the light's colour is the face's ÷ `tint`.
/// The mean: light-to-medium skin's reflectance at ~610 / 550 / 465 nm in the ratio 1.30 : 0.93 : 0.75 (Jacquez et
/// al. 1955; the same as the field-session simulator's skin), scaled to Rec. 709 luminance 1. People's skins differ
/// mostly along the melanin axis, which tilts red against blue: `sigmaLogRedBlue` is the 1-σ of ln(R/B) about the
/// mean (0.15: ±16 %, light to medium skin; darker skin sits further out), the CCT's uncertainty follows from it.
struct SkinColourPrior {
  Vec3 tint = Vec3(1.30, 0.93, 0.75) / (0.2126 * 1.30 + 0.7152 * 0.93 + 0.0722 * 0.75);
  double sigmaLogRedBlue = 0.15;
  [[nodiscard]] Status validate() const;  ///< tint finite and > 0, sigma finite in [0, 1]
};

struct Uncertain {
  double value = 0;
  double sigma = 0;                          ///< 1-σ, same unit
  [[nodiscard]] double sigma_stops() const;  ///< log2(1 + σ/|value|): the 1-σ in stops
};

/// What the shading fit gave, in its own units (see the header comment).
struct FaceShadingFit {
  double directIntensity = 0;       ///< s: LightEstimate::lights[0].intensity
  double directIntensitySigma = 0;  ///< its 1-σ from the pixel noise (intensitySigmaFromResidual)
  Sh9 ambient{};                    ///< L_j: one channel of LightEstimate::ambient (the grey fit: channel[1])
  double ambientSigma = 0;          ///< 1-σ of L_00 from the pixel noise
  double levelsFullScale = 255;     ///< F: the fit's level of a full-scale pixel
  Vec3 lightColour{1, 1, 1};        ///< LightEstimate::lightColour (white-balanced camera RGB of the face, relative)
  Vec3 ambientColour{1, 1, 1};      ///< LightEstimate::ambientColour (the same, of the ambient's band 0)
  bool colourKnown = false;
};

/// The fit's 1-σ on a linear coefficient from its residual: σ_res / (√n · rms(ρ·shading)) (least squares with n
/// samples whose regressor has that RMS; the ambient's regressor is ρ·Y_00, the direct light's ρ·max(n·l, 0), ≈ 0.5
/// over a face lit from the front). Errors: n < 1, non-finite or negative inputs, rmsRegressor ≤ 0.
[[nodiscard]] Result<double> intensitySigmaFromResidual(double residualRms, int samples, double rmsRegressor = 0.5);

struct AbsoluteFaceLight {
  Uncertain directIlluminance_lux;       ///< on a plane facing the light
  Sh9 ambientLuminance_cdm2{};           ///< SH of incident luminance, the estimate's frame and basis
  Uncertain ambientL00_cdm2;             ///< its band-0 coefficient with its 1-σ
  Uncertain ambientMeanIlluminance_lux;  ///< π·L_00/(2√π)·… = the illuminance a uniform sky of that mean gives
  double albedoRelSigma = 0;             ///< σ_ρ/ρ̄: the albedo prior's share (relative)
  double noiseRelSigma = 0;              ///< σ_s/s: the pixel noise's share for the direct light (relative)
  bool albedoDominates = true;
  // Colour (a colour camera, fit.colourKnown): the light's own linear RGB (the face's un-white-balanced RGB ÷ the
  // skin's tint), luminance 1, and its CCT with the 1-σ the skin prior's red/blue spread gives it (the CCTs at
  // ln(R/B) ± σ; the pixel noise's share is far smaller on a face's thousands of samples). The sun's and the sky's
  // colours are both divided by the same skin, so their difference in mired is almost free of it
  // (`directMinusAmbient_mired`). cct_K = 0 where the colour is unknown or off the locus (its note says why).
  Vec3 directColourRgb{1, 1, 1};
  Cct directCct;
  double directCctSigma_K = 0;
  Vec3 ambientColourRgb{1, 1, 1};
  Cct ambientCct;
  double ambientCctSigma_K = 0;
  double directMinusAmbient_mired = 0;  ///< 1e6/T_direct − 1e6/T_ambient (both in range)
  std::string colourNote;               ///< why a CCT is missing, or empty
  std::string note;                     ///< "albedo prior dominates: 25 % vs 1.2 % (0.32 stop)"
};

/// Errors: non-finite fit values, a negative direct intensity, F ≤ 0, invalid exposure, calibration or prior (an
/// albedo of 0 has no light), bad WB gains or skin prior.
[[nodiscard]] Result<AbsoluteFaceLight> absoluteFaceLight(const FaceShadingFit& fit, const Exposure& e,
                                                          const SensorCalibration& c, const AlbedoPrior& prior = {},
                                                          const WhiteBalanceGains& wb = {},
                                                          const SkinColourPrior& skin = {});

/// The light's linear RGB (luminance 1) from a face's white-balanced RGB: un-balanced, ÷ the skin's tint tilted by
/// exp(±tiltLogRedBlue/2) on red and blue (0: the prior's mean). Errors: non-finite or not positive, bad gains.
[[nodiscard]] Result<Vec3> lightColourFromFace(const Vec3& faceBalanced, const WhiteBalanceGains& wb,
                                               const SkinColourPrior& skin, double tiltLogRedBlue = 0);

/// The linear level on the fit's F scale of a pixel code (what the fit should read): F · linearFromCode(code).
[[nodiscard]] Result<double> toFitLevels(double code, const PixelEncoding& enc, double levelsFullScale = 255);

}  // namespace facelight::photometry
