// Absolute light from the face: a synthetic Lambertian face of known absolute albedo under a known illuminance and
// a known uniform ambient, photographed through a known exposure and response, read by a least-squares fit in the
// shading estimator's units (shading_estimator.hpp: I = ρ_rel (s·max(n·l, 0) + c_0·Y_00), L_00 = c_0/π), must give
// back the illuminance in lux and the ambient's luminance — exactly with the true albedo as the prior's mean, in
// proportion to the albedo's error otherwise, and with the stated uncertainty covering the pixel noise's effect.
#include "facelight/photometry/face_light.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

namespace facelight::photometry {
namespace {

struct SyntheticFace {
  std::vector<Vec3> normal;
  std::vector<double> albedoRel;
};

SyntheticFace makeFace(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0.7, 1.3);
  SyntheticFace f;
  while (static_cast<int>(f.normal.size()) < n) {
    Vec3 v(g(rng), g(rng), g(rng));
    v.normalize();
    if (v.z() > -0.2) continue;  // facing the camera (OpenCV frame: the camera looks along +z)
    f.normal.push_back(v);
    f.albedoRel.push_back(u(rng));
  }
  return f;
}

struct Truth {
  double illuminance_lux = 60000;  // the sun facing the light
  double ambient_cdm2 = 2500;      // a uniform sky's luminance
  double albedo = 0.4;             // absolute albedo at ρ_rel = 1
  Vec3 light = Vec3(0.4, -0.5, -0.77).normalized();
};

// The fit the estimator does, with the direction known: levels = ρ_rel (s·max(n·l,0) + c·Y_00).
struct Fit {
  double s = 0, c = 0, residualRms = 0, rmsDirect = 0;
};
Fit fitShading(const SyntheticFace& f, const std::vector<double>& levels, const Vec3& l) {
  const auto n = static_cast<Eigen::Index>(levels.size());
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    A(i, 0) = f.albedoRel[k] * std::max(0.0, f.normal[k].dot(l));
    A(i, 1) = f.albedoRel[k] * 0.28209479177387814;
    b(i) = levels[k];
  }
  const Eigen::VectorXd x = A.colPivHouseholderQr().solve(b);
  Fit out{x(0), x(1), std::sqrt((A * x - b).squaredNorm() / static_cast<double>(n)),
          std::sqrt(A.col(0).squaredNorm() / static_cast<double>(n))};
  return out;
}

std::vector<double> photograph(const SyntheticFace& f, const Truth& t, const PixelEncoding& enc, const Exposure& e,
                               const SensorCalibration& c, double noise_codes, std::uint32_t seed, bool round) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, noise_codes);
  std::vector<double> levels;
  for (std::size_t i = 0; i < f.normal.size(); ++i) {
    const double rho = f.albedoRel[i] * t.albedo;
    const double irradiance = t.illuminance_lux * std::max(0.0, f.normal[i].dot(t.light)) + kPi * t.ambient_cdm2;
    auto px = codeFromLuminance(rho / kPi * irradiance, enc, e, c);
    EXPECT_TRUE(px.ok());
    EXPECT_FALSE(px->clipped);
    double code = px->code + (noise_codes > 0 ? g(rng) : 0.0);
    if (round) code = std::round(code);
    code = std::clamp(code, 0.0, enc.fullScale_codes() - 1);
    levels.push_back(*toFitLevels(code, enc));
  }
  return levels;
}

const Exposure kExposure{1.0 / 4000, 1.0, 1.0, 2.0};
const PixelEncoding kEnc{8, CameraResponse::srgb(), 0};

TEST(FaceLight, ExactWithTheTrueAlbedo) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  const auto face = makeFace(3000, 1);
  const Truth t;
  const auto levels = photograph(face, t, kEnc, kExposure, cal, 0, 0, false);
  const Fit fit = fitShading(face, levels, t.light);
  FaceShadingFit in;
  in.directIntensity = fit.s;
  in.ambient[0] = fit.c / kPi;
  auto abs = absoluteFaceLight(in, kExposure, cal, AlbedoPrior{0.4, 0.1});
  ASSERT_TRUE(abs.ok()) << abs.error().message;
  EXPECT_NEAR(abs->directIlluminance_lux.value / t.illuminance_lux, 1, 1e-9);
  EXPECT_NEAR(abs->ambientL00_cdm2.value, 2 * std::sqrt(kPi) * t.ambient_cdm2, 1e-6 * t.ambient_cdm2);
  EXPECT_NEAR(abs->ambientMeanIlluminance_lux.value, kPi * t.ambient_cdm2, 1e-6 * t.ambient_cdm2);
  // Only the albedo's spread: 25 %, 0.32 stop.
  EXPECT_NEAR(abs->directIlluminance_lux.sigma / abs->directIlluminance_lux.value, 0.25, 1e-12);
  EXPECT_NEAR(abs->directIlluminance_lux.sigma_stops(), std::log2(1.25), 1e-12);
  EXPECT_TRUE(abs->albedoDominates);
}

