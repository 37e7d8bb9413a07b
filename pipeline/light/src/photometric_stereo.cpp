#include "facelight/light/photometric_stereo.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

#include "facelight/light/median.hpp"
#include "facelight/light/user_calibration.hpp"

namespace facelight::light {

SubjectSurface photometricStereo(const std::vector<PhotometricImage>& images, int width, int height,
                                 const std::uint8_t* ambient, const PhotometricStereoSettings& s) {
  SubjectSurface out;
  out.width = width;
  out.height = height;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  out.normal.assign(n, Vec3f::Zero());
  out.albedo.assign(n, 0.f);
  out.valid.assign(n, 0);
  out.rmsResidual.assign(n, 0.f);
  const std::size_t k = images.size();
  std::vector<double> value(k);
  std::vector<std::uint8_t> use(k);
  std::vector<double> absres;
  for (std::size_t p = 0; p < n; ++p) {
    const double amb = ambient ? ambient[p] : 0.0;
    int count = 0;
    for (std::size_t j = 0; j < k; ++j) {
      const double raw = images[j].pixels[p];
      value[j] = raw - amb;
      use[j] = (raw < s.saturatedAt && value[j] > s.darkBelow) ? 1 : 0;
      count += use[j];
    }
    Vec3 b = Vec3::Zero();
    bool ok = false;
    for (int pass = 0; pass <= s.refits; ++pass) {
      if (count < s.minSamples) break;
      Mat3 ata = Mat3::Zero();
      Vec3 atb = Vec3::Zero();
      for (std::size_t j = 0; j < k; ++j) {
        if (!use[j]) continue;
        ata += images[j].light * images[j].light.transpose();
        atb += value[j] * images[j].light;
      }
      const Eigen::SelfAdjointEigenSolver<Mat3> eig(ata / count);
      if (eig.eigenvalues()[0] < s.minConditioning) break;
      b = ata.ldlt().solve(atb);
      ok = true;
      if (pass == s.refits) break;
      // Re-select: drop samples in predicted attached shadow and residual outliers (MAD scale, Hampel).
      absres.clear();
      for (std::size_t j = 0; j < k; ++j)
        if (use[j]) absres.push_back(std::abs(value[j] - b.dot(images[j].light)));
      const double sigma = std::max(1.0, 1.4826 * medianOf(absres));
      count = 0;
      for (std::size_t j = 0; j < k; ++j) {
        const double raw = images[j].pixels[p];
        const double pred = b.dot(images[j].light);
        use[j] = (raw < s.saturatedAt && value[j] > s.darkBelow && pred > s.darkBelow &&
                  std::abs(value[j] - pred) < s.outlierSigmas * sigma)
                     ? 1
                     : 0;
        count += use[j];
      }
    }
    const double rho = b.norm();
    if (!ok || rho <= 0 || !std::isfinite(rho)) continue;
    double rss = 0;
    for (std::size_t j = 0; j < k; ++j)
      if (use[j]) rss += std::pow(value[j] - b.dot(images[j].light), 2);
    out.valid[p] = 1;
    out.normal[p] = (b / rho).cast<float>();
    out.albedo[p] = static_cast<float>(rho);
    out.rmsResidual[p] = static_cast<float>(std::sqrt(rss / std::max(1, count)));
  }
  return out;
}

std::vector<float> integrateNormals(int width, int height, const std::vector<Vec3f>& normal,
                                    const std::vector<std::uint8_t>& valid, double maxGradient) {
  // Least squares over the valid region (Horn & Brooks 1986):
  //   Σ (z(x+1,y) − z(x,y) − ½(p(x,y) + p(x+1,y)))² + Σ (z(x,y+1) − z(x,y) − ½(q(x,y) + q(x,y+1)))² + λ Σ z²
  // with p = ∂z/∂x = −n_x/n_z, q = ∂z/∂y = −n_y/n_z (the surface normal ∝ (z_x, z_y, −1) faces the camera), clamped
  // to ±maxGradient where the normal grazes. The small λ fixes the free constant (depth of mean ≈ 0) of each
  // connected region.
  const std::size_t n = static_cast<std::size_t>(width) * height;
  std::vector<int> var(n, -1);
  int nv = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (valid[i]) var[i] = nv++;
  std::vector<float> depth(n, 0.f);
  if (nv == 0) return depth;
  auto grad = [&](std::size_t i, int axis) {
    const Vec3f& nn = normal[i];
    const double nz = std::min(-1e-3, static_cast<double>(nn.z()));
    const double g = -(axis == 0 ? nn.x() : nn.y()) / nz;
    return std::clamp(g, -maxGradient, maxGradient);
  };
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nv);
  const double lambda = 1e-6;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * width + x;
      if (var[i] < 0) continue;
      trip.emplace_back(var[i], var[i], lambda);
      for (int axis = 0; axis < 2; ++axis) {
        const int x2 = x + (axis == 0), y2 = y + (axis == 1);
        if (x2 >= width || y2 >= height) continue;
        const std::size_t j = static_cast<std::size_t>(y2) * width + x2;
        if (var[j] < 0) continue;
        const double g = 0.5 * (grad(i, axis) + grad(j, axis));
        const int a = var[i], b = var[j];
        trip.emplace_back(a, a, 1.0);
        trip.emplace_back(b, b, 1.0);
        trip.emplace_back(a, b, -1.0);
        trip.emplace_back(b, a, -1.0);
        rhs[b] += g;
        rhs[a] -= g;
      }
    }
  }
  Eigen::SparseMatrix<double> A(nv, nv);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(A);
  if (solver.info() != Eigen::Success) return depth;
  const Eigen::VectorXd z = solver.solve(rhs);
  const double mean = z.mean();
  for (std::size_t i = 0; i < n; ++i)
    if (var[i] >= 0) depth[i] = static_cast<float>(z[var[i]] - mean);
  return depth;
}

