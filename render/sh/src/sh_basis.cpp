// Real SH basis by the normalised recurrence; see sh.hpp for the formulas and their source.
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "facelight/render/sh.hpp"

namespace facelight::sh {
namespace {

/// The values band maxBand needs; throws std::invalid_argument for a band outside [0, kMaxBand] or a short span.
std::size_t checkedCount(int maxBand, std::size_t have) {
  if (maxBand < 0 || maxBand > kMaxBand) {
    throw std::invalid_argument("sh::evalBasis: maxBand " + std::to_string(maxBand) + " outside [0, " +
                                std::to_string(kMaxBand) + "]");
  }
  const auto count = static_cast<std::size_t>(shCount(maxBand));
  if (have < count) {
    throw std::invalid_argument("sh::evalBasis: output span holds " + std::to_string(have) + " values, band " +
                                std::to_string(maxBand) + " needs " + std::to_string(count));
  }
  return count;
}

template <class T, class V>
void evalBasisImpl(const V& dirIn, int maxBand, std::span<T> out) {
  const std::size_t count = checkedCount(maxBand, out.size());
  T x = dirIn.x(), y = dirIn.y(), z = dirIn.z();
  const T n2 = x * x + y * y + z * z;
  if (!(n2 > T(0)) || !std::isfinite(n2)) {
    for (std::size_t i = 0; i < count; ++i) out[i] = std::numeric_limits<T>::quiet_NaN();
    return;
  }
  // Normalise only when needed, so a unit input is used bit-for-bit.
  if (std::abs(n2 - T(1)) > T(4) * std::numeric_limits<T>::epsilon()) {
    const T inv = T(1) / std::sqrt(n2);
    x *= inv;
    y *= inv;
    z *= inv;
  }
  const T sqrt2 = std::sqrt(T(2));
  T qmm = T(0.5) / std::sqrt(T(kPi));  // Q̄_00 = 1/sqrt(4π)
  T cm = T(1), sm = T(0);              // Re, Im of (x + i y)^m
  for (int m = 0; m <= maxBand; ++m) {
    if (m > 0) {
      qmm *= -std::sqrt(T(2 * m + 1) / T(2 * m));
      const T c = x * cm - y * sm;
      sm = x * sm + y * cm;
      cm = c;
    }
    const T fc = m == 0 ? T(1) : sqrt2 * cm;
    const T fs = sqrt2 * sm;
    auto store = [&](int l, T q) {
      if (m == 0) {
        out[shIndex(l, 0)] = q;
      } else {
        out[shIndex(l, m)] = q * fc;
        out[shIndex(l, -m)] = q * fs;
      }
    };
    store(m, qmm);
    if (m == maxBand) break;
    T qPrev2 = qmm;
    T qPrev1 = std::sqrt(T(2 * m + 3)) * z * qmm;
    store(m + 1, qPrev1);
    for (int l = m + 2; l <= maxBand; ++l) {
      const T l2 = T(l) * T(l), m2 = T(m) * T(m), lm1 = T(l - 1);
      const T a = std::sqrt((T(4) * l2 - T(1)) / (l2 - m2));
      const T b = std::sqrt((lm1 * lm1 - m2) / (T(4) * lm1 * lm1 - T(1)));
      const T q = a * (z * qPrev1 - b * qPrev2);
      store(l, q);
      qPrev2 = qPrev1;
      qPrev1 = q;
    }
  }
}

}  // namespace

void evalBasis(const Vec3& unitDir, int maxBand, std::span<double> out) {
  evalBasisImpl<double>(unitDir, maxBand, out);
}
void evalBasis(const Vec3f& unitDir, int maxBand, std::span<float> out) {
  // The recurrence's Q̄_lm = K_lm P_l^m / sin^m θ reaches ~1e41 at the poles by band 200 (~1e38 by band ~185): in
  // float it overflows there (∞ · 0 = NaN at the pole itself), and its rounding grows as l²ε (6e-4 at band 100).
  // So the float path runs the recurrence in double and rounds each value once: every accepted band is exact to
  // float's rounding (|error| <= ½ ulp of |Y| + the double path's 5e-12; tests/stability, SH rows).
  const std::size_t count = checkedCount(maxBand, out.size());
  std::array<double, 81> small{};  // bands <= 8 (the renderer's) without an allocation
  std::vector<double> large;
  std::span<double> y(small.data(), small.size());
  if (count > small.size()) {
    large.resize(count);
    y = std::span<double>(large);
  }
  evalBasisImpl<double>(unitDir.cast<double>(), maxBand, y);
  for (std::size_t i = 0; i < count; ++i) out[i] = static_cast<float>(y[i]);
}

void toCondonShortley(std::span<double> coeffs) {
  const int band = bandOfCount(coeffs.size());
  if (band < 0) {
    throw std::invalid_argument("sh::toCondonShortley: " + std::to_string(coeffs.size()) +
                                " coefficients is not a square number (bands 0..L hold (L+1)^2)");
  }
  for (int l = 0; l <= band; ++l) {
    for (int m = -l; m <= l; ++m) {
      if ((m & 1) != 0) coeffs[shIndex(l, m)] = -coeffs[shIndex(l, m)];
    }
  }
}

int bandOfCount(std::size_t count) {
  auto l = static_cast<long>(std::lround(std::sqrt(static_cast<double>(count)))) - 1;
  if (l < 0 || static_cast<std::size_t>((l + 1) * (l + 1)) != count) return -1;
  return static_cast<int>(l);
}

}  // namespace facelight::sh
