#pragma once
// The user's own face, learnt from frames whose light nobody knows: uncalibrated photometric stereo anchored by the
// mean face.
//
// The shading fit reads each frame through the mean face's normals and albedo; a real face differs (the oracle on
// yaleb-dev: the subject's own photometric-stereo normals instead of the mean's take the median error from 7.1° to
// 5.0°). The unit sees the same face for hours, under lights that move against it as the user turns. From K such
// frames, each with the light the shading fit found (direction l_k, intensity s_k, ambient a_k), every model pixel's
// b = ρ·n is re-solved by least squares, with the mean face as a Gaussian prior:
//
//   b = argmin Σ_k w_k (y_k − b·L_k)² + μ·S·‖b − b̄‖²,   L_k = s_k l_k / (1 − τ),
//   y_k = I_k − ρ (a_k − s_k τ / (1 − τ)),             S = mean_k ‖L_k‖²,
//
// over the samples the current face says are lit (n·l_k > τ, not in the cast shadow of the horizon map), neither
// saturated nor dark; τ is the shading fit's terminator offset (ShadingSettings::terminatorOffset) and ρ the current
// albedo (the |b| in τ|b| and in the ambient, taken from the previous round). w_k is Tukey's biweight on a global MAD
// scale of the residuals (speculars, cast shadows the mean depth misses). Then the lights are re-estimated with the
// new face and the face re-solved: alternating least squares of the bilinear problem I ≈ B·L (the factorisation
// of Hayakawa 1994, with shadows), whose linear ambiguity B → B·A, L → A⁻¹·L is held by the prior — the role the
// template plays in Kemelmacher-Shlizerman & Seitz 2011, "Face reconstruction in the wild". Directions no frame lit
// stay at the mean face (the prior's share grows where the data's shrinks): a user always lit from the same side
// keeps the mean face on the other.
//
// Pure: no I/O, no clocks.
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/light/estimator.hpp"
#include "facelight/light/face_model.hpp"

namespace facelight::light {

/// One frame for the calibration: the frame read on the model's grid (prepareFaceSamples, with the user's shape
/// warp if the estimator reads through one) and what the shading fit found in it, in the head frame.
struct UserFaceFrame {
  FaceSamples samples;
  Vec3 light{0, 0, -1};  ///< unit, head frame
  double intensity = 0;  ///< s: the direct term's coefficient (8-bit levels per unit albedo)
  double ambient = 0;    ///< a: the constant ambient's shading per unit albedo (8-bit levels)
};

struct UserFaceSettings {
  /// μ: the mean face's weight, in frames' worth of lit samples. Measured on yaleb-dev (one face step from 30 frames,
  /// --user-shape 10 --user-pose-gain 0 1): μ = 0.02 / 0.05 / 0.1 / 0.25 / 0.5 give 5.72 / 5.70 / 5.53 / 5.62 / 5.65°
  /// median, 11.02 / 11.10 / 11.04 / 11.03 / 11.35° p90 — flat within the noise below 0.5; 0.25 is the middle of it.
  double prior = 0.25;
  double terminatorOffset = 0.1;  ///< τ, as the shading fit's
  double litMargin = 0.05;        ///< a sample is used where n·l − τ exceeds this (the terminator is uncertain)
  double darkBelow = 4;           ///< 8-bit levels: samples at or below are not used (sensor floor, deep shadow)
  double saturatedAt = 250;       ///< 8-bit levels: samples at or above are not used
  int robustRounds = 2;           ///< Tukey re-weighting rounds after the first solve
  double tukeyC = 4.685;          ///< in units of the MAD scale
  double maxAlbedoChange = 3.0;   ///< |b| is kept within [ρ̄ / this, ρ̄ · this]
  /// Integrate the user's depth from the solved normals (integrateNormals, as the model's), so the cast shadows are
  /// this face's too; false: the model's depth.
  bool integrateDepth = true;
  double maxGradient = 4.0;  ///< as MeanFaceSettings::maxGradient
};

/// The calibration frame of one estimate: its strongest light and constant ambient carried into the head frame
/// (R_cam_headᵀ), with the frame's samples. Errors: the estimate is not valid or has no light.
[[nodiscard]] Result<UserFaceFrame> userFaceFrame(const LightEstimate& estimate, const FaceObservation& face,
                                                  FaceSamples samples);

/// The user's face on the model's grid. Empty: the model's own.
struct UserFace {
  int width = 0, height = 0;
  std::vector<Vec3f> normal;  ///< unit where the model is valid
  std::vector<float> albedo;  ///< in the model's albedo units
  std::vector<float> depth;   ///< model pixels, mean 0 (empty: the model's)
  /// Per pixel, how many lit samples it was solved from (0: the mean face's, unchanged).
  std::vector<std::uint16_t> samples;
  [[nodiscard]] bool empty() const { return normal.empty(); }
};

/// One alternation's face step: every valid model pixel re-solved from the frames (see above). `current` is the
/// face the frames' lights were found with (empty: the model's); the prior is always the model's mean face.
/// `horizon` (may be null) tests the cast shadows (the current face's: the caller's estimator's). Errors: no frames, a
/// frame's samples not on the model's grid, a non-finite or non-unit light, a negative intensity, or bad settings.
[[nodiscard]] Result<UserFace> solveUserFace(const FaceModel& model, const UserFace& current,
                                             const std::vector<UserFaceFrame>& frames, const HorizonMap* horizon,
                                             const UserFaceSettings& s);

}  // namespace facelight::light
