#include "facelight/light/shading_estimator.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "facelight/light/median.hpp"

namespace facelight::light {

std::vector<Vec3> fibonacciSphere(int n) {
  std::vector<Vec3> out;
  out.reserve(static_cast<std::size_t>(std::max(0, n)));
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    out.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return out;
}

ShadingSettings lambertianRenderSettings(ShadingSettings base) {
  base.terminatorOffset = 0;
  base.lateralRelief = 1;
  return base;
}

Vec3 lateralRelief(const Vec3& n, double k) {
  const Vec3 m(k * n.x(), n.y(), n.z());
  const double len = m.norm();
  return len > 0 ? Vec3(m / len) : Vec3::Zero();
}

void shBasisUpTo2(const Vec3& n, int order, double* out) {
  // Closed forms (Sloan 2008, "Stupid SH tricks", appendix), CS phase included.
  out[0] = 0.28209479177387814;
  if (order < 1) return;
  out[1] = -0.48860251190291992 * n.y();
  out[2] = 0.48860251190291992 * n.z();
  out[3] = -0.48860251190291992 * n.x();
  if (order < 2) return;
  out[4] = 1.0925484305920791 * n.x() * n.y();
  out[5] = -1.0925484305920791 * n.y() * n.z();
  out[6] = 0.31539156525252001 * (3 * n.z() * n.z() - 1);
  out[7] = -1.0925484305920791 * n.x() * n.z();
  out[8] = 0.54627421529603954 * (n.x() * n.x() - n.y() * n.y());
}

namespace {

constexpr int kMaxTerms = 9 + 4;  // ambient basis + up to 4 lights

// One fitting problem: the samples, their weights, and the fixed lights found so far.
struct Problem {
  std::vector<std::size_t> modelIndex;  // into the model / horizon map
  std::vector<Vec3> normal;             // head frame
  std::vector<double> albedo, value, weight;
  std::vector<double> prior;  // the model's per-pixel reliability; IRLS weights multiply it
  std::vector<Vec3> meanB;    // ρ̄·n̄ of the model at the sample (head frame)
  std::vector<Vec3> modes;    // sample-major: modes[i*K + k]
  std::vector<double> modeSigma;
  [[nodiscard]] double modeSigmaOf(int k) const { return modeSigma[static_cast<std::size_t>(k)]; }
  std::vector<std::array<double, 9>> basis;
  int ambientTerms = 1;
  double ambientRidge = 0;
  std::vector<Vec3> fixedLights;
  double terminator = 0;  // ShadingSettings::terminatorOffset τ: the direct term is max(0, n·l − τ)/(1 − τ)
  [[nodiscard]] double cosine(std::size_t i, const Vec3& l) const {
    return (normal[i].dot(l) - terminator) / (1 - terminator);
  }
};

struct Fit {
  double cost = std::numeric_limits<double>::infinity();
  Eigen::VectorXd coef;  // [s_new, s_fixed..., c...]
};

// The horizon-map lookup for one direction: the azimuth bin and the slope threshold are the same for every pixel.
struct HorizonQuery {
  int k0 = 0, k1 = 0;
  float f = 0, threshold = 0;
  bool overhead = false, towardsCamera = false;
  HorizonQuery(const HorizonMap& h, const Vec3& l) {
    const double rho = std::hypot(l.x(), l.y());
    overhead = rho < 1e-9;
    towardsCamera = l.z() < 0;
    if (overhead) return;
    double phi = std::atan2(l.y(), l.x());
    if (phi < 0) phi += 2 * kPi;
    const double b = phi / (2 * kPi) * h.bins;
    k0 = static_cast<int>(std::floor(b)) % h.bins;
    k1 = (k0 + 1) % h.bins;
    f = static_cast<float>(b - std::floor(b));
    threshold = static_cast<float>(-l.z() / rho);
  }
  bool visible(const HorizonMap& h, std::size_t pixel) const {
    if (overhead) return towardsCamera;
    const float s0 = h.slope[pixel * h.bins + k0], s1 = h.slope[pixel * h.bins + k1];
    // −∞ marks "no surface along this azimuth": visible; interpolate only between finite slopes.
    const float s = !std::isfinite(s0) ? s1 : !std::isfinite(s1) ? s0 : s0 + f * (s1 - s0);
    return s <= threshold;
  }
};

// The direct term's shading max(0, n·l − τ)/(1 − τ)·V of every sample for light l (the horizon query built once).
std::vector<double> shadeAll(const Problem& p, const HorizonMap* horizon, const Vec3& l) {
  std::vector<double> out(p.value.size(), 0.0);
  std::optional<HorizonQuery> q;
  if (horizon) q.emplace(*horizon, l);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double d = p.cosine(i, l);
    if (d > 0 && (!q || q->visible(*horizon, p.modelIndex[i]))) out[i] = d;
  }
  return out;
}

// The weighted least squares at one candidate direction. Only the new light's column depends on the direction, so
// everything else — the ambient and fixed-light blocks of the normal equations, bᵀb, and the per-sample products
// w·ρ, w·ρ², w·ρ·v and rows (ρ·B_j, the fixed lights' ρ·shading) — is computed once here: a solve then costs one
// dot product, one horizon lookup and (1 + fixed + ambient) multiply-adds per lit sample. The Fitter captures the
// problem's weights, normals, albedo and fixed lights at construction: build a new one after changing them.
class Fitter {
 public:
  Fitter(const Problem& p, const HorizonMap* horizon)
      : p_(p), horizon_(horizon), nf_(static_cast<int>(p.fixedLights.size())), na_(p.ambientTerms) {
    m_ = 1 + nf_ + na_;
    base_ata_ = Eigen::MatrixXd::Zero(m_, m_);
    base_atb_ = Eigen::VectorXd::Zero(m_);
    std::vector<std::vector<double>> fixedShading;
    for (const Vec3& f : p_.fixedLights) fixedShading.push_back(shadeAll(p_, horizon_, f));
    std::array<double, kMaxTerms> row{};
    for (std::size_t i = 0; i < p_.value.size(); ++i) {
      const double w = p_.weight[i];
      if (w <= 0) continue;
      const double rho = p_.albedo[i];
      active_.push_back(i);
      wr_.push_back(w * rho);
      wrr_.push_back(w * rho * rho);
      wrv_.push_back(w * rho * p_.value[i]);
      // Columns 1.. of the row (the new light's column 0 is filled per direction).
      for (int k = 0; k < nf_; ++k) row[1 + k] = rho * fixedShading[static_cast<std::size_t>(k)][i];
      for (int j = 0; j < na_; ++j) row[1 + nf_ + j] = rho * p_.basis[i][static_cast<std::size_t>(j)];
      for (int a = 1; a < m_; ++a) {
        const double wa = w * row[a];
        base_atb_[a] += wa * p_.value[i];
        for (int b = a; b < m_; ++b) base_ata_(a, b) += wa * row[b];
        rows_.push_back(row[a]);
      }
      btb_ += w * p_.value[i] * p_.value[i];
    }
  }

