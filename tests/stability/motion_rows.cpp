// Magnetometer calibration (pipeline/motion calibration.hpp) at its stiff cases: samples from turning the unit
// about one axis only (a ring) with sensor noise, a wobbling ring, a hemisphere, the whole sphere, soft iron.
// No float path. Reference: the simulated truth (closed form: a known field, hard iron and soft iron).
#include <gtest/gtest.h>

#include <random>

#include "facelight/motion/calibration.hpp"
#include "table.hpp"

namespace facelight::motion {
namespace {

using stability::kNone;
using stability::record;
using stability::sci;

const Vec3 kHardIron(25, -14, 40);  // µT
constexpr double kField = 48;       // µT: horizontal 25, vertical −41 (mid-latitudes)

/// Raw samples of the unit turned through yaw only (about its z axis), with `wobble_deg` of uniform tilt about a
/// random horizontal axis per sample, or over a cap of directions up to `capPolar_deg` from +z, plus noise.
std::vector<Vec3> samples(int n, double noise_uT, double wobble_deg, double capPolar_deg, std::uint32_t seed,
                          const Mat3& soft = Mat3::Identity()) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, noise_uT);
  std::uniform_real_distribution<double> u(0, 1);
  const Vec3 earth = Vec3(25, 0, -41).normalized() * kField;
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i) {
    Vec3 body;
    if (capPolar_deg > 0) {  // directions uniform over the cap θ <= capPolar about +z
      const double cmin = std::cos(degToRad(capPolar_deg));
      const double z = cmin + (1 - cmin) * u(rng), phi = 2 * kPi * u(rng), s = std::sqrt(1 - z * z);
      body = kField * Vec3(s * std::cos(phi), s * std::sin(phi), z);
    } else {
      const double yaw = 2 * kPi * i / n;
      const double tilt = degToRad(wobble_deg) * (2 * u(rng) - 1), axis = 2 * kPi * u(rng);
      const Mat3 r =
          (Eigen::AngleAxisd(tilt, Vec3(std::cos(axis), std::sin(axis), 0)) * Eigen::AngleAxisd(yaw, Vec3::UnitZ()))
              .toRotationMatrix();
      body = r.transpose() * earth;
    }
    out.push_back(soft * body + kHardIron + Vec3(g(rng), g(rng), g(rng)));
  }
  return out;
}

std::string outcome(const Result<SphereFit>& f) {
  if (!f) {  // the coverage the message gives, if any
    const std::string& m = f.error().message;
    const auto at = m.find("(coverage ");
    return at == std::string::npos ? "refused" : "refused " + m.substr(at, m.find(' ', at + 10) - at) + ")";
  }
  return "centre off " + sci((f->centre - kHardIron).norm()) + " µT, rms " + sci(f->rmsResidual) + " µT, coverage " +
         sci(f->coverage);
}

TEST(StabilityMagnetometer, FlatRingWithNoiseIsRefused) {
  // Before the fix: accepted, the centre ~30 µT off along the ring's axis with an rms as small as the noise.
  const auto ring = samples(200, 0.5, 0, 0, 1);
  const auto sphere = fitSphere(ring);
  const auto ellipsoid = fitEllipsoid(ring, kField);
  record({"motion/calibration", "sphere fit, flat ring (turned about one axis), noise 0.5 µT",
          "200 samples, |B| 48 µT, hard iron (25, −14, 40) µT", "truth: the simulated hard iron", outcome(sphere),
          kNone, "refused (a centre tens of µT off must not look good)", !sphere.ok()});
  record({"motion/calibration", "ellipsoid fit, the same ring", "as above, reference radius 48 µT",
          "truth: the simulated hard iron",
          ellipsoid ? "centre off " + sci((ellipsoid->centre - kHardIron).norm()) + " µT" : "refused", kNone, "refused",
          !ellipsoid.ok()});
  ASSERT_FALSE(sphere.ok());
  EXPECT_NE(sphere.error().message.find("orientations"), std::string::npos) << sphere.error().message;
  // The fit itself, forced to accept the ring (minCoverage 0), is as bad as the issue says: the reason to refuse.
  const auto forced = fitSphere(ring, 0.0);
  ASSERT_TRUE(forced.ok()) << forced.error().message;
  record({"motion/calibration", "sphere fit forced on the ring (minCoverage 0)", "the ring above",
          "truth: the simulated hard iron", outcome(forced), kNone,
          "centre > 5 µT off with rms < 1 µT (why the ring is refused)",
          (forced->centre - kHardIron).norm() > 5 && forced->rmsResidual < 1});
}

TEST(StabilityMagnetometer, WobblingRingIsRefused) {
  const auto ring = samples(300, 0.5, 10, 0, 2);
  const auto f = fitSphere(ring);
  record({"motion/calibration", "sphere fit, ring with a ±10° wobble, noise 0.5 µT", "300 samples",
          "truth: the simulated hard iron", outcome(f), kNone, "refused (coverage < 0.25)", !f.ok()});
}

TEST(StabilityMagnetometer, HemisphereAndSphereAreAccepted) {
  for (const double cap : {90.0, 180.0}) {
    const auto pts = samples(300, 0.5, 0, cap, 3);
    const auto f = fitSphere(pts);
    const double err = f ? (f->centre - kHardIron).norm() : NAN;
    record({"motion/calibration", cap < 100 ? "sphere fit, a hemisphere of directions" : "sphere fit, every direction",
            "300 samples, noise 0.5 µT", "truth: the simulated hard iron", outcome(f), kNone,
            "accepted, centre within 0.5 µT", f.ok() && err < 0.5});
  }
}

TEST(StabilityMagnetometer, FusionHardIronCase) {
  // Fusion's test (numerics.md §6.1): 100 unit-sphere samples, 1 % noise, offset (0.1, 0.2, 0.3).
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0, 1), noise(0, 0.01);
  std::vector<Vec3> pts;
  for (int i = 0; i < 100; ++i)
    pts.push_back(Vec3(g(rng), g(rng), g(rng)).normalized() + Vec3(0.1, 0.2, 0.3) +
                  Vec3(noise(rng), noise(rng), noise(rng)));
  const auto f = fitSphere(pts);
  const double err = f ? (f->centre - Vec3(0.1, 0.2, 0.3)).norm() : NAN;
  record({"motion/calibration", "sphere fit, Fusion's hard-iron case", "100 unit-sphere samples, 1 % noise",
          "truth (0.1, 0.2, 0.3)", f ? sci(err) : "refused", kNone, "< 0.01", f.ok() && err < 0.01});
}

TEST(StabilityMagnetometer, EllipsoidExactSoftIron) {
  Mat3 soft;
  soft << 1.10, 0.05, -0.02, 0.05, 0.92, 0.03, -0.02, 0.03, 1.03;
  const auto pts = samples(300, 0, 0, 180, 9, soft);
  const auto f = fitEllipsoid(pts, kField);
  const double err = f ? std::max((f->centre - kHardIron).norm(), (f->correction - soft.inverse()).norm()) : NAN;
  record({"motion/calibration", "ellipsoid fit, soft + hard iron, no noise", "300 samples over the sphere",
          "truth: S⁻¹ and the hard iron (closed form)", f ? sci(err) : "refused", kNone, "< 1e-8",
          f.ok() && err < 1e-8});
}

}  // namespace
}  // namespace facelight::motion
