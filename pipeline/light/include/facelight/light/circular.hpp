#pragma once
// Circular statistics for azimuth angles (Mardia & Jupp 2000, ch. 2; Fisher 1993). Radians throughout.
//   C̄ = Σ w cos θ / Σ w,  S̄ = Σ w sin θ / Σ w,  R̄ = √(C̄² + S̄²),  mean = atan2(S̄, C̄),
//   circular standard deviation s = √(−2 ln R̄)   (Mardia & Jupp eq. 2.3.11).
// The mean of a set whose resultant vanishes (antipodal pairs, a uniform ring) is *undefined*: `meanDefined` is false
// and `mean` is NaN rather than the 180° that rounding noise would give.
#include <optional>
#include <span>

namespace facelight::light {

struct CircularSummary {
  std::size_t n = 0;
  double mean = 0;         ///< radians in (−π, π]; NaN when !meanDefined
  double resultant = 0;    ///< R̄ in [0, 1]
  double circularStd = 0;  ///< √(−2 ln R̄), radians; +Inf when R̄ = 0
  bool meanDefined = false;
};

/// R̄ below this is treated as zero (the mean is undefined): sums of ~1e3 unit vectors carry ~1e-13 noise.
inline constexpr double kUndefinedResultant = 1e-9;

/// Summary of angles (radians, any range), optionally weighted (weights ≥ 0; NaN angles or weights are skipped).
[[nodiscard]] CircularSummary circularSummary(std::span<const double> angles, std::span<const double> weights = {});

/// The signed difference a − b wrapped into (−π, π].
[[nodiscard]] double wrapAngle(double a);
[[nodiscard]] inline double angularDifference(double a, double b) { return wrapAngle(a - b); }

}  // namespace facelight::light