  // Weighted least squares for the coefficients at direction l; the direct coefficients are kept ≥ 0 by dropping
  // a light whose coefficient comes out negative (it cannot be a light).
  Fit solve(const Vec3& l) const {
    const int m = m_;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTerms, kMaxTerms> ata = base_ata_;
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTerms, 1> atb = base_atb_;
    std::optional<HorizonQuery> q;
    if (horizon_) q.emplace(*horizon_, l);
    std::array<double, kMaxTerms> col0{};  // Σ w ρ d · row[a] for a ≥ 1, and Σ w ρ² d² at 0
    double a0b = 0;
    const std::size_t stride = static_cast<std::size_t>(m - 1);
    for (std::size_t s = 0; s < active_.size(); ++s) {
      const std::size_t i = active_[s];
      const double d = p_.cosine(i, l);
      if (d <= 0) continue;
      if (q && !q->visible(*horizon_, p_.modelIndex[i])) continue;
      col0[0] += wrr_[s] * d * d;
      a0b += wrv_[s] * d;
      const double* row = rows_.data() + s * stride;
      const double wd = wr_[s] * d;  // column 0 is ρ·d: its cross term with column a is Σ w·ρ·d·row_a
      for (std::size_t a = 0; a < stride; ++a) col0[a + 1] += wd * row[a];
    }
    ata(0, 0) = col0[0];
    atb[0] = a0b;
    for (int a = 1; a < m; ++a) ata(0, a) = col0[static_cast<std::size_t>(a)];
    for (int a = 0; a < m; ++a)
      for (int b = 0; b < a; ++b) ata(a, b) = ata(b, a);
    Fit f;
    ata.diagonal().array() += 1e-9 * (ata.diagonal().array().abs() + 1.0);
    // Ambient bands ≥ 1 are linear (quadratic) in n like an unshadowed light, so without a prior they absorb a
    // frontal light whole. A ridge (Tikhonov) prior keeps them for what the direct term cannot explain.
    for (int j = 1 + nf_ + 1; j < m; ++j) ata(j, j) += p_.ambientRidge * ata(0, 0);
    f.coef = ata.ldlt().solve(atb);
    if (!f.coef.allFinite() || f.coef[0] <= 0) return f;  // infinite cost: no light from here
    f.cost = btb_ - f.coef.dot(atb);
    return f;
  }

