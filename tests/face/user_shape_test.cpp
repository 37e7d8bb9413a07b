#include "facelight/face/user_shape.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "facelight/face/pose.hpp"

namespace facelight::face {
namespace {

std::vector<Vec2> shapeInCrop() {
  std::vector<Vec2> p;
  for (int k = 0; k < 68; ++k) p.emplace_back(84 + 50 * std::cos(0.37 * k), 96 + 60 * std::sin(0.53 * k));
  return p;
}

// The crop-frame shape seen in a frame through the similarity (scale, roll, offset), with landmark noise.
FaceObservation frameOf(const std::vector<Vec2>& crop, double scale, double roll, const Vec2& offset, double noise,
                        std::mt19937& rng) {
  FaceObservation f;
  f.scale = scale;
  f.roll = roll;
  f.offset = offset;
  f.R_cam_head = Quat(Eigen::AngleAxisd(roll, Vec3::UnitZ()));
  std::normal_distribution<double> n(0, noise);
  const double c = std::cos(roll), s = std::sin(roll);
  for (const Vec2& p : crop)
    f.landmarks.push_back(scale * Vec2(c * p.x() - s * p.y(), s * p.x() + c * p.y()) + offset + Vec2(n(rng), n(rng)));
  return f;
}

TEST(UserShape, RecoversTheShapeInTheCropFrameFromMovingFrames) {
  const auto truth = shapeInCrop();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  UserShape us({30, 10, 15});
  for (int i = 0; i < 9; ++i)
    ASSERT_TRUE(
        us.add(frameOf(truth, 1.5 + 0.3 * u(rng), 0.2 * u(rng), Vec2(200, 100) + 40 * Vec2(u(rng), u(rng)), 0.5, rng)));
  EXPECT_FALSE(us.shape()) << "9 frames: not ready before minFrames";
  ASSERT_TRUE(us.add(frameOf(truth, 2.0, -0.1, Vec2(150, 90), 0.5, rng)));
  const auto s = us.shape();
  ASSERT_TRUE(s);
  ASSERT_EQ(s->size(), 68u);
  for (std::size_t k = 0; k < 68; ++k) EXPECT_LT(((*s)[k] - truth[k]).norm(), 0.6) << k;
}

TEST(UserShape, AFewWildFramesDoNotMoveTheMedian) {
  const auto truth = shapeInCrop();
  std::mt19937 rng(2);
  UserShape us({30, 10, 15});
  for (int i = 0; i < 8; ++i) ASSERT_TRUE(us.add(frameOf(truth, 1.0, 0, Vec2::Zero(), 0.0, rng)));
  auto wild = truth;
  for (int k = 0; k < 17; ++k) wild[static_cast<std::size_t>(k)] += Vec2(25, -30);  // a jaw on the shadow edge
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(us.add(frameOf(wild, 1.0, 0, Vec2::Zero(), 0.0, rng)));
  const auto s = us.shape();
  ASSERT_TRUE(s);
  for (std::size_t k = 0; k < 68; ++k) EXPECT_LT(((*s)[k] - truth[k]).norm(), 1e-9) << k;
}

TEST(UserShape, KeepsOnlyTheNewestWindow) {
  const auto a = shapeInCrop();
  auto b = a;
  for (Vec2& p : b) p += Vec2(3, 0);
  std::mt19937 rng(3);
  UserShape us({5, 3, 15});
  for (int i = 0; i < 5; ++i) us.add(frameOf(a, 1, 0, Vec2::Zero(), 0, rng));
  for (int i = 0; i < 5; ++i) us.add(frameOf(b, 1, 0, Vec2::Zero(), 0, rng));
  EXPECT_EQ(us.frames(), 5);
  EXPECT_LT(((*us.shape())[0] - b[0]).norm(), 1e-9);
  us.reset();
  EXPECT_EQ(us.frames(), 0);
  EXPECT_FALSE(us.shape());
}

TEST(UserShape, EvenCountTakesTheMeanOfTheMiddleTwo) {
  std::mt19937 rng(4);
  UserShape us({30, 2, 15});
  auto a = shapeInCrop(), b = a;
  for (Vec2& p : b) p += Vec2(2, -4);
  us.add(frameOf(a, 1, 0, Vec2::Zero(), 0, rng));
  us.add(frameOf(b, 1, 0, Vec2::Zero(), 0, rng));
  EXPECT_LT(((*us.shape())[5] - (a[5] + Vec2(1, -2))).norm(), 1e-9);
}

TEST(UserShape, RefusesFramesThatAreNotAShape) {
  const auto truth = shapeInCrop();
  std::mt19937 rng(5);
  UserShape us;
  FaceObservation turned = frameOf(truth, 1, 0, Vec2::Zero(), 0, rng);
  turned.R_cam_head = rotationFromYawPitchRoll(degToRad(30), 0, 0);
  EXPECT_FALSE(us.add(turned));
  turned.R_cam_head = rotationFromYawPitchRoll(0, degToRad(-20), 0);
  EXPECT_FALSE(us.add(turned));
  FaceObservation few = frameOf(truth, 1, 0, Vec2::Zero(), 0, rng);
  few.landmarks.resize(5);  // the Haar path's eye centres are no shape
  EXPECT_FALSE(us.add(few));
  FaceObservation nan = frameOf(truth, 1, 0, Vec2::Zero(), 0, rng);
  nan.landmarks[3].x() = std::nan("");
  EXPECT_FALSE(us.add(nan));
  FaceObservation zero = frameOf(truth, 1, 0, Vec2::Zero(), 0, rng);
  zero.scale = 0;
  EXPECT_FALSE(us.add(zero));
  EXPECT_EQ(us.frames(), 0);
  // A slightly turned head is kept.
  FaceObservation slight = frameOf(truth, 1, 0, Vec2::Zero(), 0, rng);
  slight.R_cam_head = rotationFromYawPitchRoll(degToRad(5), degToRad(-8), 0);
  EXPECT_TRUE(us.add(slight));
}

}  // namespace
}  // namespace facelight::face
