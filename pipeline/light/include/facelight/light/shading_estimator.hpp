#pragma once
// The physically grounded estimator: a robust fit of directional light(s) plus ambient SH irradiance to the face's
// shading, using the face model's normals, albedo and depth (attached and cast shadows, saturation, head pose):
//
//   I(p) = ρ(p) · ( Σ_k s_k · max(n(p)·l_k − τ, 0)/(1 − τ) · V(p, l_k)  +  Σ_j c_j · B_j(n(p)) )
//
// (Lambert, τ = 0, with the terminator offset τ that real faces show — see ShadingSettings — plus ambient)
// ρ, n: model albedo and normal (rotated by the head pose); V: cast-shadow visibility from the model's horizon map;
// B_j: the ambient basis, real SH of band ≤ ambientOrder in n (Ramamoorthi & Hanrahan 2001: irradiance is
// well captured by bands 0..2). For a fixed direction the model is linear in (s, c), so the fit is a variable
// projection (Golub & Pereyra 1973): an exhaustive coarse search over a Fibonacci sphere, then Levenberg–Marquardt
// (or a derivative-free pattern search) on the sphere's tangent plane, inside iteratively re-weighted least squares
// with Tukey's biweight (the subject's own albedo — eyebrows, eyes, beard — and specular highlights are the outliers).
// Unlike the thesis's reflected view ray, nothing here is biased at a diffuse brightness peak: the peak is where n ≈ l,
// and the fit says so.
//
// Pure: no I/O, no clocks (timings come from the caller's clock, see `Clock`).
#include <functional>

#include "facelight/light/estimator.hpp"
#include "facelight/light/shape_warp.hpp"
#include "facelight/light/user_face.hpp"