  // One Levenberg–Marquardt step of the joint problem in (α₁, α₂, coefficients), where l(α) = normalise(l + α₁t₁ +
  // α₂t₂): residual r = v − s·ρ·max(n·l, 0)·V − Σ_a c_a·row_a, ∂r/∂α_k = −s·ρ·(n·t_k) where lit, ∂r/∂c_a = −row_a
  // (Gauss–Newton on the full Jacobian: Golub & Pereyra's variable projection converges like it near the optimum).
  // Returns the tangent step (α₁, α₂); the caller re-solves the coefficients exactly at the new direction.
  Eigen::Vector2d lmStep(const Vec3& l, const Vec3& t1, const Vec3& t2, const Fit& fit, double lambda) const {
    const int m = m_, n = 2 + m;
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxTerms + 2, kMaxTerms + 2> jtj =
        Eigen::MatrixXd::Zero(n, n);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxTerms + 2, 1> jtr = Eigen::VectorXd::Zero(n);
    std::array<double, kMaxTerms + 2> j{};
    std::optional<HorizonQuery> q;
    if (horizon_) q.emplace(*horizon_, l);
    const std::size_t stride = static_cast<std::size_t>(m - 1);
    const double sl = fit.coef[0];
    for (std::size_t s = 0; s < active_.size(); ++s) {
      const std::size_t i = active_[s];
      const double w = p_.weight[i], rho = p_.albedo[i];
      double d = p_.cosine(i, l);
      const bool lit = d > 0 && (!q || q->visible(*horizon_, p_.modelIndex[i]));
      if (!lit) d = 0;
      const double* row = rows_.data() + s * stride;
      double pred = sl * rho * d;
      for (std::size_t a = 0; a < stride; ++a) pred += fit.coef[static_cast<Eigen::Index>(a + 1)] * row[a];
      const double r = p_.value[i] - pred;
      j[0] = lit ? sl * rho * p_.normal[i].dot(t1) / (1 - p_.terminator) : 0.0;
      j[1] = lit ? sl * rho * p_.normal[i].dot(t2) / (1 - p_.terminator) : 0.0;
      j[2] = rho * d;
      for (std::size_t a = 0; a < stride; ++a) j[3 + a] = row[a];
      for (int a = 0; a < n; ++a) {
        const double wa = w * j[static_cast<std::size_t>(a)];
        jtr[a] += wa * r;
        for (int b = a; b < n; ++b) jtj(a, b) += wa * j[static_cast<std::size_t>(b)];
      }
    }
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < a; ++b) jtj(a, b) = jtj(b, a);
    for (int a = 0; a < n; ++a) jtj(a, a) *= 1 + lambda;
    jtj.diagonal().array() += 1e-12 * (jtj.diagonal().array().abs().maxCoeff() + 1.0);
    const Eigen::VectorXd x = jtj.ldlt().solve(jtr);
    if (!x.allFinite()) return Eigen::Vector2d::Zero();
    return x.head<2>();
  }

 private:
  const Problem& p_;
  const HorizonMap* horizon_;
  int nf_, na_, m_ = 0;
  std::vector<std::size_t> active_;     // samples with positive weight
  std::vector<double> wr_, wrr_, wrv_;  // per active sample: w·ρ, w·ρ², w·ρ·v
  std::vector<double> rows_;            // per active sample, (m − 1) values: column a ≥ 1 of its row
  Eigen::MatrixXd base_ata_;            // upper triangle, rows/columns ≥ 1 (column 0 is per direction)
  Eigen::VectorXd base_atb_;
  double btb_ = 0;
};

