#pragma once
// Non-rigid registration of faces by their landmarks.
//
// The mean face is blurred where people differ in the *placement* of their features (a longer nose, wider-set
// eyes): averaged at fixed crop pixels, one subject's nose tip lands on another's cheek. And a new face read through
// the mean face's grid puts the model's nose normals where this face has none. Both are fixed by the same warp: a
// thin-plate spline that carries the 68 landmarks of one face onto another's.
//   - building the model (buildMeanFace's callers): each training subject is resampled onto the mean landmarks
//     before averaging (a sharper mean face);
//   - estimating: the model's grid is carried onto this user's landmarks (ShapeWarp), so each model pixel reads the
//     image where this face has that feature.
// Normals are moved, not re-oriented by the warp's Jacobian (the warps are a few pixels over a face ~100 px wide).
// Measured (--user-shape 10 --user-pose-gain 0 1, yaleb-dev, pitch-aligned model): re-oriented with the depth kept,
// ∇z' = J⁻ᵀ∇z, 5.79° / 12.88°; with the depth scaled as the face, √det J · J⁻ᵀ∇z, 5.67° / 12.74°; moved only 5.68° /
// 12.58°.
//
// Measured on yaleb-dev (18 leave-one-out folds, --align crop): per-image landmarks are too noisy and too biased by
// the light (dlib's jaw and nose points follow the shadow edges) to warp by — worse than no warp — while the median
// landmarks of a few frames of the same face are not: see facelight-eval yaleb --user-shape.
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/light/face_model.hpp"
#include "facelight/light/photometric_stereo.hpp"

namespace facelight::light {

/// Thin-plate spline R² → R² through point pairs (Bookstein 1989, "Principal warps"):
///   f(p) = a + A·p + Σ_k w_k U(|p − s_k|),  U(r) = r² log r²,
/// with Wahba's smoothing: the kernel matrix K + λI (λ = 0 interpolates; λ → ∞ tends to the least-squares affine
/// map). λ is in U's units (pixels² log pixels²): for faces ~100 px wide, λ ≈ 10³ smooths a pixel of landmark noise.
class ThinPlateSpline {
 public:
  /// At least 3 non-collinear pairs, finite, λ ≥ 0; duplicated source points are an error unless λ > 0.
  [[nodiscard]] static Result<ThinPlateSpline> fit(const std::vector<Vec2>& from, const std::vector<Vec2>& to,
                                                   double lambda);
  [[nodiscard]] Vec2 operator()(const Vec2& p) const;
  /// The identity map (no points).
  ThinPlateSpline() = default;

 private:
  std::vector<Vec2> src_;
  std::vector<Vec2> w_;  // kernel weights, one per source point
  Vec2 a_{0, 0};         // affine part: f = a + A p + Σ w U
  Eigen::Matrix2d A_ = Eigen::Matrix2d::Identity();
};

/// The surface resampled through a warp: out(p) = in(f(p)) at every pixel p (bilinear; out is invalid where any of
/// the four neighbours is invalid or f(p) leaves the grid). Normals re-normalised; sizes kept.
[[nodiscard]] SubjectSurface warpSurface(const SubjectSurface& in, const ThinPlateSpline& f);

/// Each subject resampled onto the mean of all subjects' landmarks (crop pixels, 68 points each, one set per
/// subject). A subject with no landmarks (empty) is kept as it is. Returns the mean landmarks.
[[nodiscard]] Result<std::vector<Vec2>> registerSubjects(std::vector<SubjectSurface>& subjects,
                                                         const std::vector<std::vector<Vec2>>& landmarks,
                                                         double lambda);

/// Where this user's face puts each model pixel: per model pixel, the shift (crop pixels) from its place in the
/// model's crop frame to the same feature on this face — the spline from the model's landmark template onto the
/// user's landmarks in the crop frame (pose and position removed; see face::UserShape). Built once per user shape
/// (one spline evaluation per model pixel; bench_light BM_MakeShapeWarp), read per frame by prepareFaceSamples.
struct ShapeWarp {
  int width = 0, height = 0;           ///< the model's
  std::vector<Eigen::Vector2f> shift;  ///< width*height, crop pixels
  [[nodiscard]] bool empty() const { return shift.empty(); }
};
/// Errors: the model has no 68-point template, `userLandmarks` is not 68 finite points, or the spline is singular.
[[nodiscard]] Result<ShapeWarp> makeShapeWarp(const FaceModel& model, const std::vector<Vec2>& userLandmarks,
                                              double lambda);

}  // namespace facelight::light
