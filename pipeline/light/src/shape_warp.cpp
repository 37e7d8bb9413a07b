#include "facelight/light/shape_warp.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <string>

namespace facelight::light {

namespace {

// U(r) = r² log r², from the squared distance (U(0) = 0, the limit).
double kernel(double r2) { return r2 > 0 ? r2 * std::log(r2) : 0.0; }

}  // namespace

Result<ThinPlateSpline> ThinPlateSpline::fit(const std::vector<Vec2>& from, const std::vector<Vec2>& to,
                                             double lambda) {
  if (from.size() != to.size()) return makeError("thin-plate spline: point counts differ");
  if (from.size() < 3) return makeError("thin-plate spline: needs at least 3 point pairs");
  if (!(lambda >= 0) || !std::isfinite(lambda)) return makeError("thin-plate spline: lambda must be finite and ≥ 0");
  const auto n = static_cast<Eigen::Index>(from.size());
  for (Eigen::Index i = 0; i < n; ++i)
    if (!from[static_cast<std::size_t>(i)].allFinite() || !to[static_cast<std::size_t>(i)].allFinite())
      return makeError("thin-plate spline: point " + std::to_string(i) + " is not finite");
  // Centre and scale the sources so that the system is well conditioned whatever the pixel units; U is not scale
  // invariant (U(sr) = s²U(r) + s² log s² r²), so the kernel is evaluated in the original units.
  Vec2 c = Vec2::Zero();
  for (const Vec2& p : from) c += p;
  c /= static_cast<double>(n);
  double spread = 0;
  for (const Vec2& p : from) spread += (p - c).squaredNorm();
  spread = std::sqrt(spread / static_cast<double>(n));
  if (!(spread > 0)) return makeError("thin-plate spline: all source points coincide");
  // The system [K + λI, P; Pᵀ, 0]·[w; a] = [y; 0], P = [1, q]. Solved by eliminating w — a = (PᵀM⁻¹P)⁻¹PᵀM⁻¹y,
  // w = M⁻¹(y − P·a) with M = K + λI — which stays well scaled for any λ (M⁻¹ → I/λ), where a solve of the whole
  // block system loses the affine part to the kernel's size once λ is large.
  Eigen::MatrixXd M(n, n), P(n, 3), y(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec2& pi = from[static_cast<std::size_t>(i)];
    for (Eigen::Index j = 0; j < n; ++j) M(i, j) = kernel((pi - from[static_cast<std::size_t>(j)]).squaredNorm());
    M(i, i) += lambda;
    const Vec2 q = (pi - c) / spread;
    P.row(i) << 1, q.x(), q.y();
    y.row(i) = to[static_cast<std::size_t>(i)].transpose();
  }
  if (Eigen::FullPivLU<Eigen::MatrixXd>(P).rank() < 3) return makeError("thin-plate spline: source points collinear");
  // Without smoothing, two sources at one place would need one value twice: say so rather than solve.
  if (lambda == 0)
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = i + 1; j < n; ++j)
        if ((from[static_cast<std::size_t>(i)] - from[static_cast<std::size_t>(j)]).squaredNorm() < 1e-18)
          return makeError("thin-plate spline: source points " + std::to_string(i) + " and " + std::to_string(j) +
                           " coincide (use lambda > 0)");
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(M);
  if (!lu.isInvertible()) return makeError("thin-plate spline: singular kernel matrix");
  const Eigen::MatrixXd MiP = lu.solve(P), Miy = lu.solve(y);
  const Eigen::Matrix3d S = P.transpose() * MiP;
  const Eigen::MatrixXd aff = S.fullPivLu().solve(P.transpose() * Miy);  // 3 x 2
  const Eigen::MatrixXd w = lu.solve(y - P * aff);
  // Pᵀw = 0 holds by construction; the kernel rows are checked (an ill-conditioned M shows there).
  if (!aff.allFinite() || !w.allFinite() || (M * w + P * aff - y).norm() > 1e-6 * (y.norm() + 1))
    return makeError("thin-plate spline: the system could not be solved");
  ThinPlateSpline t;
  t.src_ = from;
  for (Eigen::Index i = 0; i < n; ++i) t.w_.emplace_back(w(i, 0), w(i, 1));
  // f = a' + B·q with q = (p − c)/spread  →  f = (a' − B·c/spread) + (B/spread)·p; aff's rows are (a', Bᵀ).
  t.A_ = aff.bottomRows<2>().transpose() / spread;
  t.a_ = aff.row(0).transpose() - t.A_ * c;
  return t;
}

Vec2 ThinPlateSpline::operator()(const Vec2& p) const {
  Vec2 f = a_ + A_ * p;
  for (std::size_t k = 0; k < src_.size(); ++k) f += w_[k] * kernel((p - src_[k]).squaredNorm());
  return f;
}

