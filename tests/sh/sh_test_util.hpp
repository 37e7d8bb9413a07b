#pragma once
// Helpers shared by the SH tests.
#include <cstdint>
#include <random>

#include "facelight/render/sh_coeffs.hpp"

namespace facelight::sh::testing {

/// Coefficients uniform in [−1, 1), reproducible for a seed (portable conversion of mt19937_64 output).
inline Coeffs randomCoeffs(int band, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Coeffs c(static_cast<std::size_t>(shCount(band)));
  for (double& v : c) v = static_cast<double>(rng() >> 11) * 0x1.0p-53 * 2 - 1;
  return c;
}

/// Legendre polynomial P_l(t) by Bonnet's recurrence (an oracle independent of the normalised SH recurrence).
inline double legendre(int l, double t) {
  double p0 = 1, p1 = t;
  if (l == 0) return 1;
  for (int k = 2; k <= l; ++k) {
    const double p2 = ((2.0 * k - 1) * t * p1 - (k - 1.0) * p0) / k;
    p0 = p1;
    p1 = p2;
  }
  return p1;
}

}  // namespace facelight::sh::testing
