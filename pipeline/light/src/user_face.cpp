#include "facelight/light/user_face.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "facelight/light/median.hpp"
#include "facelight/light/photometric_stereo.hpp"

namespace facelight::light {

namespace {

Status checkInputs(const FaceModel& model, const UserFace& current, const std::vector<UserFaceFrame>& frames,
                   const UserFaceSettings& s) {
  if (frames.empty()) return Error{"user face: no frames"};
  if (!(s.prior > 0) || !std::isfinite(s.prior)) return Error{"user face: the prior weight must be positive"};
  if (!(std::abs(s.terminatorOffset) <= 0.5)) return Error{"user face: |terminator offset| must be ≤ 0.5"};
  if (!(s.maxAlbedoChange >= 1) || !std::isfinite(s.maxAlbedoChange))
    return Error{"user face: the albedo change bound must be ≥ 1"};
  if (!(s.tukeyC > 0) || s.robustRounds < 0) return Error{"user face: bad robust settings"};
  const std::size_t n = model.normal.size();
  if (!current.empty() && (current.width != model.width || current.height != model.height ||
                           current.normal.size() != n || current.albedo.size() != n))
    return Error{"user face: the current face is not on the model's grid"};
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const UserFaceFrame& f = frames[k];
    const std::string which = "user face: frame " + std::to_string(k) + ": ";
    if (f.samples.width != model.width || f.samples.height != model.height || f.samples.gray.size() != n)
      return Error{which + "its samples are not on the model's grid"};
    if (!f.light.allFinite() || std::abs(f.light.norm() - 1) > 1e-6)
      return Error{which + "the light is not a finite unit vector"};
    if (!(f.intensity >= 0) || !std::isfinite(f.intensity) || !std::isfinite(f.ambient))
      return Error{which + "the intensity must be finite and ≥ 0, the ambient finite"};
  }
  return {};
}

}  // namespace

Result<UserFaceFrame> userFaceFrame(const LightEstimate& estimate, const FaceObservation& face, FaceSamples samples) {
  if (!estimate.valid || estimate.lights.empty())
    return Error{"user face: the estimate has no light" +
                 (estimate.failure.empty() ? "" : " (" + estimate.failure + ")")};
  UserFaceFrame f;
  f.samples = std::move(samples);
  const Mat3 R = face.R_cam_head.normalized().toRotationMatrix();
  f.light = (R.transpose() * estimate.lights.front().direction).normalized();
  f.intensity = estimate.lights.front().intensity;
  // The fit's constant ambient is ρ·c₀·Y₀₀ with c₀ = π·L₀₀ (the estimate reports radiance; shading_estimator.cpp).
  f.ambient = kPi * estimate.ambient.channel[0][0] * 0.28209479177387814;
  return f;
}

