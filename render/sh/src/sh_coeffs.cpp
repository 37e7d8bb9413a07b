#include "facelight/render/sh_coeffs.hpp"

#include <algorithm>
#include <array>

#include "facelight/render/sh.hpp"

namespace facelight::sh {

int CoeffsRgb::band() const {
  if (channel[0].size() != channel[1].size() || channel[0].size() != channel[2].size()) return -1;
  return bandOfCount(channel[0].size());
}

CoeffsRgb CoeffsRgb::zeros(int maxBand) {
  CoeffsRgb c;
  for (auto& ch : c.channel) ch.assign(static_cast<std::size_t>(shCount(maxBand)), 0.0);
  return c;
}

ShRgb toShRgb(const CoeffsRgb& c) {
  ShRgb s;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t n = std::min<std::size_t>(9, c.channel[k].size());
    std::copy_n(c.channel[k].begin(), n, s.channel[k].begin());
  }
  return s;
}

CoeffsRgb fromShRgb(const ShRgb& s, int maxBand) {
  CoeffsRgb c = CoeffsRgb::zeros(maxBand);
  for (std::size_t k = 0; k < 3; ++k) {
    const std::size_t n = std::min<std::size_t>(9, c.channel[k].size());
    std::copy_n(s.channel[k].begin(), n, c.channel[k].begin());
  }
  return c;
}

double evalSum(std::span<const double> coeffs, const Vec3& unitDir) {
  const int band = bandOfCount(coeffs.size());
  if (band < 0) return 0.0;
  std::array<double, 81> small{};
  std::vector<double> large;
  std::span<double> y;
  if (coeffs.size() <= small.size()) {
    y = std::span<double>(small.data(), coeffs.size());
  } else {
    large.resize(coeffs.size());
    y = large;
  }
  evalBasis(unitDir, band, y);
  double sum = 0;
  for (std::size_t i = 0; i < coeffs.size(); ++i) sum += coeffs[i] * y[i];
  return sum;
}

}  // namespace facelight::sh