// Orthonormal tangent basis at unit v.
void tangentBasis(const Vec3& v, Vec3& t1, Vec3& t2) {
  const Vec3 a = std::abs(v.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  t1 = v.cross(a).normalized();
  t2 = v.cross(t1);
}

// Pattern search on the sphere: move along ±t1, ±t2 by `step` radians while the cost falls, halve otherwise.
Vec3 refine(const Fitter& fit, Vec3 l, double step, double minStep, Fit& best, int& evals) {
  best = fit.solve(l);
  ++evals;
  while (step >= minStep) {
    Vec3 t1, t2;
    tangentBasis(l, t1, t2);
    bool moved = false;
    for (const Vec3& t : {t1, Vec3(-t1), t2, Vec3(-t2)}) {
      const Vec3 cand = (std::cos(step) * l + std::sin(step) * t).normalized();
      const Fit f = fit.solve(cand);
      ++evals;
      if (f.cost < best.cost) {
        best = f;
        l = cand;
        moved = true;
        break;
      }
    }
    if (!moved) step *= 0.5;
  }
  return l;
}

// Levenberg–Marquardt on the sphere from l: far fewer solves than the pattern search (each step is one pass over
// the samples plus one exact solve), stopping when the step falls below minStep or after maxIter steps.
Vec3 refineLm(const Fitter& fit, Vec3 l, double maxStep, double minStep, int maxIter, Fit& best, int& evals) {
  best = fit.solve(l);
  ++evals;
  if (!std::isfinite(best.cost)) return l;
  double lambda = 1e-3;
  for (int it = 0; it < maxIter; ++it) {
    Vec3 t1, t2;
    tangentBasis(l, t1, t2);
    Eigen::Vector2d a = fit.lmStep(l, t1, t2, best, lambda);
    const double len = a.norm();
    if (!(len > 0)) break;
    if (len > maxStep) a *= maxStep / len;
    const Vec3 cand = (l + a[0] * t1 + a[1] * t2).normalized();
    const Fit f = fit.solve(cand);
    ++evals;
    if (f.cost < best.cost) {
      best = f;
      l = cand;
      lambda = std::max(1e-6, lambda * 0.3);
      if (std::min(len, maxStep) < minStep) break;
    } else {
      lambda *= 10;
      if (lambda > 1e4) break;
    }
  }
  return l;
}

// The individual face: with the light l fixed, the image model is linear in (s, β = s·α, c) over the lit, visible
// samples: I ≈ s·b̄·l + Σ_k β_k (m_k·l) + ρ c, with a Gaussian prior α_k ~ N(0, σ_k²) (ridge σ_n²/(s²σ_k²) on β_k).
// The samples' normals and albedo become those of b = b̄ + Σ α_k m_k. Returns false when the fit is unusable.
bool fitShape(Problem& p, const HorizonMap* horizon, const Vec3& l, const Fit& current, int K, int ambientTerms) {
  constexpr int kMaxShapeTerms = 1 + 32 + 9;
  const int m = 1 + K + ambientTerms;
  if (m > kMaxShapeTerms) return false;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxShapeTerms, kMaxShapeTerms> ata =
      Eigen::MatrixXd::Zero(m, m);
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxShapeTerms, 1> atb = Eigen::VectorXd::Zero(m);
  std::array<double, kMaxShapeTerms> row{};
  double wsum = 0;
  const std::vector<double> shading = shadeAll(p, horizon, l);
  for (std::size_t i = 0; i < p.value.size(); ++i) {
    const double w = p.weight[i];
    if (w <= 0) continue;
    const bool lit = shading[i] > 0;
    // With a terminator offset the row is (b·l − τ|b|)/(1 − τ); the modes' share of |b| is left out (first order).
    const double tau = p.terminator;
    row[0] = lit ? (p.meanB[i].dot(l) - tau * p.meanB[i].norm()) / (1 - tau) : 0.0;
    for (int k = 0; k < K; ++k)
      row[1 + k] = lit ? p.modes[i * K + static_cast<std::size_t>(k)].dot(l) / (1 - tau) : 0.0;
    for (int j = 0; j < ambientTerms; ++j) row[1 + K + j] = p.meanB[i].norm() * p.basis[i][j];
    for (int a = 0; a < m; ++a) {  // upper triangle; mirrored below
      const double wa = w * row[a];
      atb[a] += wa * p.value[i];
      for (int b = a; b < m; ++b) ata(a, b) += wa * row[b];
    }
    wsum += w;
  }
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < a; ++b) ata(a, b) = ata(b, a);
  const double s0 = current.coef[0];
  const double noise = std::max(1e-6, current.cost / std::max(1.0, wsum));
  for (int k = 0; k < K; ++k) ata(1 + k, 1 + k) += noise / (s0 * s0 * std::pow(p.modeSigmaOf(k), 2));
  const Eigen::VectorXd x = ata.ldlt().solve(atb);
  if (!x.allFinite() || x[0] <= 0) return false;
  for (std::size_t i = 0; i < p.value.size(); ++i) {
    Vec3 b = p.meanB[i];
    for (int k = 0; k < K; ++k) b += (x[1 + k] / x[0]) * p.modes[i * K + static_cast<std::size_t>(k)];
    const double rho = b.norm();
    if (!(rho > 1e-6)) continue;
    p.albedo[i] = rho;
    p.normal[i] = b / rho;
  }
  return true;
}

}  // namespace

ShadingEstimator::ShadingEstimator(const FaceModel& model, ShadingSettings settings, Clock clock)
    : model_(model), settings_(settings), clock_(std::move(clock)) {
  settings_.ambientOrder = std::clamp(settings_.ambientOrder, 0, 2);
  settings_.maxLights = std::clamp(settings_.maxLights, 1, 4);
  settings_.stride = std::max(1, settings_.stride);
  settings_.terminatorOffset = std::clamp(settings_.terminatorOffset, -0.5, 0.5);
  settings_.modelSpread_deg =
      std::isfinite(settings_.modelSpread_deg) ? std::clamp(settings_.modelSpread_deg, 0.0, 90.0) : 0.0;
  settings_.lateralRelief =
      std::isfinite(settings_.lateralRelief) ? std::clamp(settings_.lateralRelief, 0.5, 1.5) : 1.0;
  settings_.coarseStride = std::max(settings_.stride, settings_.coarseStride);
  // Only the pixels both sample grids use are resampled from the frame.
  settings_.prepare.sampleStride = std::gcd(settings_.stride, settings_.coarseStride);
  buildHorizon();
  sphere_ = fibonacciSphere(std::max(8, settings_.coarseDirections));
}

