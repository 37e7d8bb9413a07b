// The frame chain built from the devkit's board file (not hand-copied mounts): the thesis §3.3 projection of a
// face light into the back camera, checked against the geometry the board file describes.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "facelight/board/board_config.hpp"
#include "facelight/geo/frames.hpp"

namespace facelight {
namespace {

board::BoardConfig devkit() {
  const std::string path = std::string(FACELIGHT_SOURCE_DIR) + "/board/devkit.toml";
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  Result<board::BoardConfig> b = board::parseBoardConfig(ss.str(), path);
  EXPECT_TRUE(b.ok()) << b.error().message;
  return b.ok() ? *b : board::BoardConfig{};
}

TEST(BoardFrames, LightBehindTheUserIsInFrontOfTheBackCamera) {
  const board::BoardConfig b = devkit();
  Result<geo::FrameChain> c =
      geo::FrameChain::create(b.front.T_device_camera, b.back.T_device_camera, geo::DeviceOrientation{});
  ASSERT_TRUE(c.ok()) << c.error().message;
  // A light straight ahead of the front camera (behind the user's head) lies straight *behind* the back camera;
  // a light up in the front image (−y) is up in the back image too; image left/right swap (x → −x).
  EXPECT_LT((c->R_back_front() * Vec3(0, 0, 1) - Vec3(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((c->R_back_front() * Vec3(0, -1, 0) - Vec3(0, -1, 0)).norm(), 1e-12);
  EXPECT_LT((c->R_back_front() * Vec3(1, 0, 0) - Vec3(-1, 0, 0)).norm(), 1e-12);
}

TEST(BoardFrames, ImuAxisMapTurnsChipGravityIntoDeviceUp) {
  // Held upright, the accelerometer reads +g along device +y (sensors.hpp): with the devkit's chip rotated 90°
  // (device y = +chip x) the raw reading is along chip +x; the board's map must bring it back.
  const board::BoardConfig b = devkit();
  const Vec3 rawChip(9.81, 0, 0);
  EXPECT_LT((b.imu.R_device_chip() * rawChip - Vec3(0, 9.81, 0)).norm(), 1e-12);
}

}  // namespace
}  // namespace facelight
