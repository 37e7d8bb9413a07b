#include "facelight/light/direction_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "facelight/light/shading_estimator.hpp"  // fibonacciSphere

namespace facelight::light {
namespace {

bool usable(const Vec3& v) { return v.allFinite() && v.norm() > 1e-9; }

// The smooth step 1 → 0 as a goes from a0 to a1 (a0 < a1).
double fadeOut(double a, double a0, double a1) {
  if (a <= a0) return 1;
  if (a >= a1) return 0;
  const double t = (a - a0) / (a1 - a0);
  return 1 - t * t * (3 - 2 * t);
}

Status checkSettings(const DirectionMapSettings& s) {
  const double v[] = {s.ridge, s.maxCorrection_deg, s.coverage_deg, s.fade_deg};
  for (double x : v)
    if (!std::isfinite(x) || x < 0) return makeError("direction map: settings must be finite and ≥ 0");
  if (s.supportPoints < 8 || s.supportPoints > 100000)
    return makeError("direction map: supportPoints must be in [8, 100000]");
  return {};
}

}  // namespace

Eigen::Matrix<double, DirectionMap::kFeatures, 1> DirectionMap::features(const Vec3& d) {
  Eigen::Matrix<double, kFeatures, 1> f;
  f << d.x(), d.y(), d.z(), d.x() * d.x(), d.y() * d.y(), d.x() * d.y(), d.x() * d.z(), d.y() * d.z(), 1.0;
  return f;
}

Result<DirectionMap> DirectionMap::fit(const std::vector<DirectionPair>& pairs, const DirectionMapSettings& settings) {
  if (Status ok = checkSettings(settings); !ok) return ok.error();
  using M9 = Eigen::Matrix<double, kFeatures, kFeatures>;
  M9 a = M9::Zero();                      // Φ Φᵀ
  Eigen::Matrix<double, kFeatures, 3> b;  // Φ Tᵀ
  b.setZero();
  std::vector<Vec3> learnt;
  for (const DirectionPair& p : pairs) {
    if (!usable(p.estimate) || !usable(p.truth)) continue;
    const Vec3 e = p.estimate.normalized(), t = p.truth.normalized();
    const auto f = features(e);
    a += f * f.transpose();
    b += f * t.transpose();
    learnt.push_back(e);
  }
  if (learnt.size() < 2 * kFeatures)
    return makeError("direction map: " + std::to_string(learnt.size()) + " usable pairs, at least " +
                     std::to_string(2 * kFeatures) + " needed");
  Coefficients w0 = Coefficients::Zero();
  w0.leftCols<3>() = Mat3::Identity();
  a += settings.ridge * M9::Identity();
  b += settings.ridge * w0.transpose();
  const Eigen::LDLT<M9> ldlt(a);
  const auto pivots = ldlt.vectorD();
  if (ldlt.info() != Eigen::Success || !(pivots.minCoeff() > 1e-12 * std::max(1.0, pivots.maxCoeff())))
    return makeError("direction map: the pairs' features are degenerate (add a ridge)");
  DirectionMap m;
  m.s_ = settings;
  m.w_ = ldlt.solve(b).transpose();
  if (!m.w_.allFinite()) return makeError("direction map: the fit is not finite");
  // The support: the sphere's points near a learnt estimate.
  const double near = std::cos(degToRad(settings.coverage_deg));
  for (const Vec3& q : fibonacciSphere(settings.supportPoints)) {
    for (const Vec3& e : learnt) {
      if (q.dot(e) >= near) {
        m.support_.push_back(q);
        break;
      }
    }
  }
  if (m.support_.empty()) m.support_.push_back(learnt.front());  // coverage 0: the first estimate alone
  return m;
}

Vec3 DirectionMap::raw(const Vec3& d) const {
  if (empty() || !usable(d)) return d;
  const Vec3 out = w_ * features(d.normalized());
  return usable(out) ? out.normalized() : d.normalized();
}

double DirectionMap::weight(const Vec3& d) const {
  if (empty() || !usable(d)) return 0;
  const Vec3 u = d.normalized();
  double best = -1;
  for (const Vec3& q : support_) best = std::max(best, q.dot(u));
  const double a = radToDeg(std::acos(std::clamp(best, -1.0, 1.0)));
  return fadeOut(a, s_.coverage_deg, s_.coverage_deg + s_.fade_deg);
}

Vec3 DirectionMap::apply(const Vec3& d) const {
  if (empty() || !usable(d)) return d;
  const Vec3 u = d.normalized();
  const double w = weight(u);
  if (w <= 0) return u;
  const Vec3 target = raw(u);
  const Vec3 axis = u.cross(target);
  const double s = axis.norm();
  const double angle = std::atan2(s, u.dot(target));  // 0 … π
  if (s < 1e-12) return u;  // no correction, or exactly reversed (no great circle to turn along): none
  const double turn = w * std::min(angle, degToRad(s_.maxCorrection_deg));
  const Vec3 k = axis / s;  // Rodrigues about k, by turn (k ⟂ u)
  return (std::cos(turn) * u + std::sin(turn) * k.cross(u)).normalized();
}

Vec3 mapCameraDirection(const DirectionMap& map, const Vec3& d, const Quat& R_cam_head) {
  const Quat q = R_cam_head.normalized();
  return (q * map.apply(q.inverse() * d)).normalized();
}

void applyDirectionMap(LightEstimate& e, const DirectionMap& map, const Quat& R_cam_head) {
  if (map.empty()) return;
  for (DirectionalLight& l : e.lights) l.direction = mapCameraDirection(map, l.direction, R_cam_head);
}

std::string DirectionMap::toText() const {
  std::ostringstream o;
  o.precision(17);
  o << "facelight-direction-map 1\n";
  std::string prov = provenance;
  std::replace(prov.begin(), prov.end(), '\n', ' ');
  o << "provenance " << prov << "\n";
  std::string learnt = learntFor;
  std::replace(learnt.begin(), learnt.end(), '\n', ' ');
  o << "learnt_for " << learnt << "\n";
  o << "ridge " << s_.ridge << "\nmax_correction_deg " << s_.maxCorrection_deg << "\ncoverage_deg " << s_.coverage_deg
    << "\nfade_deg " << s_.fade_deg << "\nsupport_points " << s_.supportPoints << "\n";
  for (int r = 0; r < 3; ++r) {
    o << "w";
    for (int c = 0; c < kFeatures; ++c) o << " " << w_(r, c);
    o << "\n";
  }
  o << "support " << support_.size() << "\n";
  for (const Vec3& q : support_) o << q.x() << " " << q.y() << " " << q.z() << "\n";
  return o.str();
}

Result<DirectionMap> DirectionMap::fromText(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  int lineNo = 0;
  auto bad = [&](const std::string& why) {
    return makeError("direction map, line " + std::to_string(lineNo) + ": " + why);
  };
  auto next = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++lineNo;
    return true;
  };
  if (!next() || line != "facelight-direction-map 1") return bad("not a facelight-direction-map 1 file");
  DirectionMap m;
  if (!next() || line.rfind("provenance", 0) != 0) return bad("expected 'provenance TEXT'");
  m.provenance = line.size() > 11 ? line.substr(11) : "";
  if (!next() || line.rfind("learnt_for", 0) != 0) return bad("expected 'learnt_for TEXT'");
  m.learntFor = line.size() > 11 ? line.substr(11) : "";
  auto number = [&](const char* key, double& v) -> Status {
    if (!next()) return bad(std::string("expected '") + key + " VALUE', got the end");
    std::istringstream f(line);
    std::string k;
    if (!(f >> k >> v) || k != key || !std::isfinite(v)) return bad(std::string("expected '") + key + " VALUE'");
    return {};
  };
  double pts = 0;
  for (auto [key, dst] : {std::pair<const char*, double*>{"ridge", &m.s_.ridge},
                          {"max_correction_deg", &m.s_.maxCorrection_deg},
                          {"coverage_deg", &m.s_.coverage_deg},
                          {"fade_deg", &m.s_.fade_deg},
                          {"support_points", &pts}})
    if (Status ok = number(key, *dst); !ok) return ok.error();
  if (!(pts >= 8 && pts <= 100000)) return bad("support_points must be in [8, 100000]");  // before the cast
  m.s_.supportPoints = static_cast<int>(pts);
  if (Status ok = checkSettings(m.s_); !ok) return bad(ok.error().message);
  for (int r = 0; r < 3; ++r) {
    if (!next()) return bad("expected a row 'w' of 9 numbers, got the end");
    std::istringstream f(line);
    std::string k;
    f >> k;
    if (k != "w") return bad("expected a row 'w' of 9 numbers");
    for (int c = 0; c < kFeatures; ++c)
      if (!(f >> m.w_(r, c)) || !std::isfinite(m.w_(r, c))) return bad("expected a row 'w' of 9 finite numbers");
  }
  std::size_t n = 0;
  {
    if (!next()) return bad("expected 'support N', got the end");
    std::istringstream f(line);
    std::string k;
    if (!(f >> k >> n) || k != "support" || n < 1 || n > 100000) return bad("expected 'support N', 1 ≤ N ≤ 100000");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!next()) return bad("expected " + std::to_string(n) + " support directions, got " + std::to_string(i));
    std::istringstream f(line);
    Vec3 q;
    if (!(f >> q.x() >> q.y() >> q.z()) || !usable(q)) return bad("expected a finite non-zero direction 'x y z'");
    m.support_.push_back(q.normalized());
  }
  while (next())
    if (line.find_first_not_of(" \t\r") != std::string::npos) return bad("unexpected text after the support");
  return m;
}

}  // namespace facelight::light