SubjectSurface warpSurface(const SubjectSurface& in, const ThinPlateSpline& f) {
  SubjectSurface out;
  out.width = in.width;
  out.height = in.height;
  const std::size_t n = static_cast<std::size_t>(in.width) * in.height;
  out.normal.assign(n, Vec3f::Zero());
  out.albedo.assign(n, 0.f);
  out.valid.assign(n, 0);
  out.rmsResidual.assign(n, 0.f);
  const bool haveRms = in.rmsResidual.size() == n;
  for (int y = 0; y < in.height; ++y) {
    for (int x = 0; x < in.width; ++x) {
      Vec2 q = f(Vec2(x, y));
      constexpr double kEdge = 1e-9;  // rounding at the grid's border
      if (!(q.x() >= -kEdge && q.y() >= -kEdge && q.x() <= in.width - 1 + kEdge && q.y() <= in.height - 1 + kEdge))
        continue;
      q = q.cwiseMax(Vec2::Zero()).cwiseMin(Vec2(in.width - 1, in.height - 1));
      const int x0 = std::min(static_cast<int>(q.x()), in.width - 2),
                y0 = std::min(static_cast<int>(q.y()), in.height - 2);
      const double ax = q.x() - x0, ay = q.y() - y0;
      Vec3 nrm = Vec3::Zero();
      double alb = 0, rms = 0;
      bool ok = true;
      for (int dy = 0; dy < 2 && ok; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const std::size_t i = static_cast<std::size_t>(y0 + dy) * in.width + (x0 + dx);
          if (!in.valid[i]) {
            ok = false;
            break;
          }
          const double w = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
          nrm += w * in.normal[i].cast<double>();
          alb += w * in.albedo[i];
          if (haveRms) rms += w * in.rmsResidual[i];
        }
      if (!ok || !(nrm.norm() > 1e-9)) continue;
      const std::size_t o = static_cast<std::size_t>(y) * in.width + x;
      out.valid[o] = 1;
      out.normal[o] = nrm.normalized().cast<float>();
      out.albedo[o] = static_cast<float>(alb);
      out.rmsResidual[o] = static_cast<float>(rms);
    }
  }
  return out;
}

Result<std::vector<Vec2>> registerSubjects(std::vector<SubjectSurface>& subjects,
                                           const std::vector<std::vector<Vec2>>& landmarks, double lambda) {
  if (landmarks.size() != subjects.size()) return makeError("registration: one landmark set per subject is needed");
  std::vector<Vec2> mean(68, Vec2::Zero());
  int count = 0;
  for (const auto& l : landmarks) {
    if (l.empty()) continue;
    if (l.size() != 68) return makeError("registration: landmark sets must have 68 points");
    for (std::size_t k = 0; k < 68; ++k) mean[k] += l[k];
    ++count;
  }
  if (count == 0) return makeError("registration: no subject has landmarks");
  for (Vec2& m : mean) m /= count;
  for (std::size_t s = 0; s < subjects.size(); ++s) {
    if (landmarks[s].empty()) continue;
    // out(p) = in(f(p)): f carries the mean's landmarks onto this subject's.
    auto f = ThinPlateSpline::fit(mean, landmarks[s], lambda);
    if (!f) return makeError("registration of subject " + std::to_string(s) + ": " + f.error().message);
    subjects[s] = warpSurface(subjects[s], *f);
  }
  return mean;
}

Result<ShapeWarp> makeShapeWarp(const FaceModel& model, const std::vector<Vec2>& userLandmarks, double lambda) {
  if (model.landmarks.size() != 68) return makeError("shape warp: the face model has no 68-point landmark template");
  if (userLandmarks.size() != 68) return makeError("shape warp: the user shape must have 68 landmarks");
  // The template's (x, y) in crop pixels: crop = (model + ½)/scale − ½.
  std::vector<Vec2> tpl;
  for (const Vec3& p : model.landmarks)
    tpl.emplace_back(fromScaledPixel(p.x(), model.scale), fromScaledPixel(p.y(), model.scale));
  auto f = ThinPlateSpline::fit(tpl, userLandmarks, lambda);
  if (!f) return makeError("shape warp: " + f.error().message);
  ShapeWarp w;
  w.width = model.width;
  w.height = model.height;
  w.shift.assign(static_cast<std::size_t>(model.width) * model.height, Eigen::Vector2f::Zero());
  for (int y = 0; y < model.height; ++y)
    for (int x = 0; x < model.width; ++x) {
      const Vec2 c(fromScaledPixel(x, model.scale), fromScaledPixel(y, model.scale));
      const Vec2 d = (*f)(c)-c;
      if (!d.allFinite()) return makeError("shape warp: the spline is not finite over the model");
      w.shift[model.index(x, y)] = d.cast<float>();
    }
  return w;
}

}  // namespace facelight::light
