#include "facelight/motion/calibration.hpp"

#include <gtest/gtest.h>

#include <random>

namespace facelight::motion {
namespace {

std::vector<Vec3> spherePoints(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i) p.push_back(Vec3(g(rng), g(rng), g(rng)).normalized());
  return p;
}

TEST(CalibrationTest, SphereFitRecoversHardIron) {
  // Fusion's test case (numerics.md §6.1): 100 unit-sphere samples, offset (0.1, 0.2, 0.3), 1 % noise.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<Vec3> pts;
  for (const Vec3& u : spherePoints(100, 3))
    pts.push_back(u + Vec3(0.1, 0.2, 0.3) + Vec3(noise(rng), noise(rng), noise(rng)));
  auto f = fitSphere(pts);
  ASSERT_TRUE(f.ok());
  EXPECT_LT((f->centre - Vec3(0.1, 0.2, 0.3)).norm(), 0.01);
  EXPECT_NEAR(f->radius, 1.0, 0.01);
  // Noise-free: exact.
  std::vector<Vec3> exact;
  for (const Vec3& u : spherePoints(20, 4)) exact.push_back(45.0 * u + Vec3(-12, 30, 7));
  auto e = fitSphere(exact);
  ASSERT_TRUE(e.ok());
  EXPECT_LT((e->centre - Vec3(-12, 30, 7)).norm(), 1e-9);
  EXPECT_NEAR(e->radius, 45.0, 1e-9);
}

TEST(CalibrationTest, EllipsoidFitInvertsSoftAndHardIron) {
  Mat3 soft;
  soft << 1.10, 0.05, -0.02, 0.05, 0.92, 0.03, -0.02, 0.03, 1.03;  // symmetric distortion
  const Vec3 hard(25, -14, 40);
  std::vector<Vec3> pts;
  for (const Vec3& u : spherePoints(300, 9)) pts.push_back(soft * (48.0 * u) + hard);
  auto f = fitEllipsoid(pts, 48.0);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_LT((f->centre - hard).norm(), 1e-8);
  EXPECT_LT((f->correction - soft.inverse()).norm(), 1e-9);  // symmetric root: the inverse of a symmetric S
  EXPECT_LT(f->rmsResidual, 1e-9);
}

TEST(CalibrationTest, EllipsoidFitRefusesDegenerateSamples) {
  std::vector<Vec3> flat;  // rotated only about z: a circle, not an ellipsoid
  for (int i = 0; i < 100; ++i) flat.push_back(Vec3(std::cos(i * 0.1), std::sin(i * 0.1), 0.5));
  auto f = fitEllipsoid(flat);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().message.find("orientations"), std::string::npos);
  EXPECT_FALSE(fitSphere(std::vector<Vec3>(10, Vec3(1, 2, 3))).ok());
  EXPECT_FALSE(fitEllipsoid(std::vector<Vec3>(3, Vec3(1, 2, 3))).ok());
}

TEST(CalibrationTest, GyroBiasAtRestAndMovement) {
  GyroBiasCalibrator c;
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, degToRad(0.05));
  const Vec3 bias(0.01, -0.02, 0.005);
  for (int i = 0; i < 1000; ++i) c.add(bias + Vec3(n(rng), n(rng), n(rng)));
  auto b = c.result();
  ASSERT_TRUE(b.ok());
  EXPECT_LT((*b - bias).norm(), 3 * degToRad(0.05) / std::sqrt(1000.0) * 2);
  GyroBiasCalibrator moving;
  for (int i = 0; i < 1000; ++i) moving.add(Vec3(0, 0, 0.2 * std::sin(i * 0.05)));
  auto m = moving.result();
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("moved"), std::string::npos);
  EXPECT_FALSE(GyroBiasCalibrator{}.result().ok());
}

TEST(CalibrationTest, FileRoundTripAndErrorsNameTheKey) {
  UnitCalibration c;
  c.unitId = "FL-0042";
  c.gyroBias_radps = Vec3(0.001, -0.002, 0.0031);
  c.accelOffset_mps2 = Vec3(0.05, -0.02, 0.1);
  c.accelCorrection << 1.01, 0.001, 0, 0.001, 0.99, 0.002, 0, 0.002, 1.0;
  c.magHardIron_uT = Vec3(25, -14, 40);
  c.magSoftIron << 0.9, 0.01, 0, 0.01, 1.1, 0, 0, 0, 1.0;
  c.fieldStrength_uT = 48.2;
  const std::string text = serializeCalibration(c);
  auto back = parseCalibration(text, "unit.json");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->unitId, c.unitId);
  EXPECT_EQ(back->gyroBias_radps, c.gyroBias_radps);  // JSON doubles round-trip exactly
  EXPECT_EQ(back->magSoftIron, c.magSoftIron);
  EXPECT_EQ(back->fieldStrength_uT, c.fieldStrength_uT);

  auto missing = parseCalibration(R"({"format":"facelight-imu-calibration","version":1,"unit_id":"x"})", "u.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("u.json: key \"gyro_bias_radps\": missing"), std::string::npos);
  std::string broken = text;
  broken.replace(broken.find("48.2"), 4, "\"x\"");
  auto wrongType = parseCalibration(broken, "u.json");
  ASSERT_FALSE(wrongType.ok());
  EXPECT_NE(wrongType.error().message.find("field_strength_uT"), std::string::npos);
  EXPECT_FALSE(parseCalibration("{not json", "u.json").ok());
  EXPECT_FALSE(parseCalibration(R"({"format":"other","version":1})", "u.json").ok());
}

TEST(CalibrationTest, ApplyCalibrationUndoesTheModel) {
  UnitCalibration c;
  c.gyroBias_radps = Vec3(0.01, 0.02, 0.03);
  c.magHardIron_uT = Vec3(10, 20, 30);
  c.magSoftIron = 2.0 * Mat3::Identity();
  ImuSample s;
  s.hasGyro = s.hasMag = true;
  s.gyro_radps = Vec3(0.11, 0.02, 0.03);
  s.mag_uT = Vec3(11, 20, 30);
  const ImuSample out = applyCalibration(s, c);
  EXPECT_LT((out.gyro_radps - Vec3(0.1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((out.mag_uT - Vec3(2, 0, 0)).norm(), 1e-12);
}

}  // namespace
}  // namespace facelight::motion