Result<UserFace> solveUserFace(const FaceModel& model, const UserFace& current,
                               const std::vector<UserFaceFrame>& frames, const HorizonMap* horizon,
                               const UserFaceSettings& s) {
  if (Status ok = checkInputs(model, current, frames, s); !ok) return ok.error();
  const std::size_t n = model.normal.size();
  const double tau = s.terminatorOffset;
  const std::size_t K = frames.size();
  // The frames' light vectors L_k = s_k l_k / (1 − τ) and their mean energy S (the prior's unit).
  std::vector<Vec3> L(K);
  double S = 0;
  for (std::size_t k = 0; k < K; ++k) {
    L[k] = frames[k].intensity / (1 - tau) * frames[k].light;
    S += L[k].squaredNorm();
  }
  S /= static_cast<double>(K);
  UserFace out;
  out.width = model.width;
  out.height = model.height;
  out.normal = model.normal;
  out.albedo = model.albedo;
  out.samples.assign(n, 0);
  if (!(S > 0)) return out;  // no frame had a direct light: nothing to learn from

  // Which samples are lit (by the current face) and usable, and their y_k: fixed through the robust rounds.
  struct Sample {
    std::uint16_t k;
    float y;
  };
  std::vector<std::vector<Sample>> lit(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!model.valid[i]) continue;
    const Vec3 nc = (current.empty() ? model.normal[i] : current.normal[i]).cast<double>();
    const double rho = current.empty() ? model.albedo[i] : current.albedo[i];
    for (std::size_t k = 0; k < K; ++k) {
      const float v = frames[k].samples.gray[i];
      if (!std::isfinite(v) || v <= s.darkBelow || v >= s.saturatedAt) continue;
      if (nc.dot(frames[k].light) - tau <= s.litMargin) continue;
      if (horizon && !horizon->visible(i, frames[k].light)) continue;
      const double y = v - rho * (frames[k].ambient - frames[k].intensity * tau / (1 - tau));
      lit[i].push_back({static_cast<std::uint16_t>(k), static_cast<float>(y)});
    }
  }
  // Per pixel: (Σ w L Lᵀ + μ S I) b = Σ w y L + μ S b̄, re-weighted by Tukey's biweight on the larger of a global
  // and the pixel's own MAD scale.
  std::vector<std::vector<float>> weight(n);
  std::vector<std::vector<double>> residual(n);
  for (std::size_t i = 0; i < n; ++i) weight[i].assign(lit[i].size(), 1.0f);
  std::vector<Vec3> b(n, Vec3::Zero());
  for (int round = 0; round <= s.robustRounds; ++round) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!model.valid[i]) continue;
      const Vec3 mean = model.albedo[i] * model.normal[i].cast<double>();
      Eigen::Matrix3d A = s.prior * S * Eigen::Matrix3d::Identity();
      Vec3 rhs = s.prior * S * mean;
      for (std::size_t j = 0; j < lit[i].size(); ++j) {
        const Vec3& l = L[lit[i][j].k];
        A += weight[i][j] * l * l.transpose();
        rhs += weight[i][j] * lit[i][j].y * l;
      }
      b[i] = A.ldlt().solve(rhs);
    }
    if (round == s.robustRounds) break;
    std::vector<double> all;
    for (std::size_t i = 0; i < n; ++i) {
      residual[i].clear();
      for (const Sample& sm : lit[i]) {
        residual[i].push_back(sm.y - b[i].dot(L[sm.k]));
        all.push_back(std::abs(residual[i].back()));
      }
    }
    if (all.empty()) break;
    const double global = std::max(0.5, 1.4826 * medianOf(std::move(all)));
    for (std::size_t i = 0; i < n; ++i) {
      // The scale is the larger of the global one and the pixel's own: where the face differs much from the mean,
      // the prior leaves every sample of the pixel with a residual of the same size — that is bias, not an outlier
      // (down-weighting it would hand the pixel to the prior); a specular highlight is one sample far from the
      // pixel's others.
      if (residual[i].empty()) continue;
      std::vector<double> own;
      for (double r : residual[i]) own.push_back(std::abs(r));
      const double scale = std::max(global, 1.4826 * medianOf(std::move(own)));
      for (std::size_t j = 0; j < residual[i].size(); ++j) {
        const double u = residual[i][j] / (s.tukeyC * scale);
        weight[i][j] = static_cast<float>(tukeyBiweight(u));
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!model.valid[i]) continue;
    const double len = b[i].norm();
    const double rho0 = model.albedo[i];
    if (!(len > 1e-9) || !std::isfinite(len) || lit[i].empty()) continue;  // the mean face's
    out.normal[i] = (b[i] / len).cast<float>();
    out.albedo[i] = static_cast<float>(std::clamp(len, rho0 / s.maxAlbedoChange, rho0 * s.maxAlbedoChange));
    out.samples[i] = static_cast<std::uint16_t>(std::min<std::size_t>(lit[i].size(), 65535));
  }
  if (s.integrateDepth) out.depth = integrateNormals(out.width, out.height, out.normal, model.valid, s.maxGradient);
  return out;
}

}  // namespace facelight::light
