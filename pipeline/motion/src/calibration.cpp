#include "facelight/motion/calibration.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace facelight::motion {

void GyroBiasCalibrator::add(const Vec3& g) {
  ++n_;
  const Vec3 delta = g - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_ += delta.cwiseProduct(g - mean_);
}

Result<Vec3> GyroBiasCalibrator::result(std::size_t minSamples, double maxStd) const {
  if (n_ < std::max<std::size_t>(minSamples, 2)) {
    return makeError("gyro calibration: " + std::to_string(n_) + " samples, need " + std::to_string(minSamples));
  }
  const Vec3 sd = (m2_ / static_cast<double>(n_ - 1)).cwiseSqrt();
  if (sd.maxCoeff() > maxStd) {
    return makeError("gyro calibration: the unit moved (rate std " + std::to_string(radToDeg(sd.maxCoeff())) +
                     " deg/s > " + std::to_string(radToDeg(maxStd)) + " deg/s); keep it still and retry");
  }
  return mean_;
}

namespace {

/// sqrt(λmin/λmax) of the samples' scatter about their mean: 1 for samples spread evenly over a sphere, 0.5 for a
/// hemisphere, ~σ/r for a ring (the unit turned about one axis) with sensor noise σ. Independent of the fit.
double directionCoverage(std::span<const Vec3> pts) {
  Vec3 mean(0, 0, 0);
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Mat3 scatter = Mat3::Zero();
  for (const auto& p : pts) scatter += (p - mean) * (p - mean).transpose();
  const Vec3 ev = Eigen::SelfAdjointEigenSolver<Mat3>(scatter, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(ev.maxCoeff() > 0) || !ev.allFinite()) return 0;
  return std::sqrt(std::max(0.0, ev.minCoeff()) / ev.maxCoeff());
}

Status checkCoverage(const char* fit, std::span<const Vec3> pts, double minCoverage, double& coverage) {
  coverage = directionCoverage(pts);
  if (coverage >= minCoverage) return {};
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%s: the samples do not span enough orientations (coverage %.3f < %.3f: their thinnest spread is "
                "%.1f %% of their widest, a ring or a patch); turn the unit through all directions",
                fit, coverage, minCoverage, 100 * coverage);
  return makeError(buf);
}

}  // namespace

