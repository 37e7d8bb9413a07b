#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "facelight/light/shading_estimator.hpp"
#include "facelight/light/thesis_estimator.hpp"
#include "synthetic_face.hpp"

namespace facelight::light {
namespace {

using testing::grayView;
using testing::render;
using testing::sphereFace;

class ShadingOnSyntheticFace : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(ShadingOnSyntheticFace, RecoversTheLight) {
  const FaceModel m = sphereFace();
  const auto [az, el] = GetParam();
  const Vec3 l = cameraFromAzimuthElevation(degToRad(az), degToRad(el));
  // Both local searches (Levenberg–Marquardt and the pattern search), each with the renderer's terminator offset:
  // Lambert (τ = 0) and the default shading profile (τ = 0.1).
  for (const double tau : {0.0, 0.1}) {
    const auto img = render(m, l, 200, 20, Mat3::Identity(), tau);
    for (const bool lm : {true, false}) {
      ShadingSettings settings;
      settings.horizonBins = 32;  // the renderer's: the test checks the search, not the horizon map's binning
      settings.levenbergMarquardt = lm;
      settings.terminatorOffset = tau;
      ShadingEstimator est(m, settings);
      const auto e = est.estimate(grayView(img, m.width, m.height), alignedCropObservation());
      ASSERT_TRUE(e.valid) << e.failure;
      ASSERT_FALSE(e.lights.empty());
      EXPECT_LT(radToDeg(angleBetween(e.lights[0].direction, l)), 1.5)
          << "az " << az << " el " << el << " lm " << lm << " tau " << tau;
      EXPECT_FALSE(e.overcast);
      EXPECT_GT(e.lights[0].confidence, 0.1);
    }
  }
}

TEST(Prepare, GammaTableAndSampleStride) {
  const FaceModel m = sphereFace();
  std::vector<std::uint8_t> img(static_cast<std::size_t>(m.width) * m.height);
  for (std::size_t i = 0; i < img.size(); ++i) img[i] = static_cast<std::uint8_t>(i % 256);
  PrepareSettings s;
  s.inputGamma = 2.2;
  s.sampleStride = 3;
  const auto out = prepareFaceSamples(grayView(img, m.width, m.height), alignedCropObservation(), m, s);
  ASSERT_TRUE(out) << out.error().message;
  for (int y = 0; y < m.height; ++y) {
    for (int x = 0; x < m.width; ++x) {
      const float v = out->gray[m.index(x, y)];
      if (x % 3 != 0 || y % 3 != 0) {
        EXPECT_TRUE(std::isnan(v)) << x << "," << y;  // not on the sample grid: left out
        continue;
      }
      const double raw = img[m.index(x, y)];
      EXPECT_NEAR(v, 255.0 * std::pow(raw / 255.0, 2.2), 1e-3) << x << "," << y;
    }
  }
}

TEST(Prepare, TurnedHeadIsReadWhereItsSurfaceIs) {
  // A frame whose value is its column: each sample says which column it was read from.
  const FaceModel m = sphereFace();
  const int W = 256, H = 160;
  std::vector<std::uint8_t> img(static_cast<std::size_t>(W) * H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) img[static_cast<std::size_t>(y) * W + x] = static_cast<std::uint8_t>(x);
  const ImageView frame{img.data(), W, H, static_cast<std::size_t>(W), PixelFormat::Gray8};
  FaceObservation face = alignedCropObservation();
  face.offset = Vec2(80, 30);
  // A pure roll reads the same pixels either way (face.hpp: the two mappings coincide).
  face.roll = 0.2;
  face.R_cam_head = Quat(Eigen::AngleAxisd(0.2, Vec3::UnitZ()));
  const auto flat = prepareFaceSamples(frame, face, m, {});
  face.poseFromLandmarks = true;
  face.viewOffset = face.offset;
  const auto rolled = prepareFaceSamples(frame, face, m, {});
  ASSERT_TRUE(flat && rolled);
  for (std::size_t i = 0; i < flat->gray.size(); ++i)
    if (std::isfinite(flat->gray[i])) {
      EXPECT_FLOAT_EQ(flat->gray[i], rolled->gray[i]) << i;
    }
  // A yaw: each model point is read at x = (R·(x, y, depth))_x + offset — the nose (depth −10 more) moves further.
  const Mat3 R = Eigen::AngleAxisd(degToRad(30), Vec3::UnitY()).toRotationMatrix();
  face.R_cam_head = Quat(R);
  face.roll = 0;
  const auto turned = prepareFaceSamples(frame, face, m, {});
  ASSERT_TRUE(turned) << turned.error().message;
  int checked = 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const auto i = m.index(x, y);
      if (!m.valid[i]) continue;
      const double expect = std::floor((R * Vec3(x, y, m.depth[i])).x() + face.viewOffset.x() + 0.5);
      EXPECT_FLOAT_EQ(turned->gray[i], static_cast<float>(expect)) << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, 1000);
  // Read roll-only, the turned face is the plain similarity again.
  FaceObservation plain = alignedCropObservation();
  plain.offset = face.offset;
  const auto a = prepareFaceSamples(frame, rollOnly(face), m, {}), b = prepareFaceSamples(frame, plain, m, {});
  ASSERT_TRUE(a && b);
  EXPECT_EQ(std::memcmp(a->gray.data(), b->gray.data(), a->gray.size() * sizeof(float)), 0);
  face.R_cam_head = Quat(std::nan(""), 0, 0, 0);
  EXPECT_FALSE(prepareFaceSamples(frame, face, m, {}));
}

// Frontal, oblique, grazing, from below, and behind the face plane (azimuth 110°).
INSTANTIATE_TEST_SUITE_P(Directions, ShadingOnSyntheticFace,
                         ::testing::Values(std::pair{0.0, 0.0}, std::pair{25.0, 10.0}, std::pair{-50.0, 30.0},
                                           std::pair{80.0, -20.0}, std::pair{-110.0, 15.0}, std::pair{0.0, 70.0}));

TEST(Shading, HeadRotationIsApplied) {
  const FaceModel m = sphereFace();
  const Mat3 R = Eigen::AngleAxisd(degToRad(30), Vec3::UnitY()).toRotationMatrix();  // head turned (yaw)
  const Vec3 l = cameraFromAzimuthElevation(degToRad(20), degToRad(15));
  const auto img = render(m, l, 200, 20, R);
  FaceObservation face = alignedCropObservation();
  face.R_cam_head = Quat(R);
  ShadingEstimator est(m, {});
  const auto e = est.estimate(grayView(img, m.width, m.height), face);
  ASSERT_TRUE(e.valid) << e.failure;
  EXPECT_LT(radToDeg(angleBetween(e.lights[0].direction, l)), 1.5);
  // Ignoring the rotation is wrong by about the rotation.
  const auto wrong = est.estimate(grayView(img, m.width, m.height), alignedCropObservation());
  EXPECT_GT(radToDeg(angleBetween(wrong.lights[0].direction, l)), 15);
}

TEST(Shading, TheSpreadCarriesTheModelsErrorAndTheConfidenceTheFits) {
  // The same frame read with the model's error at 0 (the fit's noise σ alone), 6° (the default) and a bad value:
  // the direction and the confidence do not move; the spread is the fit's σ and the model's in quadrature.
  const FaceModel m = sphereFace();
  const Vec3 l = cameraFromAzimuthElevation(degToRad(25), degToRad(10));
  const auto img = render(m, l, 200, 20);
  auto read = [&](double modelSpread_deg) {
    ShadingSettings s;
    s.modelSpread_deg = modelSpread_deg;
    ShadingEstimator est(m, s);
    const auto e = est.estimate(grayView(img, m.width, m.height), alignedCropObservation());
    EXPECT_TRUE(e.valid && !e.lights.empty()) << e.failure;
    return e.valid && !e.lights.empty() ? e.lights[0] : DirectionalLight{};
  };
  const DirectionalLight fit = read(0), dflt = read(ShadingSettings{}.modelSpread_deg), nan = read(std::nan(""));
  EXPECT_EQ(ShadingSettings{}.modelSpread_deg, 6.0);
  EXPECT_GT(fit.spread, 0);
  EXPECT_LT(radToDeg(fit.spread), 2.0);  // a rendered face: little noise, the fit alone is sure
  EXPECT_NEAR(dflt.spread, std::hypot(fit.spread, degToRad(6.0)), 1e-12);
  EXPECT_DOUBLE_EQ(dflt.confidence, fit.confidence);
  EXPECT_EQ(dflt.direction, fit.direction);
  EXPECT_DOUBLE_EQ(nan.spread, fit.spread);                               // a non-finite model error is taken as none
  EXPECT_NEAR(read(500).spread, std::hypot(fit.spread, kPi / 2), 1e-12);  // clamped to 90°
}

TEST(Shading, TheLateralReliefScalesEachNormalsSlopeFromEarToEar) {
  // normalise(k·n_x, n_y, n_z): the slope n_x/n_z scaled by k, n_y/n_z kept, unit length; k = 1 is the identity;
  // a normal facing the camera or pointing along x stays; a zero normal stays zero (never NaN).
  for (const Vec3& n0 : {Vec3(0.6, 0, -0.8), Vec3(-0.3, 0.4, -0.866), Vec3(0.1, -0.7, -0.2)}) {
    const Vec3 n = n0.normalized();
    EXPECT_LT((lateralRelief(n, 1.0) - n).norm(), 1e-15);
    const Vec3 m = lateralRelief(n, 0.8);
    EXPECT_NEAR(m.norm(), 1.0, 1e-15);
    EXPECT_NEAR(m.x() / m.z(), 0.8 * n.x() / n.z(), 1e-12);
    EXPECT_NEAR(m.y() / m.z(), n.y() / n.z(), 1e-12);
  }
  EXPECT_EQ(lateralRelief(Vec3(0, 0, -1), 0.7), Vec3(0, 0, -1));
  EXPECT_EQ(lateralRelief(Vec3(1, 0, 0), 0.7), Vec3(1, 0, 0));
  EXPECT_EQ(lateralRelief(Vec3::Zero(), 0.7), Vec3::Zero());
  EXPECT_EQ(ShadingSettings{}.lateralRelief, 0.95);
  // Out of range or not finite: clamped to [0.5, 1.5], NaN taken as 1.
  const FaceModel m = sphereFace();
  auto clamped = [&](double k) {
    ShadingSettings s;
    s.lateralRelief = k;
    return ShadingEstimator(m, s).settings().lateralRelief;
  };
  EXPECT_EQ(clamped(0), 0.5);
  EXPECT_EQ(clamped(9), 1.5);
  EXPECT_EQ(clamped(std::nan("")), 1.0);
}

TEST(Shading, AFaceFlatterThanTheModelIsReadWithTheRelief) {
  // A face flatter from ear to ear than the model (its normals the model's through lateralRelief 0.8): read with
  // k = 0.8 the light comes back; read with k = 1 the model's steeper cheeks explain the face's side shading with a
  // light nearer the camera — the distortion ShadingSettings::lateralRelief undoes on real faces.
  const FaceModel m = sphereFace();
  FaceModel flat = m;
  for (auto& n : flat.normal) n = lateralRelief(n.cast<double>(), 0.8).cast<float>();
  const Vec3 l = cameraFromAzimuthElevation(degToRad(40), degToRad(15));
  const auto img = render(flat, l, 200, 20, Mat3::Identity(), 0.1);
  auto read = [&](double k) {
    ShadingSettings s;
    s.horizonBins = 32;  // the renderer's
    s.lateralRelief = k;
    ShadingEstimator est(m, s);
    const auto e = est.estimate(grayView(img, m.width, m.height), alignedCropObservation());
    EXPECT_TRUE(e.valid && !e.lights.empty()) << e.failure;
    return e.valid && !e.lights.empty() ? e.lights[0].direction : Vec3(0, 0, -1);
  };
  const Vec3 withRelief = read(0.8), without = read(1.0);
  EXPECT_LT(radToDeg(angleBetween(withRelief, l)), 1.0);
  EXPECT_GT(radToDeg(angleBetween(without, l)), 3.0);
  EXPECT_LT(std::abs(without.x()), std::abs(l.x()));  // pulled towards the camera's axis
}

TEST(Shading, OvercastBlackAndSaturatedFrames) {
  const FaceModel m = sphereFace();
  ShadingEstimator est(m, {});
  const auto flat = render(m, Vec3(0, 0, -1), 0, 120);  // ambient only
  const auto e = est.estimate(grayView(flat, m.width, m.height), alignedCropObservation());
  EXPECT_TRUE(!e.valid || e.overcast);
  std::vector<std::uint8_t> black(static_cast<std::size_t>(m.width) * m.height, 0);
  const auto b = est.estimate(grayView(black, m.width, m.height), alignedCropObservation());
  EXPECT_FALSE(b.valid);
  EXPECT_NE(b.failure.find("black"), std::string::npos);
  std::vector<std::uint8_t> white(black.size(), 255);
  const auto w = est.estimate(grayView(white, m.width, m.height), alignedCropObservation());
  EXPECT_FALSE(w.valid);
  EXPECT_NE(w.failure.find("saturated"), std::string::npos);
  ImageView badStride = grayView(black, m.width, m.height);
  badStride.stride = 3;
  EXPECT_FALSE(est.estimate(badStride, alignedCropObservation()).valid);
}

TEST(Shading, ColourOfTheLight) {
  const FaceModel m = sphereFace();
  const Vec3 l = cameraFromAzimuthElevation(degToRad(30), degToRad(20));
  // Red and green: the light at 200, the ambient at 10; blue: the light at 100, the ambient at 40 (a warm sun under
  // a blue sky), rendered with the fit's own terminator offset so that no direct light leaks into the ambient.
  // Linear frames: the fit reads each channel as it is.
  ShadingSettings s;
  s.prepare.inputGamma = 1;
  s.horizonBins = 32;  // the renderer's
  const double tau = s.terminatorOffset;
  const auto g = render(m, l, 200, 10, Mat3::Identity(), tau);
  const auto b = render(m, l, 100, 40, Mat3::Identity(), tau);
  std::vector<std::uint8_t> rgb(g.size() * 3);
  for (std::size_t i = 0; i < g.size(); ++i) rgb[3 * i] = g[i], rgb[3 * i + 1] = g[i], rgb[3 * i + 2] = b[i];
  ShadingEstimator est(m, s);
  const ImageView v{rgb.data(), m.width, m.height, static_cast<std::size_t>(m.width) * 3, PixelFormat::Rgb8};
  const auto e = est.estimate(v, alignedCropObservation());
  ASSERT_TRUE(e.valid) << e.failure;
  ASSERT_TRUE(e.colourKnown);
  EXPECT_NEAR(e.lightColour.z() / e.lightColour.x(), 0.5, 0.05);  // blue at half of red
  EXPECT_NEAR(e.lightColour.y() / e.lightColour.x(), 1.0, 0.03);
  EXPECT_NEAR(e.ambientColour.z() / e.ambientColour.x(), 4.0, 0.6);  // the ambient's blue at 4x its red
  EXPECT_NEAR(e.ambientColour.y() / e.ambientColour.x(), 1.0, 0.1);
  // The grey fit reads the luminance of the linear channels: its light is 0.2126·200 + 0.7152·200 + 0.0722·100.
  const auto lum = render(m, l, 0.9278 * 200 + 0.0722 * 100, 0.9278 * 10 + 0.0722 * 40, Mat3::Identity(), tau);
  const auto eg = est.estimate(grayView(lum, m.width, m.height), alignedCropObservation());
  ASSERT_TRUE(eg.valid && !eg.lights.empty() && !e.lights.empty());
  EXPECT_NEAR(e.lights[0].intensity / eg.lights[0].intensity, 1.0, 0.02);
  EXPECT_FALSE(eg.colourKnown);  // a gray frame has no colour
}

TEST(Thesis, ReflectingTheViewRayIsBiased) {
  // The thesis's weakness, measured: at the diffuse peak n ≈ l, so the reflected view ray sits at about twice the
  // light's angle from the camera axis; the shading fit does not have this bias.
  const FaceModel m = sphereFace(84, 96, false);
  const Vec3 l = cameraFromAzimuthElevation(degToRad(25), 0);
  const auto img = render(m, l, 200, 10);
  ThesisEstimator thesis(m, {});
  const auto t = thesis.estimate(grayView(img, m.width, m.height), alignedCropObservation());
  ASSERT_TRUE(t.valid) << t.failure;
  const double offAxis = radToDeg(angleBetween(t.lights[0].direction, Vec3(0, 0, -1)));
  EXPECT_GT(offAxis, 35);  // ~2 × 25°, less the thresholding's pull towards the centre
  ShadingEstimator shading(m, {});
  const auto s = shading.estimate(grayView(img, m.width, m.height), alignedCropObservation());
  EXPECT_LT(radToDeg(angleBetween(s.lights[0].direction, l)), 1.5);
}

TEST(Thesis, BlackFrameIsAnError) {
  const FaceModel m = sphereFace();
  std::vector<std::uint8_t> black(static_cast<std::size_t>(m.width) * m.height, 0);
  ThesisEstimator thesis(m, {});
  EXPECT_FALSE(thesis.estimate(grayView(black, m.width, m.height), alignedCropObservation()).valid);
}

TEST(Fibonacci, EvenOnTheSphere) {
  const auto pts = fibonacciSphere(500);
  Vec3 mean = Vec3::Zero();
  for (const auto& p : pts) {
    EXPECT_NEAR(p.norm(), 1.0, 1e-12);
    mean += p;
  }
  EXPECT_LT((mean / 500).norm(), 1e-3);
}

}  // namespace
}  // namespace facelight::light