FaceModel buildMeanFace(const std::vector<SubjectSurface>& subjects, const MeanFaceSettings& s) {
  FaceModel m;
  if (subjects.empty()) return m;
  m.width = subjects[0].width;
  m.height = subjects[0].height;
  m.cropWidth = m.width;
  m.cropHeight = m.height;
  m.scale = 1.0;
  const std::size_t n = static_cast<std::size_t>(m.width) * m.height;
  m.normal.assign(n, Vec3f::Zero());
  m.albedo.assign(n, 0.f);
  m.depth.assign(n, 0.f);
  m.valid.assign(n, 0);
  m.reliability.assign(n, 0.f);
  std::vector<double> subjectMedian;
  for (const auto& sub : subjects) {
    std::vector<double> a;
    for (std::size_t i = 0; i < n; ++i)
      if (sub.valid[i]) a.push_back(sub.albedo[i]);
    subjectMedian.push_back(std::max(1e-9, medianOf(a)));
  }
  std::vector<double> albedos;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 sum = Vec3::Zero();
    albedos.clear();
    for (std::size_t k = 0; k < subjects.size(); ++k) {
      if (!subjects[k].valid[i]) continue;
      sum += subjects[k].normal[i].cast<double>();
      albedos.push_back(subjects[k].albedo[i] / subjectMedian[k]);
    }
    const double frac = static_cast<double>(albedos.size()) / subjects.size();
    if (albedos.empty() || frac < s.minValidFraction) continue;
    const double agreement = sum.norm() / static_cast<double>(albedos.size());
    if (agreement < s.minNormalAgreement) continue;
    m.valid[i] = 1;
    m.normal[i] = sum.normalized().cast<float>();
    m.albedo[i] = static_cast<float>(medianOf(albedos));  // robust to one subject's beard or glasses
    double var = 0;
    for (double a : albedos) var += (a - m.albedo[i]) * (a - m.albedo[i]);
    const double cv2 = var / static_cast<double>(albedos.size()) / std::max(1e-6, double(m.albedo[i]) * m.albedo[i]);
    // Agreement 1 → 1; each 0.05 lost in agreement, or an albedo spread of 25 %, halves the weight.
    m.reliability[i] = static_cast<float>(std::exp2(-(1.0 - agreement) / 0.05) / (1.0 + cv2 / 0.0625));
  }
  m.depth = integrateNormals(m.width, m.height, m.normal, m.valid, s.maxGradient);

  // Shape modes: PCA of each subject's b = (ρ/median ρ)·n about the mean b̄ = ρ̄·n̄ over the valid region (a
  // subject's missing pixel takes the mean, i.e. no deviation). With S subjects ≪ 3N pixels, the eigenvectors of the
  // S×S Gram matrix give the modes (the "snapshot" method, Sirovich 1987).
  const int S = static_cast<int>(subjects.size());
  const int K = std::min(s.modes, S - 1);
  if (K > 0) {
    Eigen::MatrixXd X = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(3 * n), S);
    for (int k = 0; k < S; ++k)
      for (std::size_t i = 0; i < n; ++i) {
        if (!m.valid[i] || !subjects[static_cast<std::size_t>(k)].valid[i]) continue;
        const auto& sub = subjects[static_cast<std::size_t>(k)];
        const Vec3 b = sub.normal[i].cast<double>() * (sub.albedo[i] / subjectMedian[static_cast<std::size_t>(k)]);
        const Vec3 mean = m.normal[i].cast<double>() * m.albedo[i];
        X.block<3, 1>(static_cast<Eigen::Index>(3 * i), k) = b - mean;
      }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(X.transpose() * X);
    for (int j = 0; j < K; ++j) {
      const Eigen::Index col = S - 1 - j;  // eigenvalues ascend
      const double lambda = eig.eigenvalues()[col];
      if (!(lambda > 1e-12)) break;
      const Eigen::VectorXd mode = X * eig.eigenvectors().col(col) / std::sqrt(lambda);
      m.modeSigma.push_back(static_cast<float>(std::sqrt(lambda / std::max(1, S - 1))));
      for (Eigen::Index r = 0; r < mode.size(); ++r) m.modes.push_back(static_cast<float>(mode[r]));
    }
  }
  return m;
}

