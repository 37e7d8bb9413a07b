#include "facelight/render/sh_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "facelight/render/sh.hpp"

namespace facelight::sh {
namespace {

double sinc(double x) { return x == 0 ? 1.0 : std::sin(kPi * x) / (kPi * x); }

void checkSquare(std::size_t n, const char* who) {
  if (bandOfCount(n) < 0) {
    throw std::invalid_argument(std::string(who) + ": " + std::to_string(n) + " coefficients is not (L+1)^2");
  }
}

// Fibonacci lattice of n points (González 2010, "Measurement of areas on a sphere using Fibonacci and
// latitude–longitude lattices"), nearly uniform, deterministic.
Vec3 fibonacciPoint(int i, int n) {
  const double golden = kPi * (3 - std::sqrt(5.0));
  const double z = 1 - (2 * i + 1.0) / n;
  const double s = std::sqrt(std::max(0.0, 1 - z * z));
  const double phi = golden * i;
  return {s * std::cos(phi), s * std::sin(phi), z};
}

}  // namespace

double cosineLobeFactor(int l) {
  if (l < 0) throw std::invalid_argument("sh::cosineLobeFactor: negative band");
  if (l == 0) return kPi;
  if (l == 1) return 2 * kPi / 3;
  if (l % 2 == 1) return 0.0;
  // l! / (2^l ((l/2)!)^2) = C(l, l/2) / 2^l = Π_{k=1..l/2} (2k−1)/(2k): no factorials, no overflow.
  double ratio = 1;
  for (int k = 1; k <= l / 2; ++k) ratio *= (2.0 * k - 1) / (2.0 * k);
  const double sign = (l / 2) % 2 == 0 ? -1.0 : 1.0;  // (−1)^(l/2+1)
  return 2 * kPi * sign / ((l + 2.0) * (l - 1.0)) * ratio;
}

void convolveIrradiance(std::span<double> coeffs) {
  checkSquare(coeffs.size(), "sh::convolveIrradiance");
  const int band = bandOfCount(coeffs.size());
  for (int l = 0; l <= band; ++l) {
    const double a = cosineLobeFactor(l);
    for (int m = -l; m <= l; ++m) coeffs[static_cast<std::size_t>(shIndex(l, m))] *= a;
  }
}

void convolveIrradiance(CoeffsRgb& c) {
  for (auto& ch : c.channel) convolveIrradiance(ch);
}

double evalIrradiance(std::span<const double> radiance, const Vec3& unitNormal) {
  Coeffs e(radiance.begin(), radiance.end());
  convolveIrradiance(e);
  return evalSum(e, unitNormal);
}

std::vector<double> windowWeights(Window window, int maxBand, double width) {
  if (maxBand < 0) throw std::invalid_argument("sh::windowWeights: negative band");
  if (!(width > 0) && window != Window::None) {
    throw std::invalid_argument("sh::windowWeights: width must be > 0, got " + std::to_string(width));
  }
  std::vector<double> h(static_cast<std::size_t>(maxBand + 1), 1.0);
  for (int l = 0; l <= maxBand; ++l) {
    const double t = l / width;
    double v = 1;
    switch (window) {
      case Window::None: v = 1; break;
      case Window::Hanning: v = t < 1 ? 0.5 * (1 + std::cos(kPi * t)) : 0.0; break;
      case Window::Lanczos: v = t < 1 ? sinc(t) : 0.0; break;
      case Window::Sinc4: v = t < 1 ? std::pow(sinc(t), 4) : 0.0; break;
      case Window::Gaussian: v = std::exp(-double(l) * (l + 1) / (width * width)); break;
    }
    h[static_cast<std::size_t>(l)] = v;
  }
  return h;
}

void applyBandWeights(std::span<double> coeffs, std::span<const double> weights) {
  checkSquare(coeffs.size(), "sh::applyBandWeights");
  const int band = bandOfCount(coeffs.size());
  if (static_cast<int>(weights.size()) < band + 1) {
    throw std::invalid_argument("sh::applyBandWeights: " + std::to_string(weights.size()) + " weights for band " +
                                std::to_string(band));
  }
  for (int l = 0; l <= band; ++l) {
    for (int m = -l; m <= l; ++m) coeffs[static_cast<std::size_t>(shIndex(l, m))] *= weights[l];
  }
}

SphereMinimum minimumOnSphere(std::span<const double> coeffs, int gridPoints) {
  checkSquare(coeffs.size(), "sh::minimumOnSphere");
  gridPoints = std::max(gridPoints, 16);
  constexpr int kCandidates = 8;
  std::vector<std::pair<double, Vec3>> best;
  for (int i = 0; i < gridPoints; ++i) {
    const Vec3 d = fibonacciPoint(i, gridPoints);
    const double v = evalSum(coeffs, d);
    if (static_cast<int>(best.size()) < kCandidates || v < best.back().first) {
      best.emplace_back(v, d);
      std::sort(best.begin(), best.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      if (static_cast<int>(best.size()) > kCandidates) best.pop_back();
    }
  }
  SphereMinimum result{best.front().first, best.front().second};
  // Compass (pattern) search on the tangent plane from each candidate; a quadratic minimum converges to the step².
  for (auto [value, d] : best) {
    double step = 2 * std::sqrt(4 * kPi / gridPoints);
    while (step > 1e-8) {
      const Vec3 t1 = (std::abs(d.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX()).cross(d).normalized();
      const Vec3 t2 = d.cross(t1);
      bool moved = false;
      for (int k = 0; k < 8; ++k) {
        const double a = k * kPi / 4;
        const Vec3 cand = (d + step * (std::cos(a) * t1 + std::sin(a) * t2)).normalized();
        const double v = evalSum(coeffs, cand);
        if (v < value) {
          value = v;
          d = cand;
          moved = true;
          break;
        }
      }
      if (!moved) step *= 0.5;
    }
    if (value < result.value) result = {value, d};
  }
  return result;
}

Result<double> nonNegativeWindowWidth(std::span<const double> coeffs, Window window, bool irradiance) {
  const int band = bandOfCount(coeffs.size());
  if (band < 0) return makeError("sh::nonNegativeWindowWidth: coefficient count is not (L+1)^2");
  if (window == Window::None) return makeError("sh::nonNegativeWindowWidth: Window::None has no width to choose");
  for (double c : coeffs) {
    if (!std::isfinite(c)) return makeError("sh::nonNegativeWindowWidth: non-finite coefficient");
  }
  if (coeffs[0] < 0) {
    return makeError("sh::nonNegativeWindowWidth: negative DC term " + std::to_string(coeffs[0]) +
                     ": the mean is negative, no window can make the reconstruction non-negative");
  }
  auto minimumAt = [&](double w) {
    Coeffs c(coeffs.begin(), coeffs.end());
    applyBandWeights(c, windowWeights(window, band, w));
    if (irradiance) convolveIrradiance(c);
    return minimumOnSphere(c, 1024).value;
  };
  // Tolerance: rounding of a non-negative reconstruction can give −1e-16 × DC.
  const double tol = 1e-12 * std::abs(coeffs[0]);
  double hi = 4.0 * (band + 1);
  if (minimumAt(hi) >= -tol) return hi;
  double lo = 1e-3;               // every family keeps only the DC term here: non-negative because c_00 >= 0
  for (int i = 0; i < 24; ++i) {  // width to 4(L+1)/2^24
    const double mid = 0.5 * (lo + hi);
    if (minimumAt(mid) >= -tol) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

Result<double> windowNonNegative(CoeffsRgb& c, Window window, bool irradiance) {
  double smallest = 1e300;
  for (auto& ch : c.channel) {
    auto w = nonNegativeWindowWidth(ch, window, irradiance);
    if (!w) return w.error();
    applyBandWeights(ch, windowWeights(window, bandOfCount(ch.size()), *w));
    smallest = std::min(smallest, *w);
  }
  return smallest;
}

std::vector<double> capZonal(double alpha, int maxBand) {
  if (maxBand < 0) throw std::invalid_argument("sh::capZonal: negative band");
  const double c = std::cos(alpha);
  std::vector<double> p(static_cast<std::size_t>(maxBand + 2));
  p[0] = 1;
  p[1] = c;
  for (int l = 2; l <= maxBand + 1; ++l) p[l] = ((2.0 * l - 1) * c * p[l - 1] - (l - 1.0) * p[l - 2]) / l;
  std::vector<double> z(static_cast<std::size_t>(maxBand + 1));
  // (1 − cos α) written as 2 sin²(α/2) to keep its relative precision for a tiny sun.
  const double oneMinusC = 2 * std::sin(alpha / 2) * std::sin(alpha / 2);
  z[0] = std::sqrt(kPi) * oneMinusC;
  for (int l = 1; l <= maxBand; ++l) {
    z[l] = 2 * kPi * std::sqrt((2.0 * l + 1) / (4 * kPi)) * (p[l - 1] - p[l + 1]) / (2.0 * l + 1);
  }
  return z;
}

void rotateZonal(std::span<const double> zonal, const Vec3& unitAxis, std::span<double> out) {
  if (zonal.empty()) throw std::invalid_argument("sh::rotateZonal: no zonal coefficients");
  const int band = static_cast<int>(zonal.size()) - 1;
  if (out.size() != static_cast<std::size_t>(shCount(band))) {
    throw std::invalid_argument("sh::rotateZonal: output holds " + std::to_string(out.size()) + ", band " +
                                std::to_string(band) + " needs " + std::to_string(shCount(band)));
  }
  evalBasis(unitAxis, band, out);
  for (int l = 0; l <= band; ++l) {
    const double k = std::sqrt(4 * kPi / (2.0 * l + 1)) * zonal[static_cast<std::size_t>(l)];
    for (int m = -l; m <= l; ++m) out[static_cast<std::size_t>(shIndex(l, m))] *= k;
  }
}

void addDeltaLight(std::span<double> coeffs, const Vec3& unitDir, double intensity) {
  checkSquare(coeffs.size(), "sh::addDeltaLight");
  const int band = bandOfCount(coeffs.size());
  std::vector<double> y(coeffs.size());
  evalBasis(unitDir, band, y);
  for (std::size_t i = 0; i < coeffs.size(); ++i) coeffs[i] += intensity * y[i];
}

}  // namespace facelight::sh
