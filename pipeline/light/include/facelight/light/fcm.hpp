#pragma once
// Fuzzy c-means (Bezdek 1981; Bezdek, Ehrlich & Full 1984, "FCM: the fuzzy c-means clustering algorithm").
//   J_m = Σ_i Σ_j w_j u_ij^m ‖x_j − c_i‖²,  Σ_i u_ij = 1,  m > 1
//   c_i = Σ_j w_j u_ij^m x_j / Σ_j w_j u_ij^m
//   u_ij = 1 / Σ_k (d_ij / d_kj)^{2/(m−1)}
// computed in a form that cannot overflow or divide by zero:
//   - distances are divided by the smallest distance of the point first, and the powers taken in the log domain;
//   - a point that coincides with one or more centres gets Bezdek's rule: u = 1/|I_j| on those centres, 0 elsewhere;
//   - the points are first moved and scaled (by a power of two, exact) into [−1, 1], so the result does not depend
//     on their scale: squared distances of tiny coordinates (1e-170) no longer underflow to 0, merging distinct
//     clusters, nor do huge ones (1e200) overflow (tests/stability, FCM rows).
// Optional per-point weights w_j ≥ 0 (pixel intensities for the thesis's intensity vectors). Deterministic: the
// initial centres come from a seeded k-means++ pick, so the same seed gives the same result.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace facelight::light {

struct FcmSettings {
  int clusters = 2;
  double fuzziness = 2.0;  ///< m > 1
  int maxIterations = 100;
  double tolerance = 1e-6;  ///< stop when max |ΔU| < tolerance
  std::uint64_t seed = 1;
};

struct FcmResult {
  Eigen::MatrixXd centres;      ///< clusters × dim
  Eigen::MatrixXd memberships;  ///< clusters × points
  int iterations = 0;
  bool converged = false;
  double objective = 0;
  /// Fuzzy partition coefficient trace(U Uᵀ)/N in [1/c, 1].
  double partitionCoefficient = 0;
};

/// Points are the columns of `points` (dim × N). Non-finite points are rejected: the call returns an empty result
/// (centres with 0 rows) — callers filter NaN pixels before clustering. clusters is clamped to [1, N].
[[nodiscard]] FcmResult fuzzyCMeans(const Eigen::MatrixXd& points, const FcmSettings& settings,
                                    const std::vector<double>& weights = {});

/// Bezdek memberships of one point given squared distances to each centre (exposed for tests).
void fcmMemberships(const Eigen::VectorXd& squaredDistances, double fuzziness, Eigen::Ref<Eigen::VectorXd> out);

}  // namespace facelight::light
