#pragma once
// Real spherical harmonics: evaluation of the basis by the stable, fully normalised recurrence.
//
// Conventions (pipeline/core conventions.hpp, DESIGN.md §3): real, orthonormal SH on the unit sphere, index
// i = l(l+1)+m, bands 0..L hold (L+1)^2 values, the Condon–Shortley phase (−1)^m IS included, so
//   Y_1,-1 = −sqrt(3/4π) y,  Y_1,0 = sqrt(3/4π) z,  Y_1,1 = −sqrt(3/4π) x   (as google/spherical-harmonics, Filament).
// Tables made without the phase (Ramamoorthi–Hanrahan 2001, the Orange Book) are converted at the edge with
// toCondonShortley()/fromCondonShortley() (odd m change sign).
//
// Evaluation (numerics.md §1.2; Holmes & Featherstone 2002, J. Geodesy 76:279, eqs. 11–13, without their scaling):
//   Q̄_00 = 1/sqrt(4π),  Q̄_mm = −sqrt((2m+1)/(2m)) Q̄_(m−1)(m−1),  Q̄_(m+1)m = sqrt(2m+3) z Q̄_mm,
//   Q̄_lm = a_lm (z Q̄_(l−1)m − b_lm Q̄_(l−2)m),  a_lm = sqrt((4l²−1)/(l²−m²)),  b_lm = sqrt(((l−1)²−m²)/(4(l−1)²−1)),
// where Q̄_lm = K_lm P_l^m(z) / sin^m θ. The factor sin^m θ {cos mφ, sin mφ} = {Re, Im} (x + i y)^m is built by complex
// recurrence from x and y (as Filament's CubemapSH::computeShBasis), so no angle, no atan2 and no division by
// sin θ is needed: the poles θ = 0, π are exact (every m ≠ 0 term is exactly 0 there).
//
// Precision (measured in tests/sh/sh_basis_test.cpp against an independent long-double factorial-formula
// reference; see render/sh/README.md): double stays below 1e-13 absolute through band 40 and is valid well past
// band 30; the float overload rounds the double values, so it is within float's rounding at every band.
#include <span>

#include "facelight/core/conventions.hpp"

namespace facelight::sh {

/// Largest band the evaluation accepts (the recurrence itself is stable far beyond; this bounds table sizes).
inline constexpr int kMaxBand = 200;

/// Writes Y_lm(dir) for l = 0..maxBand into out[shIndex(l, m)]; out.size() must be >= shCount(maxBand).
/// `unitDir` should be unit length; a non-unit, non-zero vector is normalised first. A zero or non-finite vector
/// has no direction: every output is NaN. Throws std::invalid_argument for maxBand outside [0, kMaxBand] or a
/// too-small span (programming errors, checked in every build).
void evalBasis(const Vec3& unitDir, int maxBand, std::span<double> out);
/// Float output: the same recurrence run in double and rounded once, so every accepted band is exact to float's
/// rounding. (In float arithmetic the recurrence's pole values Q̄_lm pass float's range by band ~185, ∞·0 = NaN at
/// the poles, and its error reaches 6e-4 by band 100: tests/stability, SH rows.)
void evalBasis(const Vec3f& unitDir, int maxBand, std::span<float> out);

/// Converts coefficients between a basis without the Condon–Shortley phase and ours: negates every odd-m term.
/// The operation is its own inverse; both names exist so call sites say which way they go.
void toCondonShortley(std::span<double> coeffs);
inline void fromCondonShortley(std::span<double> coeffs) { toCondonShortley(coeffs); }

/// Band of a coefficient count: returns L with (L+1)^2 == count, or −1 when count is not a square.
[[nodiscard]] int bandOfCount(std::size_t count);

}  // namespace facelight::sh