Status ShadingEstimator::setUserFace(UserFace face) {
  const std::size_t n = model_.normal.size();
  if (!face.empty() && (face.width != model_.width || face.height != model_.height || face.normal.size() != n ||
                        face.albedo.size() != n))
    return Error{"user face: " + std::to_string(face.width) + "x" + std::to_string(face.height) +
                 " is not on the model's " + std::to_string(model_.width) + "x" + std::to_string(model_.height) +
                 " grid"};
  if (!face.depth.empty() && face.depth.size() != n) return Error{"user face: its depth is not on the model's grid"};
  const bool depthChanged = face.depth != userFace_.depth;
  userFace_ = std::move(face);
  if (depthChanged) buildHorizon();
  return {};
}

void ShadingEstimator::buildHorizon() {
  if (!settings_.castShadows) return;
  const int steps = std::max(model_.width, model_.height);
  if (userFace_.depth.empty()) {
    horizon_ = computeHorizonMap(model_, settings_.horizonBins, steps);
  } else {
    FaceModel shaped = model_;  // the horizon map reads only the grid, the mask and the depth
    shaped.depth = userFace_.depth;
    horizon_ = computeHorizonMap(shaped, settings_.horizonBins, steps);
  }
}

LightEstimate ShadingEstimator::estimate(const ImageView& frame, const FaceObservation& face) {
  if (settings_.registrationRadius_px <= 0) return estimateAligned(frame, face);
  // Photometric registration: the face's position refined by the fit itself — each shift of the frame-to-model
  // mapping (in crop pixels, rotated with the face) is fitted, the lowest residual wins.
  LightEstimate best, centre;
  const int r = settings_.registrationRadius_px;
  const double c = std::cos(face.roll), sn = std::sin(face.roll);
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      FaceObservation f = face;
      const Vec2 shift(c * dx - sn * dy, sn * dx + c * dy);
      f.offset += face.scale * shift;
      f.viewOffset += face.viewScale * shift;
      LightEstimate e = estimateAligned(frame, f);
      if (e.valid && (!best.valid || e.residualRms < best.residualRms)) best = e;
      if (dx == 0 && dy == 0) centre = std::move(e);
    }
  }
  return best.valid ? best : centre;  // no shift fitted: the unshifted answer says why
}

namespace {

/// The head pose the fit rotates its normals and lights by: finite and a rotation (a quaternion of norm well away
/// from 0), on every path — prepareFaceSamples checks the rotation only where it reads the frame through it.
std::string badPose(const FaceObservation& face) {
  const auto& q = face.R_cam_head.coeffs();
  if (!q.allFinite()) return "face observation: the head rotation is not finite";
  if (!(q.norm() > 1e-6)) return "face observation: the head rotation is not a rotation (quaternion norm ~0)";
  return {};
}

/// Every number an estimate carries is finite; the first one that is not, named.
std::string nonFinite(const LightEstimate& e) {
  for (const auto& l : e.lights) {
    if (!l.direction.allFinite() || !std::isfinite(l.intensity) || !std::isfinite(l.spread) ||
        !std::isfinite(l.confidence))
      return "a fitted light is not finite";
  }
  for (const auto& ch : e.ambient.channel)
    for (double v : ch)
      if (!std::isfinite(v)) return "the ambient is not finite";
  if (!e.lightColour.allFinite() || !std::isfinite(e.residualRms)) return "the colour or residual is not finite";
  return {};
}

}  // namespace

LightEstimate ShadingEstimator::estimateAligned(const ImageView& frame, const FaceObservation& face) {
  if (std::string why = badPose(face); !why.empty()) {
    LightEstimate bad;
    bad.failure = std::move(why);
    return bad;
  }
  LightEstimate est = fitAligned(frame, face);
  if (est.valid) {
    if (std::string why = nonFinite(est); !why.empty()) {
      LightEstimate bad;
      bad.stamp = est.stamp;
      bad.timings = std::move(est.timings);
      bad.failure = "shading fit: " + why;
      return bad;
    }
  }
  return est;
}

