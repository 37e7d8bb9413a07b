// The Preetham sky (render/sky) at numerics.md §3.1's reference values and stiff set: the zenith formulas and full
// sky samples against the paper's formulas evaluated independently (numerics.md's probe values), and every edge —
// turbidity 1…20 (B_Y > 0 below 1.2), the sun from the zenith to the nadir, views at the horizon ± 1e-4° and below.
// Double only (the sky is evaluated on the CPU and projected into SH).
#include <gtest/gtest.h>

#include "facelight/render/sky.hpp"
#include "table.hpp"

namespace facelight::sky {
namespace {

using stability::kNone;
using stability::record;
using stability::sci;

Vec3 zenithAzimuth(double zenithDeg, double phiDeg) {
  const double t = degToRad(zenithDeg), p = degToRad(phiDeg);
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

TEST(StabilitySky, PreethamReferenceValues) {
  struct Z {
    double t, sunDeg, y, x, yc;
  };
  const Z zs[] = {{2, 0, 15.50067, 0.26674, 0.27720},  {2, 90, 1.98820, 0.28294, 0.30445},
                  {3, 0, 29.47731, 0.27068, 0.28236},  {3, 90, 1.77270, 0.28373, 0.30531},
                  {6, 30, 22.06671, 0.26313, 0.27599}, {10, 90, 0.26420, 0.31528, 0.34417}};
  double worst = 0;
  for (const Z& r : zs) {
    const XyY z = zenith(r.t, degToRad(r.sunDeg));
    worst = std::max({worst, std::abs(z.luminance - r.y), std::abs(z.x - r.x), std::abs(z.y - r.yc)});
  }
  record({"render/sky", "Preetham zenith Y, x, y", "T 2…10, sun zenith 0…90°",
          "numerics.md §3.1 (the paper's formulas, 5 decimals)", sci(worst), kNone, "< 1e-5 (the digits given)",
          worst < 1e-5});
  SkyParams p;
  p.sunDirection = zenithAzimuth(30, 0);
  p.turbidity = 3;
  const auto sky = Sky::create(p);
  ASSERT_TRUE(sky.ok()) << sky.error().message;
  struct S {
    double theta, phi, y, x, yc;
  };
  const S ss[] = {{45, 0, 18.818770, 0.270906, 0.280130},
                  {60, 90, 8.003709, 0.251334, 0.263879},
                  {80, 180, 7.855140, 0.276795, 0.295040},
                  {89.9, 90, 8.543043, 0.310274, 0.315955}};
  double rel = 0;
  for (const S& r : ss) {
    const XyY c = sky->modelXyY(zenithAzimuth(r.theta, r.phi));
    rel = std::max({rel, std::abs(c.luminance / r.y - 1), std::abs(c.x - r.x), std::abs(c.y - r.yc)});
  }
  record({"render/sky", "Preetham full-sky samples, view to 89.9°", "T 3, sun at zenith 30°",
          "numerics.md §3.1 (6-7 digits)", sci(rel), kNone, "< 1e-6", rel < 1e-6});
}

TEST(StabilitySky, FiniteAndNonNegativeAtEveryEdge) {
  int bad = 0, evaluated = 0;
  double lowest = 1e300;
  for (double t : {1.0, 1.2, 2.0, 6.0, 10.0, 12.0, 20.0}) {
    for (double sunZ : {0.0, 45.0, 89.99, 90.0, 93.0, 95.0, 120.0, 180.0}) {
      SkyParams p;
      p.sunDirection = zenithAzimuth(sunZ, 30);
      p.turbidity = t;
      const auto sky = Sky::create(p);
      if (!sky) {
        ++bad;
        continue;
      }
      std::vector<Vec3> views = {p.sunDirection, Vec3(0, 0, 1), Vec3(0, 0, -1)};
      for (double th : {0.0, 60.0, 89.0, 90.0 - 1e-4, 90.0, 90.0 + 1e-4, 120.0})
        for (double ph = 0; ph < 360; ph += 45) views.push_back(zenithAzimuth(th, ph));
      for (const Vec3& v : views) {
        const Vec3 l = sky->radiance(v);
        ++evaluated;
        if (!l.allFinite() || l.minCoeff() < 0) ++bad;
        if (l.allFinite()) lowest = std::min(lowest, l.minCoeff());
      }
      if (!sky->sunIlluminance().allFinite()) ++bad;
    }
  }
  record({"render/sky", "radiance at every edge", "T 1…20 × sun zenith 0…180° × views incl. 90° ± 1e-4°, nadir",
          "finite and >= 0 (B_Y > 0 below T 1.2; e^{B/cos θ} overflows below the horizon unguarded)",
          std::to_string(bad) + " of " + std::to_string(evaluated) + " bad, lowest " + sci(lowest), kNone, "0 bad",
          bad == 0});
}

}  // namespace
}  // namespace facelight::sky
