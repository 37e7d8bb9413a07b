// Real SH evaluation (render/sh) at its stiff inputs: the poles and their neighbourhood at the highest accepted
// band, generic directions at bands 8/30/100, parity, a zero vector. Double and float (the float overload).
// References: at the poles the closed form Y_l0(±z) = (±1)^l √((2l+1)/4π), Y_lm = 0 for m ≠ 0; elsewhere the fully
// normalised recurrence of numerics.md §1.2 (P̄_lm with sin θ inside it, a different form from the code's Q̄_lm) in
// long double.
#include <gtest/gtest.h>

#include <vector>

#include "facelight/render/sh.hpp"
#include "table.hpp"

namespace facelight::sh {
namespace {

using stability::record;
using stability::sci;

constexpr long double kPiL = 3.141592653589793238462643383279502884L;

/// Y_lm(d) for every l <= band, m, by the P̄ recurrence in long double (CS phase included).
std::vector<long double> reference(const Vec3& d, int band) {
  const long double x = d.x(), y = d.y(), z = d.z(), s = std::sqrt(x * x + y * y);
  const long double phi = s > 0 ? std::atan2(y, x) : 0.0L;
  std::vector<long double> out(static_cast<std::size_t>(shCount(band)), 0.0L);
  long double pmm = 1 / std::sqrt(4 * kPiL);
  for (int m = 0; m <= band; ++m) {
    if (m > 0) pmm *= -std::sqrt((2.0L * m + 1) / (2.0L * m)) * s;
    auto store = [&](int l, long double p) {
      if (m == 0) {
        out[static_cast<std::size_t>(shIndex(l, 0))] = p;
      } else {
        out[static_cast<std::size_t>(shIndex(l, m))] = std::sqrt(2.0L) * p * std::cos(m * phi);
        out[static_cast<std::size_t>(shIndex(l, -m))] = std::sqrt(2.0L) * p * std::sin(m * phi);
      }
    };
    store(m, pmm);
    if (m == band) break;
    long double p2 = pmm, p1 = std::sqrt(2.0L * m + 3) * z * pmm;
    store(m + 1, p1);
    for (int l = m + 2; l <= band; ++l) {
      const long double a = std::sqrt((4.0L * l * l - 1) / (1.0L * l * l - 1.0L * m * m));
      const long double b = std::sqrt(((l - 1.0L) * (l - 1.0L) - 1.0L * m * m) / (4.0L * (l - 1.0L) * (l - 1.0L) - 1));
      const long double p = a * (z * p1 - b * p2);
      store(l, p);
      p2 = p1;
      p1 = p;
    }
  }
  return out;
}

/// Max |Y − reference| over the directions, double and float paths (NaN if any output is not finite).
std::pair<double, double> maxError(const std::vector<Vec3>& dirs, int band, bool closedFormAtPoles) {
  double ed = 0, ef = 0;
  std::vector<double> yd(static_cast<std::size_t>(shCount(band)));
  std::vector<float> yf(yd.size());
  for (const Vec3& d : dirs) {
    evalBasis(d, band, yd);
    // The float path sees the float-rounded direction: its reference is taken there.
    const Vec3f d32 = d.cast<float>();
    // Read back through volatile: GCC at -O2 otherwise kept the unrounded doubles for df (measured: df == d).
    volatile float vx = d32.x(), vy = d32.y(), vz = d32.z();
    const Vec3 df(vx, vy, vz);
    evalBasis(d32, band, yf);
    std::vector<long double> rd = reference(d, band), rf = reference(df.normalized(), band);
    if (closedFormAtPoles) {
      for (int l = 0; l <= band; ++l) {
        for (int m = -l; m <= l; ++m) {
          const long double v =
              m != 0 ? 0.0L : ((d.z() < 0 && l % 2) ? -1 : 1) * std::sqrt((2.0L * l + 1) / (4 * kPiL));
          rd[static_cast<std::size_t>(shIndex(l, m))] = rf[static_cast<std::size_t>(shIndex(l, m))] = v;
        }
      }
    }
    for (std::size_t i = 0; i < yd.size(); ++i) {
      const double a = std::abs(static_cast<double>(yd[i] - rd[i])), b = std::abs(static_cast<double>(yf[i] - rf[i]));
      ed = std::isfinite(yd[i]) ? std::max(ed, a) : NAN;
      ef = std::isfinite(yf[i]) ? std::max(ef, b) : NAN;
      if (std::isnan(ed) || std::isnan(ef)) return {ed, ef};
    }
  }
  return {ed, ef};
}

TEST(StabilitySh, ThePolesAtTheHighestBand) {
  // Before the fix the float path ran the recurrence in float: Q̄_lm passes float's range by band ~185, ∞·0 = NaN.
  const auto [d, f] = maxError({Vec3(0, 0, 1), Vec3(0, 0, -1)}, kMaxBand, true);
  record({"render/sh", "the poles θ = 0, π at band " + std::to_string(kMaxBand), "(0, 0, ±1)",
          "closed form: Y_l0 = (±1)^l √((2l+1)/4π), m ≠ 0 exactly 0", sci(d), sci(f),
          "double < 1e-11, float < 1e-6 (5.6 · 2^-24)", d < 1e-11 && f < 1e-6});
  for (const double theta : {1e-8, 1e-3, 0.05, kPi - 1e-6}) {
    const Vec3 dir(std::sin(theta) * std::cos(0.7), std::sin(theta) * std::sin(0.7), std::cos(theta));
    for (const int band : {100, 185, kMaxBand}) {
      const auto [ed, ef] = maxError({dir}, band, false);
      record(
          {"render/sh",
           "near a pole, θ = " + (theta > 3 ? std::string("π − 1e-6") : sci(theta)) + ", band " + std::to_string(band),
           "φ = 0.7", "P̄ recurrence in long double", sci(ed), sci(ef), "double < 1e-11, float < 1e-6",
           ed < 1e-11 && ef < 1e-6});
    }
  }
}

TEST(StabilitySh, GenericDirectionsAndParity) {
  std::vector<Vec3> dirs;
  for (int i = 0; i < 24; ++i) {  // a Fibonacci spiral
    const double z = 1 - (2 * i + 1) / 24.0, r = std::sqrt(1 - z * z), phi = i * 2.399963229728653;
    dirs.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  for (const int band : {8, 30, 100}) {
    const auto [ed, ef] = maxError(dirs, band, false);
    const double tol = band <= 30 ? 1e-13 : 2e-12;
    record({"render/sh", "24 spiral directions, band " + std::to_string(band), "unit vectors",
            "P̄ recurrence in long double", sci(ed), sci(ef), "double < " + sci(tol) + ", float < 1e-6",
            ed < tol && ef < 1e-6});
  }
  // Y_lm(−d) = (−1)^l Y_lm(d), band 20.
  const Vec3 a = Vec3(0.3, -0.5, 0.8).normalized();
  std::vector<double> ya(static_cast<std::size_t>(shCount(20))), yn(ya.size());
  evalBasis(a, 20, ya);
  evalBasis(Vec3(-a), 20, yn);
  double worst = 0;
  for (int l = 0; l <= 20; ++l)
    for (int m = -l; m <= l; ++m) {
      const auto i = static_cast<std::size_t>(shIndex(l, m));
      worst = std::max(worst, std::abs(yn[i] - (l % 2 ? -1 : 1) * ya[i]));
    }
  record({"render/sh", "parity, band 20", "d and −d", "Y_lm(−d) = (−1)^l Y_lm(d)", sci(worst), stability::kNone,
          "< 1e-13", worst < 1e-13});
  std::vector<float> z(static_cast<std::size_t>(shCount(4)));
  evalBasis(Vec3f(0, 0, 0), 4, z);
  bool allNan = true;
  for (float v : z) allNan = allNan && std::isnan(v);
  record({"render/sh", "zero vector", "(0, 0, 0), band 4", "no direction: NaN, documented", stability::kNone,
          allNan ? "all NaN" : "not NaN", "every value NaN", allNan});
}

}  // namespace
}  // namespace facelight::sh
