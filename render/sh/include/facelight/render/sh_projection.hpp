#pragma once
// Projection of a function on the sphere onto real SH: c_lm = ∫ f(ω) Y_lm(ω) dω.
//
// - Deterministic quadrature: Gauss–Legendre in z = cos θ (n nodes, exact for polynomials in z of degree 2n−1)
//   times the uniform rule in φ (k samples, exact for trigonometric degree k−1). A band-L function projected onto
//   bands 0..L has an integrand of band 2L, so n = L+1, k = 2L+1 is exact (numerics.md §1.3: 3 × 5 samples give
//   6.7e-16 at L = 2, 3 × 4 aliases). exactRule(L) builds that rule.
// - Seeded Monte Carlo: jittered stratification on a √N × √N grid in (z, φ) (as google/spherical-harmonics
//   ProjectFunction, but seeded: a replay is bit-reproducible). Error ~N^-1 for smooth f (numerics.md §1.3 table).
// - Lat-long maps: pixel (x, y) covers θ ∈ [πy/H, π(y+1)/H] from +z and φ ∈ [2πx/W, 2π(x+1)/W) from +x towards
//   +y; its weight is its exact solid angle (2π/W)(cos θ0 − cos θ1), so the weights sum to 4π for any W, H ≥ 1.
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/render/sh_coeffs.hpp"

namespace facelight::sh {

using SphereFunction = std::function<double(const Vec3&)>;
using SphereFunctionRgb = std::function<Vec3(const Vec3&)>;

/// A quadrature rule on the unit sphere: Σ w_i f(d_i) ≈ ∫ f dω, Σ w_i = 4π.
struct QuadratureRule {
  std::vector<Vec3> directions;
  std::vector<double> weights;
};

/// Gauss–Legendre (nTheta nodes in z) × uniform (nPhi samples in φ, offset by half a step). nTheta, nPhi >= 1.
[[nodiscard]] QuadratureRule gaussLegendreRule(int nTheta, int nPhi);
/// The smallest product rule that projects any function of band <= maxBand exactly onto bands 0..maxBand.
[[nodiscard]] QuadratureRule exactRule(int maxBand);

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n from Chebyshev guesses; |error| ~ 1e-15).
void gaussLegendreNodes(int n, std::vector<double>& nodes, std::vector<double>& weights);

[[nodiscard]] Coeffs project(const QuadratureRule& rule, const SphereFunction& f, int maxBand);
[[nodiscard]] CoeffsRgb projectRgb(const QuadratureRule& rule, const SphereFunctionRgb& f, int maxBand);

/// Stratified Monte Carlo with `samples` rounded down to a square (at least 1), seeded (std::mt19937_64 with a
/// portable conversion to [0, 1), so results do not depend on the standard library).
[[nodiscard]] Coeffs projectMonteCarlo(const SphereFunction& f, int maxBand, int samples, std::uint64_t seed);

/// Direction at the centre of lat-long pixel (x, y) of a W × H map (convention in the header comment).
[[nodiscard]] Vec3 latLongDirection(double x, double y, int width, int height);

struct LatLongProjection {
  CoeffsRgb coeffs;
  int nonFiniteTexels = 0;  ///< NaN/Inf texels, treated as 0 (counted so callers can flag a bad probe)
  int negativeTexels = 0;   ///< negative texels, kept as they are (they are data; counted for diagnostics)
};
/// Projects an interleaved linear RGB float lat-long map (row-major, `strideFloats` floats per row, >= 3W).
/// Errors: width/height < 1, stride too small, or a span shorter than the map.
[[nodiscard]] Result<LatLongProjection> projectLatLong(std::span<const float> rgb, int width, int height,
                                                       int strideFloats, int maxBand);

}  // namespace facelight::sh
