#pragma once
// A board's camera response from an exposure bracket of a static scene: Debevec & Malik 1997 ("Recovering high
// dynamic range radiance maps from photographs", SIGGRAPH; §2.1 eq. 3 and the gsolve listing of its appendix). For
// pixel i in image j with code Z_ij and exposure time Δt_j, g(Z_ij) = ln E_i + ln Δt_j, g = ln f⁻¹; minimise
//
//   Σ_ij [w(Z_ij)(g(Z_ij) − ln E_i − ln Δt_j)]² + λ Σ_z [w(z) g″(z)]²,   g(z_mid) = 0,
//
// with the hat weight w(z) = min(z − z_min, z_max − z) + 1 (the +1 keeps the end codes in the system; the paper's w
// is 0 there). Solved by dense least squares (Eigen's column-pivoting QR). docs/photometry.md §8.
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/photometry/response.hpp"

namespace facelight::photometry {

struct ResponseRecovery {
  std::vector<double> logExposureOfCode;  ///< g(z), z = 0 … levels−1 (natural log, g(mid) = 0)
  std::vector<double> logIrradiance;      ///< ln E_i per pixel, same scale
  /// g as a CameraResponse table: exp(g(z)) made strictly increasing (running maximum + 1e-9) and normalised by its
  /// top; codes nobody saw are interpolated by the smoothness term alone.
  [[nodiscard]] Result<CameraResponse> asResponse() const;
};

/// `codes[i][j]`: pixel i's code in image j (all images the same pixels), `exposureTimes_s[j]` > 0. levels = 2^bits.
/// Errors: fewer than 2 images or pixels, ragged rows, codes outside [0, levels), non-positive or non-finite times,
/// λ < 0, levels outside [4, 4096], or a system that does not determine g (too few distinct codes).
[[nodiscard]] Result<ResponseRecovery> recoverResponseDebevecMalik(const std::vector<std::vector<int>>& codes,
                                                                   const std::vector<double>& exposureTimes_s,
                                                                   int levels = 256, double lambda = 50);

}  // namespace facelight::photometry
