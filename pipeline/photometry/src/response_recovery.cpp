#include "facelight/photometry/response_recovery.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <set>
#include <string>

namespace facelight::photometry {

Result<CameraResponse> ResponseRecovery::asResponse() const {
  if (logExposureOfCode.size() < 2) return makeError("no recovered response");
  std::vector<double> lin(logExposureOfCode.size());
  double prev = 0;
  for (std::size_t z = 0; z < lin.size(); ++z) {
    double v = std::exp(logExposureOfCode[z]);
    if (!std::isfinite(v)) return makeError("recovered g(" + std::to_string(z) + ") is not finite");
    if (z > 0 && v <= prev) v = prev * (1 + 1e-9) + 1e-300;
    lin[z] = prev = v;
  }
  return CameraResponse::table(std::move(lin));
}

Result<ResponseRecovery> recoverResponseDebevecMalik(const std::vector<std::vector<int>>& codes,
                                                     const std::vector<double>& times, int levels, double lambda) {
  if (levels < 4 || levels > 4096) return makeError("levels " + std::to_string(levels) + " is outside [4, 4096]");
  if (!std::isfinite(lambda) || lambda < 0) return makeError("smoothness λ must be finite and ≥ 0");
  const std::size_t n = codes.size(), p = times.size();
  if (n < 2 || p < 2) return makeError("a bracket needs at least 2 pixels and 2 images");
  for (std::size_t j = 0; j < p; ++j)
    if (!std::isfinite(times[j]) || times[j] <= 0)
      return makeError("exposure time " + std::to_string(j) + " must be finite and > 0");
  std::set<int> seen;
  for (std::size_t i = 0; i < n; ++i) {
    if (codes[i].size() != p)
      return makeError("pixel " + std::to_string(i) + " has " + std::to_string(codes[i].size()) + " codes, not " +
                       std::to_string(p));
    for (int z : codes[i]) {
      if (z < 0 || z >= levels)
        return makeError("pixel " + std::to_string(i) + ": code " + std::to_string(z) + " is outside [0, levels)");
      seen.insert(z);
    }
  }
  if (seen.size() < 3) return makeError("the bracket shows fewer than 3 distinct codes: g is not determined");

  const int zMax = levels - 1, zMid = levels / 2;
  auto w = [&](int z) { return static_cast<double>(z <= zMid ? z + 1 : zMax - z + 1); };
  const auto L = static_cast<Eigen::Index>(levels), N = static_cast<Eigen::Index>(n);
  const Eigen::Index rows = N * static_cast<Eigen::Index>(p) + 1 + (L - 2), cols = L + N;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, cols);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(rows);
  Eigen::Index k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < p; ++j, ++k) {
      const int z = codes[i][j];
      const double wij = w(z);
      A(k, z) = wij;
      A(k, L + static_cast<Eigen::Index>(i)) = -wij;
      b(k) = wij * std::log(times[j]);
    }
  }
  A(k, zMid) = 1;  // g(z_mid) = 0
  ++k;
  const double sl = std::sqrt(lambda);
  for (int z = 1; z < zMax; ++z, ++k) {
    const double wz = sl * w(z);
    A(k, z - 1) = wz;
    A(k, z) = -2 * wz;
    A(k, z + 1) = wz;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < cols) return makeError("the bracket does not determine g (rank " + std::to_string(qr.rank()) + ")");
  const Eigen::VectorXd x = qr.solve(b);
  if (!x.allFinite()) return makeError("the response solve gave non-finite values");
  ResponseRecovery r;
  r.logExposureOfCode.assign(x.data(), x.data() + L);
  r.logIrradiance.assign(x.data() + L, x.data() + cols);
  return r;
}

}  // namespace facelight::photometry