Result<SphereFit> fitSphere(std::span<const Vec3> pts, double minCoverage) {
  if (pts.size() < 4) return makeError("sphere fit: need >= 4 points, got " + std::to_string(pts.size()));
  for (const auto& p : pts)
    if (!p.allFinite()) return makeError("sphere fit: a sample is not finite");
  double coverage = 0;
  if (Status s = checkCoverage("sphere fit", pts, minCoverage, coverage); !s) return s.error();
  Eigen::MatrixXd a(pts.size(), 4);
  Eigen::VectorXd b(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    a.row(static_cast<Eigen::Index>(i)) << pts[i].x(), pts[i].y(), pts[i].z(), 1.0;
    b(static_cast<Eigen::Index>(i)) = pts[i].squaredNorm();
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(1e-10);
  if (qr.rank() < 4) return makeError("sphere fit: points are degenerate (coplanar or repeated)");
  const Eigen::Vector4d th = qr.solve(b);
  SphereFit f;
  f.centre = 0.5 * th.head<3>();
  const double r2 = th(3) + f.centre.squaredNorm();
  if (!(r2 > 0)) return makeError("sphere fit: negative squared radius (points do not lie on a sphere)");
  f.radius = std::sqrt(r2);
  double ss = 0;
  for (const auto& p : pts) ss += std::pow((p - f.centre).norm() - f.radius, 2);
  f.rmsResidual = std::sqrt(ss / static_cast<double>(pts.size()));
  f.coverage = coverage;
  return f;
}

Result<EllipsoidFit> fitEllipsoid(std::span<const Vec3> pts, std::optional<double> radius, double minCoverage) {
  if (pts.size() < 9) return makeError("ellipsoid fit: need >= 9 points, got " + std::to_string(pts.size()));
  if (radius && !(*radius > 0 && std::isfinite(*radius)))
    return makeError("ellipsoid fit: reference radius must be finite and > 0");
  for (const auto& p : pts)
    if (!p.allFinite()) return makeError("ellipsoid fit: a sample is not finite");
  double coverage = 0;
  if (Status s = checkCoverage("ellipsoid fit", pts, minCoverage, coverage); !s) return s.error();
  // Centre and scale the data first so the normal equations are well conditioned.
  Vec3 mean(0, 0, 0);
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  double scale = 0;
  for (const auto& p : pts) scale += (p - mean).norm();
  scale /= static_cast<double>(pts.size());
  if (!(scale > 0)) return makeError("ellipsoid fit: all points are identical");

  Eigen::MatrixXd a(pts.size(), 9);
  Eigen::VectorXd ones = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec3 p = (pts[i] - mean) / scale;
    const double x = p.x(), y = p.y(), z = p.z();
    a.row(static_cast<Eigen::Index>(i)) << x * x, y * y, z * z, 2 * y * z, 2 * x * z, 2 * x * y, 2 * x, 2 * y, 2 * z;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(1e-9);
  if (qr.rank() < 9) {
    return makeError("ellipsoid fit: the samples do not span enough orientations (rank " + std::to_string(qr.rank()) +
                     " of 9); turn the unit through all directions");
  }
  const Eigen::Matrix<double, 9, 1> th = qr.solve(ones);
  Mat3 m;
  m << th(0), th(5), th(4), th(5), th(1), th(3), th(4), th(3), th(2);
  const Vec3 v(th(6), th(7), th(8));
  Eigen::SelfAdjointEigenSolver<Mat3> es(m);
  if (es.eigenvalues().minCoeff() <= 0) {
    return makeError("ellipsoid fit: the fitted quadric is not an ellipsoid (M not positive definite)");
  }
  const Vec3 c = -m.ldlt().solve(v);
  const double k = 1.0 + c.dot(m * c);
  if (!(k > 0)) return makeError("ellipsoid fit: degenerate quadric (1 + c'Mc <= 0)");
  Eigen::SelfAdjointEigenSolver<Mat3> es2(m / k);
  const Mat3 sUnit = es2.eigenvectors() * es2.eigenvalues().cwiseSqrt().asDiagonal() * es2.eigenvectors().transpose();
  // Back to data units: x = mean + scale·p, so S_data = sUnit / scale maps x − centre onto the unit sphere.
  EllipsoidFit f;
  f.centre = mean + scale * c;
  const Mat3 sData = sUnit / scale;
  f.radius = radius ? *radius : std::cbrt(1.0 / sData.determinant());
  f.correction = f.radius * sData;
  double ss = 0;
  for (const auto& p : pts) ss += std::pow((f.correction * (p - f.centre)).norm() - f.radius, 2);
  f.rmsResidual = std::sqrt(ss / static_cast<double>(pts.size()));
  f.coverage = coverage;
  return f;
}

ImuSample applyCalibration(const ImuSample& raw, const UnitCalibration& cal) {
  ImuSample s = raw;
  if (s.hasGyro) s.gyro_radps = raw.gyro_radps - cal.gyroBias_radps;
  if (s.hasAccel) s.accel_mps2 = cal.accelCorrection * (raw.accel_mps2 - cal.accelOffset_mps2);
  if (s.hasMag) s.mag_uT = cal.magSoftIron * (raw.mag_uT - cal.magHardIron_uT);
  return s;
}

namespace {

using nlohmann::json;

json vecJson(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json matJson(const Mat3& m) {
  json a = json::array();
  for (int r = 0; r < 3; ++r) a.push_back(json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return a;
}

Status readNumber(const json& j, double& out, const std::string& where) {
  if (!j.is_number()) return makeError(where + ": expected a number");
  out = j.get<double>();
  if (!std::isfinite(out)) return makeError(where + ": not finite");
  return {};
}

Status readVec(const json& doc, const char* key, Vec3& out, const std::string& source) {
  const std::string where = source + ": key \"" + key + "\"";
  if (!doc.contains(key)) return makeError(where + ": missing");
  const json& j = doc[key];
  if (!j.is_array() || j.size() != 3) return makeError(where + ": expected an array of 3 numbers");
  for (int i = 0; i < 3; ++i) {
    if (Status s = readNumber(j[static_cast<std::size_t>(i)], out[i], where + "[" + std::to_string(i) + "]"); !s) {
      return s;
    }
  }
  return {};
}

Status readMat(const json& doc, const char* key, Mat3& out, const std::string& source) {
  const std::string where = source + ": key \"" + key + "\"";
  if (!doc.contains(key)) return makeError(where + ": missing");
  const json& j = doc[key];
  if (!j.is_array() || j.size() != 3) return makeError(where + ": expected 3 rows of 3 numbers");
  for (std::size_t r = 0; r < 3; ++r) {
    if (!j[r].is_array() || j[r].size() != 3) return makeError(where + ": row " + std::to_string(r) + " needs 3");
    for (std::size_t c = 0; c < 3; ++c) {
      const std::string w = where + "[" + std::to_string(r) + "][" + std::to_string(c) + "]";
      if (Status s = readNumber(j[r][c], out(static_cast<int>(r), static_cast<int>(c)), w); !s) return s;
    }
  }
  if (!(std::abs(out.determinant()) > 1e-9)) return makeError(where + ": matrix is singular");
  return {};
}

}  // namespace

std::string serializeCalibration(const UnitCalibration& c) {
  json j;
  j["format"] = "facelight-imu-calibration";
  j["version"] = 1;
  j["unit_id"] = c.unitId;
  j["gyro_bias_radps"] = vecJson(c.gyroBias_radps);
  j["accel_offset_mps2"] = vecJson(c.accelOffset_mps2);
  j["accel_correction"] = matJson(c.accelCorrection);
  j["mag_hard_iron_uT"] = vecJson(c.magHardIron_uT);
  j["mag_soft_iron"] = matJson(c.magSoftIron);
  j["field_strength_uT"] = c.fieldStrength_uT;
  return j.dump(2) + "\n";
}

Result<UnitCalibration> parseCalibration(std::string_view text, const std::string& source) {
  json doc = json::parse(text.begin(), text.end(), nullptr, false);
  if (doc.is_discarded()) return makeError(source + ": not valid JSON");
  if (!doc.is_object()) return makeError(source + ": expected a JSON object");
  if (doc.value("format", std::string()) != "facelight-imu-calibration") {
    return makeError(source + ": key \"format\": expected \"facelight-imu-calibration\"");
  }
  if (!doc.contains("version") || !doc["version"].is_number_integer() || doc["version"].get<int>() != 1) {
    return makeError(source + ": key \"version\": only version 1 is understood");
  }
  UnitCalibration c;
  if (!doc.contains("unit_id") || !doc["unit_id"].is_string()) {
    return makeError(source + ": key \"unit_id\": missing or not a string");
  }
  c.unitId = doc["unit_id"].get<std::string>();
  if (Status s = readVec(doc, "gyro_bias_radps", c.gyroBias_radps, source); !s) return s.error();
  if (Status s = readVec(doc, "accel_offset_mps2", c.accelOffset_mps2, source); !s) return s.error();
  if (Status s = readMat(doc, "accel_correction", c.accelCorrection, source); !s) return s.error();
  if (Status s = readVec(doc, "mag_hard_iron_uT", c.magHardIron_uT, source); !s) return s.error();
  if (Status s = readMat(doc, "mag_soft_iron", c.magSoftIron, source); !s) return s.error();
  if (!doc.contains("field_strength_uT")) return makeError(source + ": key \"field_strength_uT\": missing");
  if (Status s = readNumber(doc["field_strength_uT"], c.fieldStrength_uT, source + ": key \"field_strength_uT\""); !s) {
    return s.error();
  }
  return c;
}

}  // namespace facelight::motion