namespace facelight::light {

struct ShadingSettings {
  int stride = 3;              ///< use every stride-th model pixel in x and y
  int coarseStride = 6;        ///< pixels for the coarse search
  int coarseDirections = 120;  ///< Fibonacci sphere for the coarse search
  int ambientOrder = 0;  ///< reported ambient: 0 constant, 1 + linear (4 terms), 2 + quadratic (9); the search uses 0
  bool refineWithAmbient = true;  ///< ambientOrder ≥ 1: refine the found directions with that ambient in the fit
  double ambientRidge = 0.5;      ///< Tikhonov weight on ambient bands ≥ 1, relative to the direct term's energy
  bool castShadows = true;        ///< use the horizon map
  /// Weight pixels by the model's between-subject agreement. Off: measured on yaleb-dev (18 leave-one-out folds)
  /// 7.80° median / 17.2° p90 without, 8.24° / 18.3° with — the variable regions (nose, brow) carry the direction.
  bool useReliability = false;
  int shapeModes = 8;       ///< fit the individual face along this many of the model's principal modes (0: mean)
  int shapeIterations = 2;  ///< alternations of shape fit and direction refinement
  /// Azimuth bins of the cast-shadow horizon map. 64 (registered model, yaleb-dev, 18 leave-one-out folds): 7.13° /
  /// 15.00° against 7.21° / 15.29° with 16 (32: 7.15 / 15.08); the sharper registered nose casts a sharper shadow. The
  /// map is built once per estimator (bench_light BM_HorizonMap; 2 MB at 84x96); a lookup costs the same at any bins.
  int horizonBins = 64;
  int irlsRounds = 2;     ///< Tukey re-weighting rounds after the first fit
  double tukeyC = 4.685;  ///< in units of the MAD scale
  /// Terminator offset τ: the direct term is ρ·s·max(0, n·l − τ)/(1 − τ) — real faces go dark before the model's
  /// geometric terminator (n·l = 0). Measured on yaleb-dev (18 leave-one-out folds): τ = 0.1 gives 7.25° median /
  /// 15.8° p90 against 7.80° / 17.2° at τ = 0, and the subject's own photometric-stereo face as the model (an
  /// oracle) 4.13° / 8.6° against 4.49° / 10.8° — a property of the real images and the model's normals, not of the
  /// mean face. Pure Lambertian renders (tests, facelight-eval synth) match τ = 0. Negative: wrap lighting. |τ| ≤ 0.5.
  double terminatorOffset = 0.1;
  double saturatedAt = 250;        ///< 8-bit levels: samples at or above are ignored
  double minStep_deg = 0.25;       ///< the local search stops below this step
  bool levenbergMarquardt = true;  ///< local search: Levenberg–Marquardt (true) or the derivative-free pattern search
  int lmIterations = 8;            ///< Levenberg–Marquardt steps per local search
  int maxLights = 1;               ///< >1: search further lights on the residual
  double secondLightMinGain = 0.15;  ///< a further light must cut the residual by this fraction
  double overcastRatio = 0.35;       ///< direct/ambient irradiance below this → overcast
  int registrationRadius_px = 0;     ///< >0: also fit the face shifted by up to this many crop pixels, keep the best
  /// The face model's own error (1-σ per axis, degrees), added in quadrature to the fit's noise σ in each light's
  /// reported spread, so that the spread is the direction's uncertainty; the confidence stays the fit's. The fit's
  /// σ alone (0 here) is 0.46° median on yaleb-dev's crops where the error is 7.17° (16×; `facelight-eval yaleb
  /// --report DIR --set model_spread=0`, per_image_shading.csv): the sun fusion's 99 % test then admitted 12 % of
  /// those estimates as the sun, 94 % with 6 (the Rayleigh σ of the 7.17° median is 6.1°). Clamped to [0, 90].
  double modelSpread_deg = 6.0;
  /// Lateral relief k: every normal the fit reads (the mean face's or the learnt user face's) is taken as
  /// normalise(k·n_x, n_y, n_z) — the face read a little flatter from ear to ear (lateralRelief(); the cast-shadow
  /// map keeps the depth). Read with the mean face, the user run pulls lights at mid azimuths towards the camera;
  /// k < 1 undoes it. Measured on yaleb-dev (18 leave-subjects-out folds, the user run of docs/face-model.md):
  /// k = 1 5.40° / 11.36°, 0.97 5.22 / 11.02, 0.95 5.10 / 10.83, 0.93 5.16 / 10.50; the crop with the mean face
  /// 7.17 / 15.33 → 7.11 / 15.12 at 0.95. Chosen on those subjects (one scalar, as τ above). Renders of the model
  /// itself (tests, facelight-eval synth's `shading-lambert`) match k = 1. Clamped to [0.5, 1.5]; NaN: 1.
  double lateralRelief = 0.95;
  PrepareSettings prepare;
};

/// `base` set to read a plain Lambertian render of the model itself (the tests' renders, facelight-eval synth's
/// `shading-lambert`): without the two corrections real faces need and such a render lacks, the terminator offset
/// (τ = 0) and the lateral relief (k = 1).
[[nodiscard]] ShadingSettings lambertianRenderSettings(ShadingSettings base = {});

/// normalise(k·n_x, n_y, n_z) (ShadingSettings::lateralRelief); a zero normal stays zero.
[[nodiscard]] Vec3 lateralRelief(const Vec3& n, double k);

class ShadingEstimator final : public LightEstimator {
 public:
  ShadingEstimator(const FaceModel& model, ShadingSettings settings, Clock clock = {});
  [[nodiscard]] std::string name() const override { return "shading"; }
  [[nodiscard]] LightEstimate estimate(const ImageView& frame, const FaceObservation& face) override;
  [[nodiscard]] const ShadingSettings& settings() const { return settings_; }
  [[nodiscard]] const FaceModel& model() const { return model_; }
  /// This user's face shape against the model (makeShapeWarp), read with every later frame; an empty warp (the
  /// default) reads the model's own grid. Must be made for this estimator's model.
  void setUserShape(ShapeWarp warp) { userShape_ = std::move(warp); }
  /// This user's normals and albedo on the model's grid (solveUserFace), read instead of the mean face's; empty
  /// (the default): the model's. With a depth, the cast-shadow map is rebuilt from it (bench_light BM_HorizonMap).
  /// Error (and the face kept as it was) if it is not on this estimator's model's grid.
  [[nodiscard]] Status setUserFace(UserFace face);
  [[nodiscard]] const UserFace& userFace() const { return userFace_; }
  [[nodiscard]] const ShapeWarp& userShape() const { return userShape_; }
  /// The cast-shadow map (empty with castShadows off).
  [[nodiscard]] const HorizonMap& horizon() const { return horizon_; }

 private:
  /// fitAligned with its input and output checked: a non-finite or zero head rotation (on either path, with or
  /// without the pose from landmarks) is refused with the reason, and no valid estimate carries a non-finite number.
  [[nodiscard]] LightEstimate estimateAligned(const ImageView& frame, const FaceObservation& face);
  [[nodiscard]] LightEstimate fitAligned(const ImageView& frame, const FaceObservation& face);
  void buildHorizon();  ///< the cast-shadow map of the user face's depth, else the model's (castShadows off: none)
  const FaceModel& model_;
  ShadingSettings settings_;
  Clock clock_;
  HorizonMap horizon_;
  std::vector<Vec3> sphere_;  ///< coarse candidate directions (head frame)
  ShapeWarp userShape_;
  UserFace userFace_;
};

/// N points spread evenly on the unit sphere (the golden-angle spiral; Swinbank & Purser 2006).
[[nodiscard]] std::vector<Vec3> fibonacciSphere(int n);

/// Real SH basis of band ≤ order (0..2) at unit n, CS phase as conventions.hpp; out has (order+1)² values.
void shBasisUpTo2(const Vec3& n, int order, double* out);

}  // namespace facelight::light
