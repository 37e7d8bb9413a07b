#include "facelight/render/sh_projection.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "facelight/render/sh.hpp"

namespace facelight::sh {

void gaussLegendreNodes(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  if (n < 1) throw std::invalid_argument("sh::gaussLegendreNodes: n = " + std::to_string(n) + " < 1");
  nodes.assign(static_cast<std::size_t>(n), 0.0);
  weights.assign(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    // Chebyshev-like initial guess (Abramowitz & Stegun 22.16.6), then Newton on P_n(x) = 0.
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 1;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double pn = n == 1 ? x : p1;
      const double pnm1 = n == 1 ? 1.0 : p0;
      dp = n * (x * pn - pnm1) / (x * x - 1);
      const double dx = pn / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    // Recompute P'_n at the converged node for the weight 2 / ((1 − x²) P'_n(x)²).
    double p0 = 1, p1 = x;
    for (int k = 2; k <= n; ++k) {
      const double p2 = ((2.0 * k - 1) * x * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    dp = n == 1 ? 1.0 : n * (x * p1 - p0) / (x * x - 1);
    nodes[static_cast<std::size_t>(i)] = x;
    weights[static_cast<std::size_t>(i)] = 2 / ((1 - x * x) * dp * dp);
  }
}

QuadratureRule gaussLegendreRule(int nTheta, int nPhi) {
  if (nTheta < 1 || nPhi < 1) {
    throw std::invalid_argument("sh::gaussLegendreRule: need nTheta, nPhi >= 1 (got " + std::to_string(nTheta) + ", " +
                                std::to_string(nPhi) + ")");
  }
  std::vector<double> z, wz;
  gaussLegendreNodes(nTheta, z, wz);
  QuadratureRule rule;
  rule.directions.reserve(static_cast<std::size_t>(nTheta * nPhi));
  rule.weights.reserve(static_cast<std::size_t>(nTheta * nPhi));
  const double dPhi = 2 * kPi / nPhi;
  for (int i = 0; i < nTheta; ++i) {
    const double zi = z[static_cast<std::size_t>(i)];
    const double s = std::sqrt(std::max(0.0, (1 - zi) * (1 + zi)));
    for (int j = 0; j < nPhi; ++j) {
      const double phi = (j + 0.5) * dPhi;
      rule.directions.emplace_back(s * std::cos(phi), s * std::sin(phi), zi);
      rule.weights.push_back(wz[static_cast<std::size_t>(i)] * dPhi);
    }
  }
  return rule;
}

QuadratureRule exactRule(int maxBand) { return gaussLegendreRule(maxBand + 1, 2 * maxBand + 1); }

Coeffs project(const QuadratureRule& rule, const SphereFunction& f, int maxBand) {
  Coeffs c(static_cast<std::size_t>(shCount(maxBand)), 0.0);
  std::vector<double> y(c.size());
  for (std::size_t k = 0; k < rule.directions.size(); ++k) {
    evalBasis(rule.directions[k], maxBand, y);
    const double v = f(rule.directions[k]) * rule.weights[k];
    for (std::size_t i = 0; i < c.size(); ++i) c[i] += v * y[i];
  }
  return c;
}

CoeffsRgb projectRgb(const QuadratureRule& rule, const SphereFunctionRgb& f, int maxBand) {
  CoeffsRgb c = CoeffsRgb::zeros(maxBand);
  std::vector<double> y(c.channel[0].size());
  for (std::size_t k = 0; k < rule.directions.size(); ++k) {
    evalBasis(rule.directions[k], maxBand, y);
    const Vec3 v = f(rule.directions[k]) * rule.weights[k];
    for (std::size_t i = 0; i < y.size(); ++i) {
      c.channel[0][i] += v.x() * y[i];
      c.channel[1][i] += v.y() * y[i];
      c.channel[2][i] += v.z() * y[i];
    }
  }
  return c;
}

Coeffs projectMonteCarlo(const SphereFunction& f, int maxBand, int samples, std::uint64_t seed) {
  const int side = std::max(1, static_cast<int>(std::floor(std::sqrt(static_cast<double>(std::max(1, samples))))));
  const int n = side * side;
  std::mt19937_64 rng(seed);
  // Portable uniform in [0, 1): the top 53 bits (std::uniform_real_distribution is implementation-defined).
  auto uniform = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  Coeffs c(static_cast<std::size_t>(shCount(maxBand)), 0.0);
  std::vector<double> y(c.size());
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      const double z = 1 - 2 * (i + uniform()) / side;
      const double phi = 2 * kPi * (j + uniform()) / side;
      const double s = std::sqrt(std::max(0.0, (1 - z) * (1 + z)));
      const Vec3 d(s * std::cos(phi), s * std::sin(phi), z);
      evalBasis(d, maxBand, y);
      const double v = f(d);
      for (std::size_t k = 0; k < c.size(); ++k) c[k] += v * y[k];
    }
  }
  const double w = 4 * kPi / n;
  for (double& v : c) v *= w;
  return c;
}

Vec3 latLongDirection(double x, double y, int width, int height) {
  const double theta = kPi * (y + 0.5) / height;
  const double phi = 2 * kPi * (x + 0.5) / width;
  const double s = std::sin(theta);
  return {s * std::cos(phi), s * std::sin(phi), std::cos(theta)};
}

Result<LatLongProjection> projectLatLong(std::span<const float> rgb, int width, int height, int strideFloats,
                                         int maxBand) {
  if (width < 1 || height < 1) {
    return makeError("sh::projectLatLong: map size " + std::to_string(width) + "x" + std::to_string(height) +
                     " must be at least 1x1");
  }
  if (strideFloats < 3 * width) {
    return makeError("sh::projectLatLong: stride " + std::to_string(strideFloats) + " floats < 3 * width " +
                     std::to_string(3 * width));
  }
  const std::size_t need = static_cast<std::size_t>(strideFloats) * static_cast<std::size_t>(height - 1) +
                           3 * static_cast<std::size_t>(width);
  if (rgb.size() < need) {
    return makeError("sh::projectLatLong: buffer holds " + std::to_string(rgb.size()) + " floats, a " +
                     std::to_string(width) + "x" + std::to_string(height) + " map with stride " +
                     std::to_string(strideFloats) + " needs " + std::to_string(need));
  }
  if (maxBand < 0 || maxBand > kMaxBand) return makeError("sh::projectLatLong: maxBand out of range");
  LatLongProjection out;
  out.coeffs = CoeffsRgb::zeros(maxBand);
  std::vector<double> y(out.coeffs.channel[0].size());
  std::vector<double> rowSum(3 * y.size());
  const double dPhi = 2 * kPi / width;
  for (int row = 0; row < height; ++row) {
    // Exact solid angle of the pixel: ∫ sinθ dθ dφ over its row band.
    const double w = dPhi * (std::cos(kPi * row / height) - std::cos(kPi * (row + 1) / height));
    std::fill(rowSum.begin(), rowSum.end(), 0.0);
    const float* p = rgb.data() + static_cast<std::size_t>(row) * static_cast<std::size_t>(strideFloats);
    for (int col = 0; col < width; ++col) {
      double v[3];
      bool bad = false;
      for (int k = 0; k < 3; ++k) {
        v[k] = p[3 * col + k];
        if (!std::isfinite(v[k])) bad = true;
        if (v[k] < 0) ++out.negativeTexels;
      }
      if (bad) {
        ++out.nonFiniteTexels;
        continue;
      }
      evalBasis(latLongDirection(col, row, width, height), maxBand, y);
      for (std::size_t i = 0; i < y.size(); ++i) {
        rowSum[i] += v[0] * y[i];
        rowSum[y.size() + i] += v[1] * y[i];
        rowSum[2 * y.size() + i] += v[2] * y[i];
      }
    }
    for (std::size_t k = 0; k < 3; ++k) {
      for (std::size_t i = 0; i < y.size(); ++i) out.coeffs.channel[k][i] += w * rowSum[k * y.size() + i];
    }
  }
  return out;
}

}  // namespace facelight::sh
