// The light estimation's stiff cases (pipeline/light): the shading estimator given a non-finite or zero head
// rotation on both paths (the similarity and the full pose), black and saturated frames, a known light; fuzzy
// c-means at tiny and huge coordinates and its reference memberships (numerics.md §7.1); circular statistics
// (§7.2). Double only (no float path).
#include <gtest/gtest.h>

#include <limits>

#include "../light/synthetic_face.hpp"
#include "facelight/light/circular.hpp"
#include "facelight/light/fcm.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "table.hpp"

namespace facelight::light {
namespace {

using stability::kNone;
using stability::record;
using stability::sci;

bool allFinite(const LightEstimate& e) {
  for (const auto& l : e.lights)
    if (!l.direction.allFinite() || !std::isfinite(l.intensity) || !std::isfinite(l.spread) ||
        !std::isfinite(l.confidence))
      return false;
  for (const auto& ch : e.ambient.channel)
    for (double v : ch)
      if (!std::isfinite(v)) return false;
  return e.lightColour.allFinite() && e.ambientColour.allFinite() && std::isfinite(e.residualRms);
}

std::string outcome(const LightEstimate& e) {
  if (!e.valid) return "refused: " + e.failure;
  std::string s = "valid";
  if (!e.lights.empty())
    s += ", direction (" + sci(e.lights[0].direction.x()) + ", " + sci(e.lights[0].direction.y()) + ", " +
         sci(e.lights[0].direction.z()) + "), confidence " + sci(e.lights[0].confidence);
  return s;
}

TEST(StabilityShading, NonFiniteHeadRotationIsRefusedOnEveryPath) {
  // Before the fix, the similarity path (no pose from landmarks) returned valid, a NaN direction, confidence 0.97.
  const FaceModel m = testing::sphereFace();
  const Vec3 l = cameraFromAzimuthElevation(degToRad(20), degToRad(15));
  const auto img = testing::render(m, l, 200, 20);
  ShadingEstimator est(m, {});
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* name;
    Quat q;
    bool fullPose;
  };
  for (const Case& c : {Case{"NaN head rotation, similarity path", Quat(nan, 0, 0, 0), false},
                        Case{"Inf head rotation, similarity path", Quat(inf, 0, 0, 0), false},
                        Case{"zero quaternion, similarity path", Quat(0, 0, 0, 0), false},
                        Case{"NaN head rotation, full-pose path", Quat(nan, 0, 0, 0), true}}) {
    FaceObservation face = alignedCropObservation();
    face.R_cam_head = c.q;
    face.poseFromLandmarks = c.fullPose;
    const LightEstimate e = est.estimate(testing::grayView(img, m.width, m.height), face);
    record({"light/shading", c.name, "synthetic sphere face lit from (20°, 15°)", "must refuse: no finite answer",
            outcome(e), kNone, "!valid, reason names the rotation; every number finite",
            !e.valid && e.failure.find("rotation") != std::string::npos && allFinite(e)});
  }
}

TEST(StabilityShading, KnownLightBlackAndSaturatedFrames) {
  const FaceModel m = testing::sphereFace();
  const Vec3 l = cameraFromAzimuthElevation(degToRad(25), degToRad(10));
  ShadingSettings settings;
  settings.horizonBins = 32;  // the renderer's
  settings.terminatorOffset = 0;
  ShadingEstimator est(m, settings);
  const auto img = testing::render(m, l, 200, 20);
  const LightEstimate e = est.estimate(testing::grayView(img, m.width, m.height), alignedCropObservation());
  const double err = e.valid && !e.lights.empty() ? radToDeg(angleBetween(e.lights[0].direction, l)) : NAN;
  record({"light/shading", "known light on the model's own render", "Lambert render, light (25°, 10°), ambient 20",
          "the rendered light (closed form)", sci(err) + "°", kNone, "< 1.5°, every number finite",
          err < 1.5 && allFinite(e)});
  std::vector<std::uint8_t> black(static_cast<std::size_t>(m.width) * m.height, 0), white(black.size(), 255);
  for (const auto& [name, px] : {std::pair{"black frame", &black}, std::pair{"saturated frame", &white}}) {
    const LightEstimate b = est.estimate(testing::grayView(*px, m.width, m.height), alignedCropObservation());
    record({"light/shading", name, "every pixel 0 / 255", "must refuse", outcome(b), kNone, "!valid, finite",
            !b.valid && allFinite(b)});
  }
}

/// Two clusters of three points at (1, 1.1, 1.2)·s and (5, 5.1, 5.2)·s on a line: centres 1.1·s and 5.1·s.
TEST(StabilityFcm, DistinctClustersAtAnyScale) {
  // Before the fix, at s = 1e-170 the squared distances underflowed to 0, Bezdek's rule gave u = 1/2 to every
  // point and both centres merged at the mean (3.1·s); at s = 1e200 they overflowed (NaN).
  for (const double s : {1.0, 1e-150, 1e-170, 1e-300, 1e200}) {
    Eigen::MatrixXd X(1, 6);
    X << 1, 1.1, 1.2, 5, 5.1, 5.2;
    X *= s;
    const FcmResult r = fuzzyCMeans(X, {});
    double err = NAN;
    if (r.centres.rows() == 2 && r.centres.allFinite()) {
      const double lo = std::min(r.centres(0, 0), r.centres(1, 0)) / s,
                   hi = std::max(r.centres(0, 0), r.centres(1, 0)) / s;
      err = std::max(std::abs(lo - 1.1) / 1.1, std::abs(hi - 5.1) / 5.1);
    }
    // The memberships are symmetric, so the converged centres sit within ~1e-3 of the cluster means (m = 2 pulls
    // each a little towards the other cluster: the reference is the run at scale 1).
    Eigen::MatrixXd X1(1, 6);
    X1 << 1, 1.1, 1.2, 5, 5.1, 5.2;
    const FcmResult r1 = fuzzyCMeans(X1, {});
    double rel = NAN;
    if (r.centres.rows() == 2 && r.centres.allFinite()) {
      const double lo1 = std::min(r1.centres(0, 0), r1.centres(1, 0)),
                   hi1 = std::max(r1.centres(0, 0), r1.centres(1, 0));
      const double lo = std::min(r.centres(0, 0), r.centres(1, 0)) / s,
                   hi = std::max(r.centres(0, 0), r.centres(1, 0)) / s;
      rel = std::max(std::abs(lo - lo1) / lo1, std::abs(hi - hi1) / hi1);
    }
    record({"light/fcm", "two clusters, coordinates × " + sci(s), "(1, 1.1, 1.2, 5, 5.1, 5.2) × " + sci(s) + ", c = 2",
            "the same run at scale 1 (FCM is scale-invariant)",
            "centres vs scale 1: " + sci(rel) + " (vs the means " + sci(err) + ")", kNone,
            "relative < 1e-9, not merged", rel < 1e-9 && err < 0.05});
  }
}

TEST(StabilityFcm, ReferenceMemberships) {
  // numerics.md §7.1, centres {0, 10}.
  struct Case {
    const char* name;
    Eigen::VectorXd d2;
    double m;
    Eigen::VectorXd expect;
    double tol;
  };
  auto v = [](std::initializer_list<double> xs) {
    Eigen::VectorXd out(static_cast<Eigen::Index>(xs.size()));
    Eigen::Index i = 0;
    for (double x : xs) out[i++] = x;
    return out;
  };
  for (const Case& c : {Case{"x = 2, m = 2", v({4, 64}), 2, v({16.0 / 17, 1.0 / 17}), 1e-15},
                        Case{"x = 0 on a centre (Bezdek's rule)", v({0, 100}), 2, v({1, 0}), 0},
                        Case{"x = 3 on duplicated centres {3, 3, 9}", v({0, 0, 36}), 2, v({0.5, 0.5, 0}), 0},
                        Case{"x = 2, m = 25", v({4, 64}), 25, v({0.528849055, 0.471150945}), 1e-9},
                        Case{"x = 2, m = 1.0001 (hard limit, no overflow)", v({4, 64}), 1.0001, v({1, 0}), 1e-300}}) {
    Eigen::VectorXd u(c.d2.size());
    fcmMemberships(c.d2, c.m, u);
    const double err = (u - c.expect).cwiseAbs().maxCoeff();
    record({"light/fcm", "memberships, " + std::string(c.name), "squared distances to the centres",
            "closed form (numerics.md §7.1)", sci(err), kNone, "<= " + sci(c.tol), u.allFinite() && err <= c.tol});
  }
  Eigen::VectorXd u(2);
  fcmMemberships(v({4, 64}), 1.01, u);  // u2 = 1/(1 + 16^100) = 3.87e-121
  const double ref = 1 / (1 + std::pow(16.0, 100.0));
  record({"light/fcm", "memberships, x = 2, m = 1.01 (exponent 200)", "squared distances 4, 64",
          "closed form 1/(1 + 16^100) = 3.87e-121", sci(std::abs(u[1] - ref) / ref) + " relative", kNone,
          "relative < 1e-12", std::abs(u[1] - ref) / ref < 1e-12});
}

TEST(StabilityCircular, WrapAroundAndUndefinedMean) {
  // SciPy's test set (numerics.md §7.2): circmean 0.167690146°, R̄ 0.993544825999.
  std::vector<double> a;
  for (double d : {355.0, 5.0, 2.0, 359.0, 10.0, 350.0}) a.push_back(degToRad(d));
  const CircularSummary s = circularSummary(a);
  const double err = std::max(std::abs(radToDeg(s.mean) - 0.167690146), std::abs(s.resultant - 0.993544825999));
  record({"light/circular", "mean across 0°", "355, 5, 2, 359, 10, 350°", "SciPy circmean / R̄", sci(err), kNone,
          "< 1e-8", err < 1e-8});
  std::vector<double> opposite = {degToRad(90.0), degToRad(270.0)};
  const CircularSummary u = circularSummary(opposite);
  record({"light/circular", "antipodal pair (R̄ = 0)", "90°, 270°", "the mean is undefined",
          u.meanDefined ? "mean " + sci(radToDeg(u.mean)) + "°" : "undefined (NaN), R̄ " + sci(u.resultant), kNone,
          "meanDefined false", !u.meanDefined});
}

}  // namespace
}  // namespace facelight::light