std::vector<Mat3> alignSubjectRotations(std::vector<SubjectSurface>& subjects, bool pitchOnly, int iterations) {
  std::vector<Mat3> total(subjects.size(), Mat3::Identity());
  if (subjects.size() < 2) return total;
  const std::size_t n = subjects[0].normal.size();
  const auto fits = [n](const SubjectSurface& s) { return s.normal.size() == n && s.valid.size() == n; };
  std::vector<Vec3> mean(n);
  const auto updateMean = [&] {
    for (std::size_t i = 0; i < n; ++i) {
      Vec3 sum = Vec3::Zero();
      for (const auto& s : subjects)
        if (fits(s) && s.valid[i]) sum += s.normal[i].cast<double>();
      mean[i] = sum.norm() > 1e-9 ? Vec3(sum.normalized()) : Vec3::Zero();
    }
  };
  for (int it = 0; it < iterations; ++it) {
    updateMean();
    for (std::size_t k = 0; k < subjects.size(); ++k) {
      auto& s = subjects[k];
      if (!fits(s)) continue;
      Mat3 r = Mat3::Identity();
      if (pitchOnly) {
        // max Σ m·R_x(θ)n: θ = atan2(Σ m_z n_y − m_y n_z, Σ m_y n_y + m_z n_z)
        double sn = 0, cs = 0;
        for (std::size_t i = 0; i < n; ++i) {
          if (!s.valid[i] || mean[i].isZero()) continue;
          const Vec3 v = s.normal[i].cast<double>();
          sn += mean[i].z() * v.y() - mean[i].y() * v.z();
          cs += mean[i].y() * v.y() + mean[i].z() * v.z();
        }
        const double t = std::atan2(sn, cs);
        r = Eigen::AngleAxisd(t, Vec3::UnitX()).toRotationMatrix();
      } else {
        Mat3 b = Mat3::Zero();  // Σ m vᵀ
        for (std::size_t i = 0; i < n; ++i)
          if (s.valid[i] && !mean[i].isZero()) b += mean[i] * s.normal[i].cast<double>().transpose();
        r = nearestRotation(b);
      }
      for (std::size_t i = 0; i < n; ++i)
        if (s.valid[i]) s.normal[i] = (r * s.normal[i].cast<double>()).normalized().cast<float>();
      total[k] = r * total[k];
    }
  }
  // Re-centre: the chordal mean of the rotations becomes the identity.
  Mat3 sum = Mat3::Zero();
  for (std::size_t k = 0; k < subjects.size(); ++k)
    if (fits(subjects[k])) sum += total[k];
  const Mat3 inv = nearestRotation(sum).transpose();
  for (std::size_t k = 0; k < subjects.size(); ++k) {
    if (!fits(subjects[k])) continue;
    for (std::size_t i = 0; i < n; ++i)
      if (subjects[k].valid[i]) subjects[k].normal[i] = (inv * subjects[k].normal[i].cast<double>()).cast<float>();
    total[k] = inv * total[k];
  }
  return total;
}

}  // namespace facelight::light
