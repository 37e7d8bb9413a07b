#pragma once
// Rotation of real SH coefficients: Ivanic & Ruedenberg 1996, J. Phys. Chem. 100:6342, Tables 1–2, with the
// corrections of J. Phys. Chem. A 1998, 102:9099 and the further fix of the V term for m < 0 noted in
// google/spherical-harmonics (both the paper and the errata misprint it; numerics.md §1.4).
//
// Semantics: applying the rotation for R to the coefficients of f gives the coefficients of g(s) = f(R⁻¹ s),
// i.e. the function is carried along by R (a light at direction d moves to R d).
// Precision (numerics.md §1.4, checked in tests/sh/sh_rotation_test.cpp): double < 2e-13 to band 40 for any
// rotation; it degrades exponentially for large angles beyond (1e-11 at l = 60). Re-derive from the absolute
// orientation rather than composing many small rotations.
//
// The zonal fast path (Sloan, "Stupid Spherical Harmonics Tricks", GDC 2008): a function symmetric about an axis
// d with zonal coefficients z_l has f_lm = sqrt(4π/(2l+1)) z_l Y_lm(d): O(L²), no matrices (see sh_filter.hpp).
#include <Eigen/Core>
#include <span>
#include <vector>

#include "facelight/core/result.hpp"
#include "facelight/render/sh_coeffs.hpp"

namespace facelight::sh {

class Rotation {
 public:
  /// Rejects a matrix that is not orthonormal (|RRᵀ − I|max > 1e-6), a reflection (det < 0: the recursion would
  /// silently give garbage), non-finite entries and maxBand outside [0, kMaxRotationBand].
  [[nodiscard]] static Result<Rotation> fromMatrix(const Mat3& r, int maxBand);
  /// Rejects a quaternion whose norm differs from 1 by more than 1e-6 (normalise it yourself if you mean to).
  [[nodiscard]] static Result<Rotation> fromQuaternion(const Quat& q, int maxBand);

  [[nodiscard]] int maxBand() const { return static_cast<int>(bands_.size()) - 1; }
  /// The (2l+1) × (2l+1) matrix of band l; row and column k stand for m = k − l.
  [[nodiscard]] const Eigen::MatrixXd& band(int l) const { return bands_[static_cast<std::size_t>(l)]; }

  /// out = R in, band by band; in.size() must be a square <= shCount(maxBand()) and out.size() == in.size().
  /// In-place (the same span) is allowed. Throws std::invalid_argument on size mismatch.
  void apply(std::span<const double> in, std::span<double> out) const;
  void apply(CoeffsRgb& c) const;

 private:
  std::vector<Eigen::MatrixXd> bands_;
};

inline constexpr int kMaxRotationBand = 60;

}  // namespace facelight::sh