TEST(FaceLight, ScalesInverselyWithTheAlbedoError) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  const auto face = makeFace(2000, 2);
  Truth t;
  t.albedo = 0.3;  // a darker face than the prior's mean
  const auto levels = photograph(face, t, kEnc, kExposure, cal, 0, 0, false);
  const Fit fit = fitShading(face, levels, t.light);
  FaceShadingFit in;
  in.directIntensity = fit.s;
  in.ambient[0] = fit.c / kPi;
  auto abs = *absoluteFaceLight(in, kExposure, cal, AlbedoPrior{0.4, 0.1});
  EXPECT_NEAR(abs.directIlluminance_lux.value / t.illuminance_lux, 0.3 / 0.4, 1e-9);
  // The error, −0.42 stop, is inside 1.33 of the stated 1-σ (0.32 stop): the prior's spread says how far to trust it.
  const double errStops = std::abs(stopsBetween(abs.directIlluminance_lux.value, t.illuminance_lux));
  EXPECT_LT(errStops, 1.5 * abs.directIlluminance_lux.sigma_stops());
}

TEST(FaceLight, PixelNoiseIsSmallAgainstTheAlbedo) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  const auto face = makeFace(3000, 3);
  const Truth t;
  // 2 codes of noise, 8-bit rounding: the fit's own σ, checked against the spread over 40 noisy photographs.
  std::vector<double> errs;
  double statedRel = 0, noiseShare = 0;
  for (std::uint32_t k = 0; k < 40; ++k) {
    const auto levels = photograph(face, t, kEnc, kExposure, cal, 2.0, 100 + k, true);
    const Fit fit = fitShading(face, levels, t.light);
    FaceShadingFit in;
    in.directIntensity = fit.s;
    in.directIntensitySigma =
        *intensitySigmaFromResidual(fit.residualRms, static_cast<int>(levels.size()), fit.rmsDirect);
    in.ambient[0] = fit.c / kPi;
    auto abs = *absoluteFaceLight(in, kExposure, cal, AlbedoPrior{0.4, 0.1});
    errs.push_back(abs.directIlluminance_lux.value / t.illuminance_lux - 1);
    statedRel = abs.noiseRelSigma;
    noiseShare = abs.albedoRelSigma / abs.noiseRelSigma;
    EXPECT_TRUE(abs.albedoDominates) << abs.note;
  }
  double mean = 0, var = 0;
  for (double e : errs) mean += e / static_cast<double>(errs.size());
  for (double e : errs) var += (e - mean) * (e - mean) / static_cast<double>(errs.size() - 1);
  const double sd = std::sqrt(var);
  std::printf("face light: pixel noise 1-sigma stated %.3g %%, measured %.3g %% (bias %.3g %%); albedo/noise %.1fx\n",
              100 * statedRel, 100 * sd, 100 * mean, noiseShare);
  // The simple σ_res/(√n·rms) is within a factor 2 of the measured spread (the regressors are correlated).
  EXPECT_LT(sd, 2 * statedRel);
  EXPECT_GT(sd, 0.3 * statedRel);
  EXPECT_LT(std::abs(mean), 4 * statedRel + 0.005);  // the sRGB linearisation of rounded codes: a small bias
  EXPECT_GT(noiseShare, 5);
}

