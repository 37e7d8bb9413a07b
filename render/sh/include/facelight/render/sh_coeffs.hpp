#pragma once
// Coefficient containers shared by the SH operations. Conventions: sh.hpp (CS phase, index l(l+1)+m).
#include <array>
#include <span>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/light_estimate.hpp"

namespace facelight::sh {

/// One channel's coefficients, bands 0..L, size (L+1)^2.
using Coeffs = std::vector<double>;

/// R, G, B coefficients of the same band count.
struct CoeffsRgb {
  std::array<Coeffs, 3> channel;
  [[nodiscard]] int band() const;  ///< L, or −1 when the channels are empty, of unequal size or not square
  [[nodiscard]] static CoeffsRgb zeros(int maxBand);
};

/// The first 9 coefficients (bands 0..2) as the pipeline's ShRgb; missing bands are 0.
[[nodiscard]] ShRgb toShRgb(const CoeffsRgb& c);
/// ShRgb widened to `maxBand` (>= 2 keeps everything; bands above 2 are 0, below 2 truncate).
[[nodiscard]] CoeffsRgb fromShRgb(const ShRgb& s, int maxBand = 2);

/// Reconstruction f(d) = Σ c_i Y_i(d) of one channel (allocates nothing for bands <= 8).
[[nodiscard]] double evalSum(std::span<const double> coeffs, const Vec3& unitDir);

}  // namespace facelight::sh
