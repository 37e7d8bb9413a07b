#pragma once
// Band-wise operations: irradiance convolution, windowing (de-ringing), zonal harmonics, delta and cap lights.
#include <span>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/render/sh_coeffs.hpp"

namespace facelight::sh {

// ---- irradiance (Ramamoorthi & Hanrahan 2001, "An Efficient Representation for Irradiance Environment Maps") ----
/// Â_l of the clamped cosine lobe, so that E(n) = Σ Â_l L_lm Y_lm(n) (R&H eq. 8–9):
/// Â_0 = π, Â_1 = 2π/3, Â_l = 0 for odd l > 1, and for even l >= 2
/// Â_l = 2π (−1)^(l/2+1) / ((l+2)(l−1)) · l! / (2^l ((l/2)!)²), evaluated as a running product (no factorials).
[[nodiscard]] double cosineLobeFactor(int l);
/// Multiplies band l of `coeffs` (radiance) by Â_l: the result's reconstruction is the irradiance E(n).
void convolveIrradiance(std::span<double> coeffs);
void convolveIrradiance(CoeffsRgb& c);
/// E(n) for radiance coefficients, without modifying them.
[[nodiscard]] double evalIrradiance(std::span<const double> radiance, const Vec3& unitNormal);

// ---- windowing (numerics.md §1.5) -------------------------------------------------------------------------------
enum class Window {
  None,      ///< h_l = 1
  Hanning,   ///< h_l = (1 + cos(π l / w)) / 2 for l < w, else 0
  Lanczos,   ///< h_l = sinc(l / w) (σ-factor, Dobashi 1995 uses w = L+1), 0 for l >= w
  Sinc4,     ///< h_l = sinc(l / w)^4 for l < w, else 0 (Filament libs/ibl CubemapSH::windowSH)
  Gaussian,  ///< h_l = exp(−λ l (l+1)) with λ = 1/w² (Sloan, "Stupid SH Tricks" §"Windowing")
};
/// h_0..h_maxBand of a window of width w > 0 (larger w blurs less).
[[nodiscard]] std::vector<double> windowWeights(Window window, int maxBand, double width);
/// Multiplies band l of coeffs by weights[l].
void applyBandWeights(std::span<double> coeffs, std::span<const double> weights);

/// Minimum over the sphere of the reconstruction Σ c_i Y_i and where it is: a Fibonacci grid of `gridPoints`
/// directions, then a local pattern search from the best few candidates (accurate to ~1e-9 in the value).
struct SphereMinimum {
  double value = 0;
  Vec3 direction{0, 0, 1};
};
[[nodiscard]] SphereMinimum minimumOnSphere(std::span<const double> coeffs, int gridPoints = 2048);

/// The width w of `window` (bisection, 24 steps, 1024-point grid + refinement) that makes the reconstruction
/// non-negative everywhere while blurring least; Filament's auto window generalised to any band count by the numeric
/// minimum above. `irradiance` tests the reconstruction after convolveIrradiance (what a diffuse surface shows).
/// Returns the largest checked width, w = 4(L+1), when the unwindowed result is already non-negative. Errors: a
/// negative DC term (no window can make a negative mean non-negative), non-finite input, Window::None.
[[nodiscard]] Result<double> nonNegativeWindowWidth(std::span<const double> coeffs, Window window, bool irradiance);
/// Windows each channel of c with its own non-negative width (returns the smallest width used).
[[nodiscard]] Result<double> windowNonNegative(CoeffsRgb& c, Window window, bool irradiance);

// ---- zonal harmonics and analytic lights ----------------------------------------------------------------------
/// Zonal coefficients z_l (l = 0..maxBand) of a unit-radiance spherical cap of half-angle alpha about +z:
/// z_0 = √π (1 − cos α), z_l = 2π √((2l+1)/4π) (P_{l−1}(cos α) − P_{l+1}(cos α))/(2l+1) for l >= 1.
/// Exact where Monte Carlo over a 6.8e-5 sr sun would be hopeless (numerics.md §1.5).
[[nodiscard]] std::vector<double> capZonal(double alpha, int maxBand);
/// Rotates a zonal function (axis +z, coefficients z_l) to axis `unitAxis`: f_lm = √(4π/(2l+1)) z_l Y_lm(axis)
/// (Sloan 2008). out.size() must be shCount(zonal.size()-1).
void rotateZonal(std::span<const double> zonal, const Vec3& unitAxis, std::span<double> out);
/// A directional (delta) light of the given irradiance-normal intensity towards `unitDir`: c_lm = I·Y_lm(d).
void addDeltaLight(std::span<double> coeffs, const Vec3& unitDir, double intensity);

}  // namespace facelight::sh