TEST(FaceLight, ColourOfTheDirectLightAndTheAmbient) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  // A 5500 K sun and a 12000 K sky on the prior's mean skin, seen by a camera white-balanced for 6504 K: the fit's
  // relative colours, un-balanced and divided by the skin, are the lights' own.
  const WhiteBalanceGains wb = *whiteBalanceGainsForCct(6504);
  const SkinColourPrior skin;
  const Vec3 sun = *daylightLinearSrgb(5500), sky = *daylightLinearSrgb(12000);
  FaceShadingFit in;
  in.directIntensity = 100;
  auto faceColour = [&](const Vec3& light) {
    Vec3 c = *applyWhiteBalance(light.cwiseProduct(skin.tint), wb);
    return Vec3(c / c.maxCoeff());
  };
  in.lightColour = faceColour(sun);
  in.ambientColour = faceColour(sky);
  in.colourKnown = true;
  auto abs = *absoluteFaceLight(in, kExposure, cal, AlbedoPrior{}, wb, skin);
  EXPECT_NEAR(abs.directCct.cct_K, 5500, 40);
  EXPECT_NEAR(abs.ambientCct.cct_K, 12000, 150);
  EXPECT_TRUE(abs.directCct.inRange);
  EXPECT_NEAR(linearSrgbToXyz(abs.directColourRgb).y(), 1, 1e-12);
  EXPECT_NEAR(linearSrgbToXyz(abs.ambientColourRgb).y(), 1, 1e-12);
  EXPECT_NEAR(abs.directMinusAmbient_mired, 1e6 / 5500 - 1e6 / 12000, 3);
  EXPECT_TRUE(abs.colourNote.empty()) << abs.colourNote;
  // The skin prior's spread: a skin redder by σ in ln(R/B) reads as the light redder: CCT lower by about the σ.
  EXPECT_GT(abs.directCctSigma_K, 200);
  EXPECT_LT(abs.directCctSigma_K, 1500);
  EXPECT_GT(abs.ambientCctSigma_K, abs.directCctSigma_K);  // the same mired shift is more kelvin at 12000 K
  SkinColourPrior redder = skin;
  redder.tint =
      skin.tint.cwiseProduct(Vec3(std::exp(skin.sigmaLogRedBlue / 2), 1, std::exp(-skin.sigmaLogRedBlue / 2)));
  in.lightColour = faceColour(sun.cwiseProduct(redder.tint).cwiseQuotient(skin.tint));
  in.ambientColour = faceColour(sky.cwiseProduct(redder.tint).cwiseQuotient(skin.tint));
  auto off = *absoluteFaceLight(in, kExposure, cal, AlbedoPrior{}, wb, skin);
  EXPECT_LT(off.directCct.cct_K, 5500 - 0.5 * abs.directCctSigma_K);
  EXPECT_GT(off.directCct.cct_K, 5500 - 2.0 * abs.directCctSigma_K);
  // ... while the sun-minus-sky difference in mired hardly moves (the same skin divides both).
  EXPECT_NEAR(off.directMinusAmbient_mired, abs.directMinusAmbient_mired, 8);
}

TEST(FaceLight, ColourFromTheFaceRefusesBadInput) {
  const SkinColourPrior skin;
  EXPECT_FALSE(lightColourFromFace(Vec3::Zero(), {}, skin).ok());  // black has no colour
  EXPECT_FALSE(lightColourFromFace(Vec3(1, -0.1, 1), {}, skin).ok());
  EXPECT_FALSE(lightColourFromFace(Vec3(1, std::nan(""), 1), {}, skin).ok());
  SkinColourPrior bad = skin;
  bad.tint.z() = 0;
  EXPECT_FALSE(lightColourFromFace(Vec3::Ones(), {}, bad).ok());
  bad = skin;
  bad.sigmaLogRedBlue = -1;
  EXPECT_FALSE(bad.validate().ok());
  EXPECT_FALSE(lightColourFromFace(Vec3::Ones(), WhiteBalanceGains{0, 1}, skin).ok());
  // A grey camera says so instead of a colour.
  const auto cal = *calibrationFromSaturationSpeed(100);
  FaceShadingFit in;
  in.directIntensity = 100;
  auto abs = *absoluteFaceLight(in, kExposure, cal);
  EXPECT_EQ(abs.directCct.cct_K, 0);
  EXPECT_FALSE(abs.colourNote.empty());
}

TEST(FaceLight, BadInputsAreRefused) {
  const auto cal = *calibrationFromSaturationSpeed(100);
  FaceShadingFit in;
  in.directIntensity = 100;
  EXPECT_FALSE(absoluteFaceLight(in, kExposure, cal, AlbedoPrior{0, 0}).ok());  // zero albedo: no light follows
  EXPECT_FALSE(absoluteFaceLight(in, kExposure, cal, AlbedoPrior{0.4, 0.5}).ok());
  EXPECT_FALSE(absoluteFaceLight(in, Exposure{0, 1, 1, 2}, cal).ok());
  in.directIntensity = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(absoluteFaceLight(in, kExposure, cal).ok());
  in.directIntensity = -1;
  EXPECT_FALSE(absoluteFaceLight(in, kExposure, cal).ok());
  in.directIntensity = 100;
  in.ambient[3] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(absoluteFaceLight(in, kExposure, cal).ok());
  EXPECT_FALSE(intensitySigmaFromResidual(1, 0).ok());
}

}  // namespace
}  // namespace facelight::photometry
