// Ivanic & Ruedenberg 1996 (J. Phys. Chem. 100:6342) recursion for real SH rotation matrices, with the 1998
// errata (J. Phys. Chem. A 102:9099) and the corrected V term for m < 0 (see sh_rotation.hpp).
#include "facelight/render/sh_rotation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "facelight/render/sh.hpp"

namespace facelight::sh {
namespace {

// Centred access: element (m, n) of band l's matrix, m, n in [−l, l].
double at(const Eigen::MatrixXd& b, int l, int m, int n) { return b(m + l, n + l); }

// The P function of Ivanic & Ruedenberg Table 2.
double pFn(const std::vector<Eigen::MatrixXd>& r, int i, int a, int b, int l) {
  const Eigen::MatrixXd& r1 = r[1];
  const Eigen::MatrixXd& rl = r[static_cast<std::size_t>(l - 1)];
  if (b == l) return at(r1, 1, i, 1) * at(rl, l - 1, a, l - 1) - at(r1, 1, i, -1) * at(rl, l - 1, a, -l + 1);
  if (b == -l) return at(r1, 1, i, 1) * at(rl, l - 1, a, -l + 1) + at(r1, 1, i, -1) * at(rl, l - 1, a, l - 1);
  return at(r1, 1, i, 0) * at(rl, l - 1, a, b);
}

double uFn(const std::vector<Eigen::MatrixXd>& r, int m, int n, int l) { return pFn(r, 0, m, n, l); }

double vFn(const std::vector<Eigen::MatrixXd>& r, int m, int n, int l) {
  if (m == 0) return pFn(r, 1, 1, n, l) + pFn(r, -1, -1, n, l);
  if (m > 0) {
    const double d = m == 1 ? 1.0 : 0.0;
    return pFn(r, 1, m - 1, n, l) * std::sqrt(1 + d) - pFn(r, -1, -m + 1, n, l) * (1 - d);
  }
  // The corrected form (both the paper and the errata misprint this case).
  const double d = m == -1 ? 1.0 : 0.0;
  return pFn(r, 1, m + 1, n, l) * (1 - d) + pFn(r, -1, -m - 1, n, l) * std::sqrt(1 + d);
}

double wFn(const std::vector<Eigen::MatrixXd>& r, int m, int n, int l) {
  if (m > 0) return pFn(r, 1, m + 1, n, l) + pFn(r, -1, -m - 1, n, l);
  return pFn(r, 1, m - 1, n, l) - pFn(r, -1, -m + 1, n, l);  // m < 0 (w = 0 for m = 0, never called)
}

}  // namespace

Result<Rotation> Rotation::fromMatrix(const Mat3& m, int maxBand) {
  if (maxBand < 0 || maxBand > kMaxRotationBand) {
    return makeError("sh::Rotation: maxBand " + std::to_string(maxBand) + " outside [0, " +
                     std::to_string(kMaxRotationBand) + "]");
  }
  if (!m.allFinite()) return makeError("sh::Rotation: rotation matrix has non-finite entries");
  const double orth = (m * m.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-6) {
    return makeError("sh::Rotation: matrix is not orthonormal (|RR^T - I|max = " + std::to_string(orth) + ")");
  }
  if (m.determinant() < 0) {
    return makeError("sh::Rotation: matrix has det < 0 (a reflection, not a rotation)");
  }
  Rotation rot;
  rot.bands_.resize(static_cast<std::size_t>(maxBand + 1));
  rot.bands_[0] = Eigen::MatrixXd::Constant(1, 1, 1.0);
  if (maxBand == 0) return rot;
  // Band 1 with the CS phase (numerics.md §1.4, as google ComputeBandRotation): the band-1 functions are
  // (Y_1,-1, Y_1,0, Y_1,1) = sqrt(3/4π)(−y, z, −x), so R^1 is R permuted to the order (y, z, x) with the sign of
  // each entry that pairs x or y with z flipped. Checked against re-projection in tests/sh/sh_rotation_test.cpp.
  Eigen::MatrixXd& r1 = rot.bands_[1];
  r1.resize(3, 3);
  r1(0, 0) = m(1, 1);
  r1(0, 1) = -m(1, 2);
  r1(0, 2) = m(1, 0);
  r1(1, 0) = -m(2, 1);
  r1(1, 1) = m(2, 2);
  r1(1, 2) = -m(2, 0);
  r1(2, 0) = m(0, 1);
  r1(2, 1) = -m(0, 2);
  r1(2, 2) = m(0, 0);
  for (int l = 2; l <= maxBand; ++l) {
    Eigen::MatrixXd& rl = rot.bands_[static_cast<std::size_t>(l)];
    rl.resize(2 * l + 1, 2 * l + 1);
    for (int mm = -l; mm <= l; ++mm) {
      for (int n = -l; n <= l; ++n) {
        const double d = mm == 0 ? 1.0 : 0.0;
        const int am = std::abs(mm);
        const double denom = std::abs(n) == l ? 2.0 * l * (2.0 * l - 1) : double(l + n) * double(l - n);
        const double u = std::sqrt(double(l + mm) * double(l - mm) / denom);
        const double v = 0.5 * std::sqrt((1 + d) * double(l + am - 1) * double(l + am) / denom) * (1 - 2 * d);
        const double w = -0.5 * std::sqrt(double(l - am - 1) * double(l - am) / denom) * (1 - d);
        double value = 0;
        // Evaluate a term only where its coefficient is non-zero: elsewhere its indices leave the band.
        if (u != 0) value += u * uFn(rot.bands_, mm, n, l);
        if (v != 0) value += v * vFn(rot.bands_, mm, n, l);
        if (w != 0) value += w * wFn(rot.bands_, mm, n, l);
        rl(mm + l, n + l) = value;
      }
    }
  }
  return rot;
}

Result<Rotation> Rotation::fromQuaternion(const Quat& q, int maxBand) {
  const double norm = q.norm();
  if (!std::isfinite(norm) || std::abs(norm - 1) > 1e-6) {
    return makeError("sh::Rotation: quaternion norm " + std::to_string(norm) + " is not 1 (|q| - 1 > 1e-6)");
  }
  return fromMatrix(q.normalized().toRotationMatrix(), maxBand);
}

void Rotation::apply(std::span<const double> in, std::span<double> out) const {
  const int band = bandOfCount(in.size());
  if (band < 0 || band > maxBand() || out.size() != in.size()) {
    throw std::invalid_argument("sh::Rotation::apply: " + std::to_string(in.size()) + " coefficients in, " +
                                std::to_string(out.size()) + " out, rotation built for band " +
                                std::to_string(maxBand()));
  }
  double tmp[2 * kMaxRotationBand + 1];
  for (int l = 0; l <= band; ++l) {
    const Eigen::MatrixXd& r = bands_[static_cast<std::size_t>(l)];
    const int off = l * l;
    for (int i = 0; i <= 2 * l; ++i) {
      double s = 0;
      for (int j = 0; j <= 2 * l; ++j) s += r(i, j) * in[static_cast<std::size_t>(off + j)];
      tmp[i] = s;
    }
    for (int i = 0; i <= 2 * l; ++i) out[static_cast<std::size_t>(off + i)] = tmp[i];
  }
}

void Rotation::apply(CoeffsRgb& c) const {
  for (auto& ch : c.channel) apply(ch, ch);
}

}  // namespace facelight::sh
