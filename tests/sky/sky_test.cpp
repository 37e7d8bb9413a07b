// Sky model tests: Preetham reference values (numerics.md §3.1, computed from the paper's formulas), closed forms
// for the CIE overcast sky, and the defined behaviour at every edge of the models.
#include "facelight/render/sky.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "facelight/render/sh.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/sh_projection.hpp"
#include "facelight/render/sky_lighting.hpp"

namespace facelight::sky {
namespace {

Vec3 fromZenithAzimuth(double zenithDeg, double phiDeg) {
  const double t = degToRad(zenithDeg), p = degToRad(phiDeg);
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

Sky makeSky(const Vec3& sun, double t, SkyCondition c = SkyCondition::Clear) {
  SkyParams p;
  p.sunDirection = sun;
  p.turbidity = t;
  p.condition = c;
  auto s = Sky::create(p);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return *s;
}

TEST(Preetham, ZenithValuesMatchPaperFormulas) {
  struct Row {
    double t, sunDeg, y, x, yc;
  };
  const Row rows[] = {{2, 0, 15.50067, 0.26674, 0.27720},  {2, 30, 5.88674, 0.25142, 0.25592},
                      {2, 60, 3.48733, 0.23801, 0.24199},  {2, 90, 1.98820, 0.28294, 0.30445},
                      {3, 0, 29.47731, 0.27068, 0.28236},  {3, 30, 10.41309, 0.25343, 0.25979},
                      {3, 60, 5.13916, 0.24493, 0.25257},  {3, 90, 1.77270, 0.28373, 0.30531},
                      {6, 30, 22.06671, 0.26313, 0.27599}, {10, 90, 0.26420, 0.31528, 0.34417}};
  for (const Row& r : rows) {
    const XyY z = zenith(r.t, degToRad(r.sunDeg));
    EXPECT_NEAR(z.luminance, r.y, 1e-5) << "T=" << r.t << " sun " << r.sunDeg;
    EXPECT_NEAR(z.x, r.x, 1e-5);
    EXPECT_NEAR(z.y, r.yc, 1e-5);
  }
}

TEST(Preetham, FullSkySamplesMatchReference) {
  const Sky sky = makeSky(fromZenithAzimuth(30, 0), 3);
  struct Row {
    double theta, phi, y, x, yc;
  };
  const Row rows[] = {{45, 0, 18.818770, 0.270906, 0.280130},
                      {60, 90, 8.003709, 0.251334, 0.263879},
                      {80, 180, 7.855140, 0.276795, 0.295040},
                      {89.9, 90, 8.543043, 0.310274, 0.315955}};
  for (const Row& r : rows) {
    const XyY c = sky.modelXyY(fromZenithAzimuth(r.theta, r.phi));
    EXPECT_NEAR(c.luminance / r.y, 1.0, 1e-6) << "view " << r.theta << "," << r.phi;
    EXPECT_NEAR(c.x, r.x, 1e-6);
    EXPECT_NEAR(c.y, r.yc, 1e-6);
  }
  // RGB is the same colour: its luminance is Y (when in gamut).
  const Vec3 rgb = sky.radiance(fromZenithAzimuth(60, 90));
  EXPECT_NEAR(luminanceOf(rgb) / (8.003709 + kNightLuminance), 1.0, 1e-4);  // 7-digit sRGB matrix
  EXPECT_GT(rgb.z(), rgb.x()) << "a clear sky away from the sun is blue";
}

TEST(Preetham, TurbidityOutsideRangeIsClampedAndFlagged) {
  for (double t : {1.0, 1.2, 20.0, 12.0, 0.0, -5.0}) {
    const Sky sky = makeSky(fromZenithAzimuth(40, 0), t);
    EXPECT_TRUE(sky.diagnostics().turbidityClamped) << t;
    EXPECT_EQ(sky.diagnostics().turbidityUsed, t < 5 ? kMinTurbidity : kMaxTurbidity);
  }
  EXPECT_FALSE(makeSky(fromZenithAzimuth(40, 0), 3).diagnostics().turbidityExtrapolated);
  EXPECT_TRUE(makeSky(fromZenithAzimuth(40, 0), 1.7).diagnostics().turbidityExtrapolated);
  EXPECT_FALSE(makeSky(fromZenithAzimuth(40, 0), 1.7).diagnostics().turbidityClamped);
  SkyParams p;
  p.turbidity = std::nan("");
  EXPECT_FALSE(Sky::create(p).ok());
  p.turbidity = 3;
  p.sunDirection = Vec3::Zero();
  EXPECT_FALSE(Sky::create(p).ok());
  p.sunDirection = Vec3(0, 0, 1);
  p.groundAlbedo = 1.5;
  EXPECT_FALSE(Sky::create(p).ok());
}

TEST(Preetham, FiniteAndNonNegativeEverywhereAtTheEdges) {
  // The stiff set (numerics.md §3.1): T ∈ {1, 1.2, 2, 6, 10, 12, 20}, sun at zenith, near/at/below the horizon,
  // nadir; views on a grid including θ = 90° ± 1e-6 and the sun direction itself (γ = 0).
  for (double t : {1.0, 1.2, 2.0, 6.0, 10.0, 12.0, 20.0}) {
    for (double sunZ : {0.0, 45.0, 89.99, 90.0, 93.0, 95.0, 120.0, 180.0}) {
      const Vec3 sun = fromZenithAzimuth(sunZ, 30);
      const Sky sky = makeSky(sun, t);
      std::vector<Vec3> views = {sun, Vec3(0, 0, 1), Vec3(0, 0, -1)};
      for (double th : {0.0, 30.0, 60.0, 89.0, 90.0 - 1e-4, 90.0, 90.0 + 1e-4, 120.0}) {
        for (double ph = 0; ph < 360; ph += 45) views.push_back(fromZenithAzimuth(th, ph));
      }
      for (const Vec3& v : views) {
        const Vec3 l = sky.radiance(v);
        ASSERT_TRUE(l.allFinite()) << "T=" << t << " sun " << sunZ << " view " << v.transpose();
        EXPECT_GE(l.minCoeff(), 0.0) << "T=" << t << " sun " << sunZ << " view " << v.transpose();
      }
      EXPECT_TRUE(sky.sunIlluminance().allFinite());
    }
  }
}

TEST(Preetham, HorizonIsContinuousAboveAndGroundBelow) {
  const Sky sky = makeSky(fromZenithAzimuth(50, 0), 3);
  const Vec3 justAbove = sky.radiance(fromZenithAzimuth(90 - 1e-6, 90));
  const Vec3 above = sky.radiance(fromZenithAzimuth(90 - 1e-3, 90));
  EXPECT_LT((justAbove - above).norm(), 1e-3 * above.norm()) << "the sky is continuous into the horizon";
  // Below the horizon: the Lambertian ground, ρ/π (E_sky + E_sun cos θs), the same in every direction.
  const Vec3 ground = sky.radiance(fromZenithAzimuth(90 + 1e-6, 90));
  const Vec3 expect = 0.2 / kPi * (sky.skyHorizontalIlluminance() + sky.sunIlluminance() * std::cos(degToRad(50))) +
                      Vec3::Constant(0.2 * kNightLuminance);
  EXPECT_LT((ground - expect).norm(), 1e-12 * expect.norm());
  EXPECT_LT((sky.radiance(Vec3(0.3, 0.1, -0.9)) - ground).norm(), 1e-15);
  EXPECT_LT((sky.radiance(Vec3(1, 0, 0)) - ground).norm(), 1e-15) << "exactly on the horizon counts as ground";
}

TEST(Preetham, SunAtZenithIsAzimuthallySymmetric) {
  const Sky sky = makeSky(Vec3(0, 0, 1), 3);
  for (double th : {20.0, 60.0, 85.0}) {
    const Vec3 ref = sky.radiance(fromZenithAzimuth(th, 0));
    for (double ph = 30; ph < 360; ph += 30) EXPECT_LT((sky.radiance(fromZenithAzimuth(th, ph)) - ref).norm(), 1e-12);
  }
  EXPECT_NEAR(sky.modelXyY(Vec3(0, 0, 1)).luminance, 29.47731, 1e-5);
}

TEST(Preetham, SunBelowHorizonTwilightThenNight) {
  const Sky day = makeSky(fromZenithAzimuth(90 - 1e-9, 0), 3);
  const Sky twilightEdge = makeSky(fromZenithAzimuth(90 + 1e-9, 0), 3);
  const Sky twilight = makeSky(fromZenithAzimuth(93, 0), 3);
  const Sky night = makeSky(fromZenithAzimuth(110, 0), 3);
  EXPECT_EQ(day.diagnostics().sunState, SunState::Day);
  EXPECT_TRUE(day.sunVisible());
  EXPECT_EQ(twilight.diagnostics().sunState, SunState::Twilight);
  EXPECT_FALSE(twilight.sunVisible());
  EXPECT_EQ(night.diagnostics().sunState, SunState::Night);
  // Sky radiance is continuous across the horizon crossing of the sun...
  const Vec3 v = fromZenithAzimuth(60, 45);
  EXPECT_LT((day.radiance(v) - twilightEdge.radiance(v)).norm(), 1e-6 * day.radiance(v).norm());
  // ...at −3° it is half the horizon-sun sky (smoothstep(0.5) = 0.5) plus the floor...
  EXPECT_NEAR(twilight.diagnostics().twilightFactor, 0.5, 1e-12);
  EXPECT_LT((twilight.radiance(v) -
             (0.5 * (day.radiance(v) - Vec3::Constant(kNightLuminance)) + Vec3::Constant(kNightLuminance)))
                .norm(),
            1e-6 * day.radiance(v).norm());
  // ...and at night only the uniform floor remains.
  EXPECT_LT((night.radiance(v) - Vec3::Constant(kNightLuminance)).norm(), 1e-15);
  EXPECT_EQ(night.sunIlluminance(), Vec3::Zero());
}

TEST(SunLight, AirMassAndAttenuation) {
  EXPECT_NEAR(airMass(0), 1.0, 5e-4);
  EXPECT_NEAR(airMass(kPi / 2), 37.92, 0.05);  // Kasten & Young 1989 at the horizon
  const Vec3 high = sunIlluminanceClear(3, 0), low = sunIlluminanceClear(3, degToRad(80));
  EXPECT_GT(luminanceOf(high), 80.0);
  EXPECT_LT(luminanceOf(high), kExtraterrestrialIlluminance);
  EXPECT_LT(luminanceOf(low), luminanceOf(high));
  EXPECT_GT(low.x() / low.z(), high.x() / high.z()) << "a low sun is redder";
  EXPECT_LT(luminanceOf(sunIlluminanceClear(6, 0)), luminanceOf(high)) << "haze dims the sun";
}

TEST(CieOvercast, ClosedForms) {
  const double elev = degToRad(35);
  const Sky sky = makeSky(fromZenithAzimuth(55, 0), 3, SkyCondition::Overcast);
  const double lz = 0.123 + 8.6 * std::sin(elev);
  EXPECT_NEAR(sky.modelXyY(Vec3(0, 0, 1)).luminance, lz, 1e-9);
  EXPECT_NEAR(sky.modelXyY(fromZenithAzimuth(90 - 1e-9, 0)).luminance, lz / 3, 1e-5);  // horizon = zenith / 3
  EXPECT_FALSE(sky.sunVisible()) << "the sun is behind the cloud";
  // E_h = 7π/9 L_z for the CIE overcast sky; neutral colour, so every channel equals the luminance.
  // (The 7-digit sRGB matrix maps D65 to R = G = B only to ~3e-4.)
  EXPECT_NEAR(luminanceOf(sky.skyHorizontalIlluminance()), 7 * kPi / 9 * lz, 1e-6 * lz);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(sky.skyHorizontalIlluminance()[k] / (7 * kPi / 9 * lz), 1.0, 5e-4);
  const Vec3 rgb = sky.radiance(Vec3(0, 0, 1));
  EXPECT_NEAR(rgb.x() / rgb.z(), 1.0, 2e-3) << "D65 maps to R = G = B";
}

TEST(SkyLighting, ProjectionDcMatchesClosedFormForOvercast) {
  const Sky sky = makeSky(fromZenithAzimuth(55, 0), 3, SkyCondition::Overcast);
  const LightingPlan plan = planLighting(sky);
  EXPECT_EQ(plan.skyBand, 2);  // 2 bands leave 5.7 % RMS irradiance error on this sky, 3 bands 0.2 %
  EXPECT_FALSE(plan.sun);
  const SkyLighting l = projectSky(sky, plan);
  // ∫ L dω = 4π L_z/3 over the sky + 2π L_ground below (+ the floor), and c_00 = ∫ L dω / (2√π).
  const double lz = 0.123 + 8.6 * std::sin(degToRad(35));
  for (int k = 0; k < 3; ++k) {
    const double total = (4 * kPi * lz / 3) * (sky.radiance(Vec3(0, 0, 1))[k] - kNightLuminance) / lz +
                         2 * kPi * sky.groundRadiance()[k] + 2 * kPi * kNightLuminance * (1 + 0.2);
    EXPECT_NEAR(l.skyRadiance.channel[static_cast<std::size_t>(k)][0], total / (2 * std::sqrt(kPi)), 1e-6 * total);
  }
  // Symmetric about z: no m ≠ 0 terms.
  for (int i : {1, 3}) EXPECT_NEAR(l.skyRadiance.channel[1][static_cast<std::size_t>(i)], 0.0, 1e-9 * lz);
}

TEST(SkyLighting, ClearSkyIrradianceAgainstBruteForce) {
  const Sky sky = makeSky(fromZenithAzimuth(40, 120), 3);
  const LightingPlan plan = planLighting(sky);
  EXPECT_EQ(plan.skyBand, 2);
  EXPECT_TRUE(plan.sun && plan.sunShadow);
  const SkyLighting cheap = projectSky(sky, plan);
  const SkyLighting full = projectSky(sky, fullPlan(sky, 8));
  // Brute force: a fine split Gauss–Legendre integral of radiance × max(n·ω, 0) (+ the sun, exactly).
  auto brute = [&](const Vec3& n) {
    Vec3 e = Vec3::Zero();
    std::vector<double> x, w;
    sh::gaussLegendreNodes(96, x, w);
    for (int hemi = 0; hemi < 2; ++hemi) {
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double z = hemi == 0 ? 0.5 * (x[i] + 1) : 0.5 * (x[i] - 1);
        const double s = std::sqrt(1 - z * z);
        for (int j = 0; j < 192; ++j) {
          const double phi = 2 * kPi * (j + 0.5) / 192;
          const Vec3 d(s * std::cos(phi), s * std::sin(phi), z);
          e += sky.radiance(d) * (0.5 * w[i] * 2 * kPi / 192 * std::max(0.0, n.dot(d)));
        }
      }
    }
    return Vec3(e + std::max(0.0, n.dot(sky.sunDirection())) * sky.sunIlluminance());
  };
  for (const Vec3& n : {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0.2, 0.3, -0.9).normalized()}) {
    const Vec3 ref = brute(n);
    const Vec3 eCheap = irradiance(cheap, n), eFull = irradiance(full, n);
    // Relative to the horizontal sky irradiance (the scale of the SH part).
    const double scale = luminanceOf(sky.skyHorizontalIlluminance());
    EXPECT_LT((eFull - ref).cwiseAbs().maxCoeff(), 0.01 * scale) << "band 8, n=" << n.transpose();
    EXPECT_LT((eCheap - ref).cwiseAbs().maxCoeff(), 0.05 * scale) << "band 2, n=" << n.transpose();
  }
}

TEST(SkyLighting, PlansForEachSkyState) {
  EXPECT_EQ(planLighting(makeSky(fromZenithAzimuth(110, 0), 3)).skyBand, 1);
  EXPECT_FALSE(planLighting(makeSky(fromZenithAzimuth(93, 0), 3)).sun);
  EXPECT_TRUE(planLighting(makeSky(fromZenithAzimuth(10, 0), 3)).sun);
  EXPECT_FALSE(planLighting(makeSky(fromZenithAzimuth(10, 0), 3, SkyCondition::Overcast)).sunShadow);
}

}  // namespace
}  // namespace facelight::sky
