#pragma once
// A smooth correction of an estimator's light directions, learnt from its own estimates of lights whose direction is
// known. The shading fit reads each face through one mean face; that model's own shape bends the directions it
// returns the same way for every user (measured on yaleb-dev: lights at 45–90° off the axis read pulled towards it).
// The map undoes that systematic part:
//   d' = normalise(W φ(d)),  φ(d) = (x, y, z, x², y², xy, xz, yz, 1)ᵀ   (z² = 1 − x² − y² on the sphere: left out)
//   W  = argmin Σᵢ ‖W φ(eᵢ) − tᵢ‖² + λ ‖W − W₀‖²_F,  W₀ = [I₃ | 0]  (ridge regression towards the identity map;
//        Hoerl & Kennard 1970), closed form W = (T Φᵀ + λ W₀)(Φ Φᵀ + λ I₉)⁻¹,
// and applies it bounded: the correction is turned along the great circle from d to d', clamped to maxCorrection_deg,
// and faded to none where d is farther than fade_deg beyond the directions it was learnt on (support(): the points of
// a Fibonacci sphere within coverage_deg of a learnt estimate). It never snaps to any learnt direction: it is a
// quadratic of d, continuous everywhere. It corrects what an estimator reports (applyDirectionMap), not its fit.
//
// The map is the model's: a map learnt under one face model does not transfer to another (docs/face-model.md). Learn
// it from estimates made by models that do not hold the faces they read (facelight-eval yaleb --direction-map). All
// directions are in the head frame (the estimator's, before R_cam_head), so it holds as the head turns. Pure.
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/core/result.hpp"

namespace facelight::light {

struct DirectionMapSettings {
  /// λ, in estimates' units (squared feature norms summed over the pairs; a unit direction's φ has norm ~1.4):
  /// measured on yaleb-dev (the user run, ~1100 pairs per map, docs/face-model.md) λ = 3 … 300 all gain, 30 best.
  double ridge = 30;
  double maxCorrection_deg = 10;  ///< measured corrections: 2.3° median, ≤ 6°
  double coverage_deg = 10;       ///< a support point is one within this of a learnt estimate
  double fade_deg = 15;           ///< beyond the support (+ coverage_deg) the correction fades to none over this
  int supportPoints = 400;        ///< the Fibonacci sphere the support is marked on (~10° apart)
};

/// One learnt pair: the estimator's direction and the true one, unit, same (head) frame.
struct DirectionPair {
  Vec3 estimate, truth;
};

class DirectionMap {
 public:
  static constexpr int kFeatures = 9;
  using Coefficients = Eigen::Matrix<double, 3, kFeatures>;

  /// The identity map (empty()).
  DirectionMap() = default;
  /// Fits W to the pairs (non-finite or zero vectors are skipped). Error with fewer than 2·kFeatures usable pairs,
  /// a non-finite or negative setting.
  [[nodiscard]] static Result<DirectionMap> fit(const std::vector<DirectionPair>& pairs,
                                                const DirectionMapSettings& settings = {});
  /// Reads the text form (toText). Error, naming the line, on anything else.
  [[nodiscard]] static Result<DirectionMap> fromText(const std::string& text);
  [[nodiscard]] std::string toText() const;

  /// True for the identity map (default-constructed): apply() returns its input.
  [[nodiscard]] bool empty() const { return support_.empty(); }
  /// The corrected unit direction; the input as it is when not finite or zero, or the map is empty.
  [[nodiscard]] Vec3 apply(const Vec3& d) const;
  /// The raw map normalise(W φ(d)), unbounded (tests, plots).
  [[nodiscard]] Vec3 raw(const Vec3& d) const;
  /// How much of the correction apply() keeps at d: 1 on the support, 0 beyond it by fade_deg, smooth between.
  [[nodiscard]] double weight(const Vec3& d) const;
  [[nodiscard]] const Coefficients& coefficients() const { return w_; }
  [[nodiscard]] const std::vector<Vec3>& support() const { return support_; }
  [[nodiscard]] const DirectionMapSettings& settings() const { return s_; }
  /// Where it was learnt (free text, one line; kept in the text form).
  std::string provenance;
  /// The reading it was learnt for (the estimator's settings, the user's frames: one line, the learner's own words);
  /// a reader applies the map only where it reads the same way (a map is its model's and its settings').
  std::string learntFor;

  /// φ(d).
  [[nodiscard]] static Eigen::Matrix<double, kFeatures, 1> features(const Vec3& d);

 private:
  Coefficients w_ = Coefficients::Zero();
  std::vector<Vec3> support_;
  DirectionMapSettings s_;
};

/// Maps every light of `e` (camera frame, read with head rotation R_cam_head) through `map` in the head frame:
/// direction = R · map(Rᵀ · direction). The estimate's other fields are the fit's, unchanged; with an empty map
/// nothing changes. Applied after the estimator, to what is reported: whatever learns from the fit's own lights (the
/// user's face, its calibration) reads them unmapped, as the map was learnt.
void applyDirectionMap(LightEstimate& e, const DirectionMap& map, const Quat& R_cam_head);
/// One camera-frame direction read with head rotation R_cam_head through `map` in the head frame: R · map(Rᵀ · d).
[[nodiscard]] Vec3 mapCameraDirection(const DirectionMap& map, const Vec3& d, const Quat& R_cam_head);

}  // namespace facelight::light