LightEstimate ShadingEstimator::fitAligned(const ImageView& frame, const FaceObservation& face) {
  LightEstimate est;
  StageTimer timer(clock_, est);
  auto lap = [&](const char* stage) { timer.lap(stage); };
  auto samples = prepareStage(frame, face, model_, settings_.prepare, est, timer, &userShape_);
  if (!samples) return est;

  // Samples: valid model pixels on the stride grid, inside the frame, finite and not saturated. Normals stay in the
  // head frame (the horizon map's frame); the found directions are rotated into the camera frame at the end.
  const Mat3 R = face.R_cam_head.normalized().toRotationMatrix();
  const int ambientTerms = (settings_.ambientOrder + 1) * (settings_.ambientOrder + 1);
  // The direction search fits a constant ambient only: bands ≥ 1 are linear/quadratic in n like an unshadowed light,
  // and searched jointly they take the light over (measured on yaleb-dev: order 1 → 19.8° median, order 2 → 106°, vs
  // 8.2° for order 0). The ambient of the requested order is fitted at the end with the directions held.
  const int searchTerms = 1;
  const int shapeModes = std::min(settings_.shapeModes, model_.modeCount());
  // A turned head hides part of its own surface from the camera (the cheek behind the nose): those model pixels
  // show the occluder, not themselves. The camera's direction in the head frame is tested like a light's — facing
  // (n·v > 0) and above the horizon map — and the hidden pixels are left out. Frontal: v = −z, nothing is hidden.
  const Vec3 towardsCamera = R.transpose() * Vec3(0, 0, -1);
  const bool turned = towardsCamera.z() > -1 + 1e-9;
  std::optional<HorizonQuery> viewQuery;
  if (turned && settings_.castShadows) viewQuery.emplace(horizon_, towardsCamera);
  auto seen = [&](std::size_t i) {
    if (!turned) return true;
    if (model_.normal[i].cast<double>().dot(towardsCamera) <= 0) return false;
    return !viewQuery || viewQuery->visible(horizon_, i);
  };
  std::size_t saturated = 0;  // the fine grid's face samples at or above saturatedAt (left out)
  auto build = [&](int stride, Problem& p, std::size_t* clipped) {
    p.ambientTerms = searchTerms;
    for (int k = 0; k < shapeModes; ++k) p.modeSigma.push_back(model_.modeSigma[static_cast<std::size_t>(k)]);
    p.ambientRidge = settings_.ambientRidge;
    p.terminator = settings_.terminatorOffset;
    const std::size_t grid = static_cast<std::size_t>((model_.width + stride - 1) / stride) *
                             static_cast<std::size_t>((model_.height + stride - 1) / stride);
    for (auto* v : {&p.albedo, &p.value, &p.weight, &p.prior}) v->reserve(grid);
    for (auto* v : {&p.normal, &p.meanB}) v->reserve(grid);
    p.modelIndex.reserve(grid);
    p.basis.reserve(grid);
    p.modes.reserve(grid * static_cast<std::size_t>(shapeModes));
    for (int y = 0; y < model_.height; y += stride) {
      for (int x = 0; x < model_.width; x += stride) {
        const auto i = model_.index(x, y);
        const float v = samples->gray[i];
        if (!model_.valid[i] || !std::isfinite(v) || !seen(i)) continue;
        if (v >= settings_.saturatedAt) {
          if (clipped) ++*clipped;
          continue;
        }
        p.modelIndex.push_back(i);
        const bool user = !userFace_.empty();
        p.normal.push_back(
            lateralRelief((user ? userFace_.normal[i] : model_.normal[i]).cast<double>(), settings_.lateralRelief));
        p.albedo.push_back(user ? userFace_.albedo[i] : model_.albedo[i]);
        p.value.push_back(v);
        p.weight.push_back(settings_.useReliability ? model_.reliability[i] : 1.0);
        p.prior.push_back(p.weight.back());
        p.meanB.push_back(p.normal.back() * p.albedo.back());
        for (int k = 0; k < shapeModes; ++k) p.modes.push_back(model_.mode(k, i));
        std::array<double, 9> b{};
        // Ambient light is a world/camera quantity: evaluate its basis at the camera-frame normal.
        shBasisUpTo2(R * p.normal.back(), settings_.ambientOrder, b.data());
        p.basis.push_back(b);
      }
    }
  };
  Problem fine, coarse;
  build(settings_.stride, fine, &saturated);
  build(settings_.coarseStride, coarse, nullptr);
  est.saturatedShare =
      static_cast<double>(saturated) / static_cast<double>(std::max<std::size_t>(1, fine.value.size() + saturated));
  if (fine.value.size() < 50) {
    est.failure =
        "too few usable face pixels (" + std::to_string(fine.value.size()) + "): face outside the frame, or saturated";
    return est;
  }
  double mean = 0;
  for (double v : fine.value) mean += v;
  mean /= static_cast<double>(fine.value.size());
  if (mean < 1.0) {
    est.failure = "the face is black (mean level " + std::to_string(mean) + ")";
    return est;
  }
  lap("samples");

  const HorizonMap* hz = settings_.castShadows ? &horizon_ : nullptr;
  const double coarseStep = std::sqrt(4 * kPi / static_cast<double>(sphere_.size()));
  const double minStep = degToRad(settings_.minStep_deg);
  int evals = 0;
  // Local search from a start within `step` of the optimum.
  auto search = [&](const Fitter& f, const Vec3& start, double step, Fit& out) {
    return settings_.levenbergMarquardt ? refineLm(f, start, step, minStep, settings_.lmIterations, out, evals)
                                        : refine(f, start, step, minStep, out, evals);
  };
  std::vector<Vec3> lights;  // head frame
  // The fit of lights[0] with the others held, at the model's prior weights (the gate's unweighted residual).
  auto priorFit = [&](const std::vector<Vec3>& ls) {
    Problem check = fine;
    check.weight = check.prior;
    check.fixedLights.assign(ls.begin() + 1, ls.end());
    return Fitter(check, hz).solve(ls[0]);
  };
  auto others = [](const std::vector<Vec3>& ls, std::size_t j) {
    std::vector<Vec3> o;
    for (std::size_t i = 0; i < ls.size(); ++i)
      if (i != j) o.push_back(ls[i]);
    return o;
  };
  // Every light refined locally (within `step`) with the others held, in turn.
  auto refineEach = [&](std::vector<Vec3>& ls, double step) {
    for (std::size_t j = 0; j < ls.size(); ++j) {
      fine.fixedLights = others(ls, j);
      const Fitter fj(fine, hz);
      Fit f;
      const Vec3 moved = search(fj, ls[j], step, f);
      if (std::isfinite(f.cost)) ls[j] = moved;
    }
  };
  double cost = std::numeric_limits<double>::infinity();
  for (int k = 0; k < settings_.maxLights; ++k) {
    coarse.fixedLights = lights;
    fine.fixedLights = lights;
    fine.weight = fine.prior;
    // Coarse: every candidate on the sphere at the coarse resolution.
    Fitter cf(coarse, hz);
    Vec3 l = sphere_[0];
    double bestCost = std::numeric_limits<double>::infinity();
    for (const Vec3& d : sphere_) {
      const Fit f = cf.solve(d);
      ++evals;
      if (f.cost < bestCost) bestCost = f.cost, l = d;
    }
    if (!std::isfinite(bestCost)) break;
    // Fine: local search, then Tukey IRLS rounds.
    std::optional<Fitter> ff;
    ff.emplace(fine, hz);
    Fit fit;
    l = search(*ff, l, coarseStep, fit);
    for (int round = 0; round < settings_.irlsRounds && std::isfinite(fit.cost); ++round) {
      std::vector<double> res(fine.value.size());
      const int nl = 1 + static_cast<int>(fine.fixedLights.size());
      std::vector<std::vector<double>> shading{shadeAll(fine, hz, l)};
      for (const Vec3& f : fine.fixedLights) shading.push_back(shadeAll(fine, hz, f));
      for (std::size_t i = 0; i < res.size(); ++i) {
        const double rho = fine.albedo[i];
        double pred = 0;
        for (int j = 0; j < nl; ++j) pred += fit.coef[j] * rho * shading[static_cast<std::size_t>(j)][i];
        for (int j = 0; j < searchTerms; ++j) pred += fit.coef[nl + j] * rho * fine.basis[i][j];
        res[i] = fine.value[i] - pred;
      }
      std::vector<double> absr(res.size());
      std::transform(res.begin(), res.end(), absr.begin(), [](double r) { return std::abs(r); });
      const double scale = std::max(0.5, 1.4826 * medianOf(absr));
      for (std::size_t i = 0; i < res.size(); ++i) {
        const double u = res[i] / (settings_.tukeyC * scale);
        fine.weight[i] = fine.prior[i] * tukeyBiweight(u);
      }
      ff.emplace(fine, hz);  // the weights changed
      l = search(*ff, l, coarseStep / 4, fit);
    }
    if (k == 0 && shapeModes > 0 && std::isfinite(fit.cost)) {
      for (int it = 0; it < settings_.shapeIterations; ++it) {
        if (!fitShape(fine, hz, l, fit, shapeModes, searchTerms)) break;
        ff.emplace(fine, hz);  // the normals and albedo changed
        l = search(*ff, l, coarseStep / 8, fit);
      }
    }
    if (!std::isfinite(fit.cost)) break;
    if (k == 0) {
      lights = {l};
      cost = priorFit(lights).cost;
      continue;
    }
    // A further light: first every light again with the others held (two rounds of coordinate descent) — a greedy
    // first light that settled between two true ones moves to its own once the new one explains the other side.
    std::vector<Vec3> trial = lights;
    trial.push_back(l);
    for (int round = 0; round < 2; ++round) refineEach(trial, coarseStep / 4);
    // It must earn its place: a real cut in the (unweighted) residual, and every light a real intensity.
    const Fit after = priorFit(trial);
    if (!(after.cost < (1 - settings_.secondLightMinGain) * cost)) break;
    const auto nt = static_cast<Eigen::Index>(trial.size());
    if (after.coef.head(nt).minCoeff() < 0.2 * after.coef.head(nt).maxCoeff()) break;
    lights = trial;
    cost = after.cost;
  }
  // With a directional ambient asked for, the directions are refined once more with it in the fit, locally from
  // the constant-ambient solution (the global search cannot have it: see searchTerms).
  if (ambientTerms > searchTerms && settings_.refineWithAmbient && !lights.empty()) {
    fine.ambientTerms = ambientTerms;
    refineEach(lights, coarseStep / 8);
  }
  // Each light's intensity and angular uncertainty with the others held, strongest first.
  struct Out {
    Vec3 l;
    DirectionalLight light;
  };
  std::vector<Out> outs;
  for (std::size_t j = 0; j < lights.size(); ++j) {
    fine.fixedLights = others(lights, j);
    const Fitter fj(fine, hz);
    const Vec3& l = lights[j];
    const Fit fit = fj.solve(l);
    if (!std::isfinite(fit.cost)) continue;
    DirectionalLight out;
    out.direction = (R * l).normalized();
    out.intensity = fit.coef[0];
    // Angular uncertainty from the cost's curvature along the two tangent directions (Gauss–Newton: σ² · H⁻¹).
    Vec3 t1, t2;
    tangentBasis(l, t1, t2);
    const double h = degToRad(2.0);
    double curv = 0;
    for (const Vec3& t : {t1, t2}) {
      const double cp = fj.solve((std::cos(h) * l + std::sin(h) * t).normalized()).cost;
      const double cm = fj.solve((std::cos(h) * l - std::sin(h) * t).normalized()).cost;
      curv += std::max(1e-12, (cp + cm - 2 * fit.cost) / (h * h));
      evals += 2;
    }
    double wsum = 0;
    for (double w : fine.weight) wsum += w;
    const double sigma2 = fit.cost / std::max(1.0, wsum - (1 + fine.ambientTerms));
    const double fitSpread = std::min(kPi, std::sqrt(2 * sigma2 / (0.5 * curv)));  // ½·curvature: cost ≈ ½ H δ²
    out.spread = std::min(kPi, std::hypot(fitSpread, degToRad(settings_.modelSpread_deg)));
    out.confidence =
        std::clamp(wsum / static_cast<double>(fine.weight.size()), 0.0, 1.0) * std::exp(-fitSpread / degToRad(10.0));
    outs.push_back({l, out});
  }
  std::stable_sort(outs.begin(), outs.end(),
                   [](const Out& a, const Out& b) { return a.light.intensity > b.light.intensity; });
  lights.clear();
  for (const Out& o : outs) {
    lights.push_back(o.l);
    est.lights.push_back(o.light);
  }
  lap("fit");
  if (est.lights.empty()) {
    est.failure = "no direction explains the shading with a positive light";
    return est;
  }

  // Ambient SH: the fitted irradiance coefficients E_j = A_l · L_j (Ramamoorthi & Hanrahan 2001, A_0 = π,
  // A_1 = 2π/3, A_2 = π/4), reported as radiance L_j per channel (gray frames fill all three).
  const int nl = static_cast<int>(est.lights.size());
  Problem all = fine;
  all.ambientTerms = ambientTerms;
  all.fixedLights = std::vector<Vec3>(lights.begin() + 1, lights.end());
  const Fit final = Fitter(all, hz).solve(lights[0]);
  {
    double wsum = 0;
    for (double w : all.weight) wsum += w;
    est.residualRms = std::sqrt(std::max(0.0, final.cost) / std::max(1e-9, wsum));
  }
  const double A[3] = {kPi, 2 * kPi / 3, kPi / 4};
  for (int j = 0; j < ambientTerms && final.coef.size() > 0; ++j) {
    const int l = j == 0 ? 0 : (j < 4 ? 1 : 2);
    for (auto& ch : est.ambient.channel) ch[static_cast<std::size_t>(j)] = final.coef[nl + j] / A[l];
  }
  // Overcast: the direct light's mean irradiance over the face is small against the ambient's.
  double direct = 0, ambient = 0;
  const std::vector<double> primary = shadeAll(all, hz, lights[0]);
  for (std::size_t i = 0; i < fine.value.size(); ++i) {
    direct += final.coef.size() ? final.coef[0] * primary[i] : 0;
    double a = 0;
    for (int j = 0; j < ambientTerms; ++j) a += final.coef[nl + j] * fine.basis[i][j];
    ambient += std::max(0.0, a);
  }
  est.overcast = direct < settings_.overcastRatio * ambient;
  // Colour (RGB frames): the final fit per channel with the geometry fixed (the same directions, weights and
  // ambient basis): the direct light's intensity and the ambient's band 0, each relative to its largest channel.
  if (!samples->rgb.empty()) {
    Vec3 c, a;
    for (int ch = 0; ch < 3; ++ch) {
      Problem p = all;
      for (std::size_t i = 0; i < p.value.size(); ++i) p.value[i] = samples->rgb[p.modelIndex[i]][ch];
      const Fit f = Fitter(p, hz).solve(lights[0]);
      c[ch] = f.coef.size() ? std::max(0.0, static_cast<double>(f.coef[0])) : 0.0;
      a[ch] = f.coef.size() > nl ? std::max(0.0, static_cast<double>(f.coef[nl])) : 0.0;
    }
    if (c.maxCoeff() > 0 && a.maxCoeff() > 0) {
      est.lightColour = c / c.maxCoeff();
      est.ambientColour = a / a.maxCoeff();
      est.colourKnown = true;
    }
  }
  est.valid = true;
  lap("ambient");
  (void)evals;
  return est;
}

}  // namespace facelight::light
