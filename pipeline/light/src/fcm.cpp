#include "facelight/light/fcm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace facelight::light {

void fcmMemberships(const Eigen::VectorXd& d2, double m, Eigen::Ref<Eigen::VectorXd> u) {
  const Eigen::Index c = d2.size();
  // Coincident centres: Bezdek's rule.
  int zeros = 0;
  for (Eigen::Index i = 0; i < c; ++i) zeros += d2[i] <= 0.0 ? 1 : 0;
  if (zeros > 0) {
    for (Eigen::Index i = 0; i < c; ++i) u[i] = d2[i] <= 0.0 ? 1.0 / zeros : 0.0;
    return;
  }
  // u_i = 1 / Σ_k (d_i²/d_k²)^{1/(m−1)}. With r_i = ln d_i² − ln d_min², u_i = e^{−r_i/(m−1)} / Σ_k e^{−r_k/(m−1)}:
  // a softmax of −r/(m−1), stable for m → 1⁺ (hard limit) and m → ∞ (uniform).
  const double dmin = d2.minCoeff();
  const double e = 1.0 / (m - 1.0);
  double sum = 0;
  for (Eigen::Index i = 0; i < c; ++i) {
    u[i] = std::exp(-e * (std::log(d2[i]) - std::log(dmin)));
    sum += u[i];
  }
  u /= sum;
}

namespace {

/// The points moved and scaled into [−1, 1]: shift = the per-axis midpoint of their range, scale = a power of two
/// (exact) with max |x − shift| / scale in [0.5, 1). FCM is invariant under this, but the arithmetic is not: squared
/// distances of points at 1e-170 underflow to 0 (every point then "coincides" with every centre, Bezdek's rule
/// gives u = 1/c, and distinct clusters merge), and at 1e200 they overflow to ∞ (∞/∞ = NaN).
struct Normalised {
  Eigen::MatrixXd points;
  Eigen::VectorXd shift;
  int exponent = 0;  ///< scale = 2^exponent
};

Normalised normalise(const Eigen::MatrixXd& X) {
  Normalised out;
  const Eigen::VectorXd lo = X.rowwise().minCoeff(), hi = X.rowwise().maxCoeff();
  out.shift = 0.5 * lo + 0.5 * hi;  // halves first: lo + hi may overflow
  out.points = X.colwise() - out.shift;
  const double extent = out.points.cwiseAbs().maxCoeff();
  if (extent > 0 && std::isfinite(extent)) {
    std::frexp(extent, &out.exponent);  // extent = f · 2^e, f in [0.5, 1)
    for (Eigen::Index k = 0; k < out.points.size(); ++k)
      out.points.data()[k] = std::ldexp(out.points.data()[k], -out.exponent);
  }
  return out;
}

FcmResult clusterNormalised(const Eigen::MatrixXd& X, const FcmSettings& s, const std::vector<double>& weights);

}  // namespace

FcmResult fuzzyCMeans(const Eigen::MatrixXd& X, const FcmSettings& s, const std::vector<double>& weights) {
  if (X.cols() == 0 || !X.allFinite() || !(s.fuzziness > 1.0)) return {};
  for (double w : weights)
    if (!std::isfinite(w) || w < 0) return {};
  const Normalised nx = normalise(X);
  FcmResult r = clusterNormalised(nx.points, s, weights);
  // Back to the caller's units: centres scaled and shifted, the objective (squared distances) scaled by 4^e.
  for (Eigen::Index k = 0; k < r.centres.size(); ++k)
    r.centres.data()[k] = std::ldexp(r.centres.data()[k], nx.exponent);
  r.centres.rowwise() += nx.shift.transpose();
  r.objective = std::ldexp(r.objective, 2 * nx.exponent);
  return r;
}

namespace {

FcmResult clusterNormalised(const Eigen::MatrixXd& X, const FcmSettings& s, const std::vector<double>& weights) {
  FcmResult r;
  const Eigen::Index n = X.cols();
  const Eigen::Index dim = X.rows();
  const int c = std::clamp<int>(s.clusters, 1, static_cast<int>(n));
  auto weight = [&](Eigen::Index j) { return weights.empty() ? 1.0 : weights[static_cast<std::size_t>(j)]; };

  // k-means++ seeding (Arthur & Vassilvitskii 2007), deterministic from the seed.
  std::mt19937_64 rng(s.seed);
  r.centres.resize(c, dim);
  std::uniform_int_distribution<Eigen::Index> pick(0, n - 1);
  r.centres.row(0) = X.col(pick(rng)).transpose();
  Eigen::VectorXd best = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  for (int i = 1; i < c; ++i) {
    double total = 0;
    for (Eigen::Index j = 0; j < n; ++j) {
      best[j] = std::min(best[j], (X.col(j).transpose() - r.centres.row(i - 1)).squaredNorm());
      total += best[j] * std::max(weight(j), 1e-300);
    }
    Eigen::Index chosen = 0;
    if (total > 0) {
      double t = std::uniform_real_distribution<double>(0, total)(rng);
      for (Eigen::Index j = 0; j < n; ++j) {
        t -= best[j] * std::max(weight(j), 1e-300);
        if (t <= 0) {
          chosen = j;
          break;
        }
        chosen = j;
      }
    } else {
      chosen = pick(rng);  // all points coincide with the centres so far
    }
    r.centres.row(i) = X.col(chosen).transpose();
  }

  r.memberships = Eigen::MatrixXd::Zero(c, n);
  Eigen::MatrixXd prev = r.memberships;
  Eigen::VectorXd d2(c);
  for (r.iterations = 1; r.iterations <= s.maxIterations; ++r.iterations) {
    for (Eigen::Index j = 0; j < n; ++j) {
      for (int i = 0; i < c; ++i) d2[i] = (X.col(j).transpose() - r.centres.row(i)).squaredNorm();
      fcmMemberships(d2, s.fuzziness, r.memberships.col(j));
    }
    // Centre update; a centre with no membership mass keeps its place rather than becoming 0/0.
    for (int i = 0; i < c; ++i) {
      Eigen::RowVectorXd num = Eigen::RowVectorXd::Zero(dim);
      double den = 0;
      for (Eigen::Index j = 0; j < n; ++j) {
        const double u = r.memberships(i, j);
        const double um = weight(j) * (s.fuzziness == 2.0 ? u * u : std::pow(u, s.fuzziness));
        num += um * X.col(j).transpose();
        den += um;
      }
      if (den > 0) r.centres.row(i) = num / den;
    }
    const double change = (r.memberships - prev).cwiseAbs().maxCoeff();
    prev = r.memberships;
    if (change < s.tolerance) {
      r.converged = true;
      break;
    }
  }
  r.iterations = std::min(r.iterations, s.maxIterations);
  r.objective = 0;
  for (Eigen::Index j = 0; j < n; ++j)
    for (int i = 0; i < c; ++i)
      r.objective += weight(j) * std::pow(r.memberships(i, j), s.fuzziness) *
                     (X.col(j).transpose() - r.centres.row(i)).squaredNorm();
  r.partitionCoefficient = (r.memberships.array().square().sum()) / static_cast<double>(n);
  return r;
}

}  // namespace

}  // namespace facelight::light
