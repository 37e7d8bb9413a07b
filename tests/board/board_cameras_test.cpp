// The board files for hardware one can buy (rpi5-dual-csi, uvc-dual, the corrected devkit) and the schema's camera
// driver keys: libcamera's `camera`, `[cameras.*.controls]`, `[imu] chip = "none"`, `[display] gpu`.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "facelight/board/board_config.hpp"

namespace facelight::board {
namespace {

const std::string kBoardDir = std::string(FACELIGHT_SOURCE_DIR) + "/board";

std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

BoardConfig load(const std::string& name) {
  const std::string path = kBoardDir + "/" + name + ".toml";
  Result<BoardConfig> b = parseBoardConfig(readText(path), path);
  EXPECT_TRUE(b.ok()) << b.error().message;
  return b.ok() ? *b : BoardConfig{};
}

/// A minimal valid board with the front camera's table replaced by `front` and the IMU's by `imu`.
std::string boardWith(const std::string& front, const std::string& imu = "chip = \"none\"",
                      const std::string& display = "", const std::string& controls = "") {
  return "schema = 1\nname = \"t\"\n[cameras.front]\n" + front +
         "\nformat = \"NV12\"\nwidth = 640\nheight = 480\nfps = 30\ncalibration = \"c.yaml\"\n"
         "[cameras.front.mount]\nrotation_wxyz = [1.0, 0.0, 0.0, 0.0]\ntranslation_m = [0.0, 0.0, 0.0]\n" +
         (controls.empty() ? std::string() : "[cameras.front.controls]\n" + controls + "\n") +
         "[cameras.back]\ndriver = \"v4l2\"\nnode = \"/dev/video2\"\nformat = \"MJPG\"\nwidth = 640\nheight = 480\n"
         "fps = 30\ncalibration = \"c.yaml\"\n"
         "[cameras.back.mount]\nrotation_wxyz = [1.0, 0.0, 0.0, 0.0]\ntranslation_m = [0.0, 0.0, 0.0]\n"
         "[imu]\n" +
         imu +
         "\n[gpio]\nchip = \"gpiochip0\"\n[gpio.buttons]\ncalibrate = { line = \"A\" }\nsnapshot = { line = \"B\" }\n"
         "record = { line = \"C\" }\n[gpio.leds]\nstatus = { line = \"D\" }\n"
         "[display]\nconnector = \"HDMI-A-1\"\nwidth = 640\nheight = 480\nrefresh_hz = 60\n" +
         display;
}

Result<BoardConfig> parse(const std::string& text) { return parseBoardConfig(text, "t.toml"); }

void expectError(const std::string& text, const std::string& key, const std::string& what) {
  auto b = parse(text);
  ASSERT_FALSE(b.ok()) << text;
  EXPECT_NE(b.error().message.find("key '" + key + "'"), std::string::npos) << b.error().message;
  EXPECT_NE(b.error().message.find(what), std::string::npos) << b.error().message;
}

}  // namespace

TEST(BoardFiles, TheThreeBoardsAreShippedAndEveryOneParses) {
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(kBoardDir))
    if (e.path().extension() == ".toml") {
      const std::string path = e.path().string();
      auto b = parseBoardConfig(readText(path), path);
      EXPECT_TRUE(b.ok()) << b.error().message;
      names.insert(e.path().stem().string());
    }
  for (const char* n : {"devkit", "rpi5-dual-csi", "uvc-dual"}) EXPECT_TRUE(names.count(n)) << n;
}

TEST(BoardFiles, RaspberryPi5DualCsi) {
  const BoardConfig b = load("rpi5-dual-csi");
  for (const CameraConfig* c : {&b.front, &b.back}) {
    EXPECT_EQ(c->driver, "libcamera");
    EXPECT_EQ(c->fourcc, "NV12");
    EXPECT_TRUE(c->node.empty());
    EXPECT_TRUE(c->controls.autoExposure);
    EXPECT_TRUE(c->controls.autoWhiteBalance);
  }
  EXPECT_EQ(b.front.camera, "i2c@80000");  // CAM/DISP 1
  EXPECT_EQ(b.back.camera, "i2c@88000");   // CAM/DISP 0
  EXPECT_EQ(b.front.device(), "libcamera camera i2c@80000");
  EXPECT_EQ(b.imu.chip, "icm20948");
  EXPECT_EQ(b.imu.bus, "/dev/i2c-1");
  EXPECT_EQ(b.gpio.chip, "gpiochip4");
  EXPECT_EQ(b.gpio.buttons.at("calibrate").line, "GPIO17");
  EXPECT_EQ(b.display.connector, "DSI-1");
  EXPECT_TRUE(b.display.gpu);
  // The breakout is square to the case: chip axes are the device's; the AK09916's y and z are flipped.
  EXPECT_LT((b.imu.R_device_chip() - Mat3::Identity()).norm(), 1e-12);
  EXPECT_LT((b.imu.magnetometer->axes.matrix() - Vec3(1, -1, -1).asDiagonal().toDenseMatrix()).norm(), 1e-12);
}

TEST(BoardFiles, UvcDualHasWebcamsByIdAndNoImu) {
  const BoardConfig b = load("uvc-dual");
  for (const CameraConfig* c : {&b.front, &b.back}) {
    EXPECT_EQ(c->driver, "v4l2");
    EXPECT_EQ(c->fourcc, "MJPG");
    EXPECT_EQ(c->node.rfind("/dev/v4l/by-id/", 0), 0U) << c->node;
  }
  EXPECT_NE(b.front.node, b.back.node);
  EXPECT_FALSE(b.imu.present());
  EXPECT_EQ(b.display.connector, "HDMI-A-1");
}

TEST(BoardParser, LibcameraTakesACameraAndV4l2ANode) {
  auto b = parse(boardWith("driver = \"libcamera\"\ncamera = \"imx708\""));
  ASSERT_TRUE(b.ok()) << b.error().message;
  EXPECT_EQ(b->front.camera, "imx708");
  expectError(boardWith("driver = \"libcamera\"\nnode = \"/dev/video0\""), "cameras.front.node",
              "driver libcamera takes camera");
  expectError(boardWith("driver = \"libcamera\""), "cameras.front.camera", "missing");
  expectError(boardWith("driver = \"v4l2\"\nnode = \"/dev/video0\"\ncamera = \"imx708\""), "cameras.front.camera",
              "driver v4l2 takes node");
}

TEST(BoardParser, CameraControlsAreAutoOrFixed) {
  const std::string lcam = "driver = \"libcamera\"\ncamera = \"imx219\"";
  auto ctl = [](const std::string& camera, const std::string& c) {
    return boardWith(camera, "chip = \"none\"", "", c);
  };
  auto fixed = parse(ctl(lcam, "exposure_us = 8000\ngain = 2.0\nwhite_balance = [1.8, 1.5]"));
  ASSERT_TRUE(fixed.ok()) << fixed.error().message;
  const CameraControlsConfig& c = fixed->front.controls;
  EXPECT_FALSE(c.autoExposure);
  EXPECT_EQ(c.exposure_us, 8000);
  EXPECT_EQ(c.gain, 2.0);
  EXPECT_FALSE(c.autoWhiteBalance);
  ASSERT_TRUE(c.colourGains.has_value());
  EXPECT_DOUBLE_EQ((*c.colourGains)[0], 1.8);
  auto v4l2 = parse(ctl("driver = \"v4l2\"\nnode = \"/dev/video0\"", "exposure_us = \"auto\"\nwhite_balance = 4500"));
  ASSERT_TRUE(v4l2.ok()) << v4l2.error().message;
  EXPECT_TRUE(v4l2->front.controls.autoExposure);
  EXPECT_EQ(v4l2->front.controls.whiteBalance_K, 4500);
  expectError(ctl(lcam, "gain = 2.0"), "cameras.front.controls.gain", "needs a fixed exposure_us");
  expectError(ctl(lcam, "white_balance = 5000"), "cameras.front.controls.white_balance", "[red, blue] gains");
  expectError(ctl(lcam, "exposure_us = \"manual\""), "cameras.front.controls.exposure_us", "\"auto\" or a number");
  expectError(ctl(lcam, "iso = 100"), "cameras.front.controls.iso", "unknown key");
  expectError(ctl(lcam, "exposure_us = 1000\ngain = 0.5"), "cameras.front.controls.gain", "out of range");
}

TEST(BoardParser, NoImuIsSaidAndTheGpuIsOptional) {
  auto none = parse(boardWith("driver = \"libcamera\"\ncamera = \"imx219\""));
  ASSERT_TRUE(none.ok()) << none.error().message;
  EXPECT_FALSE(none->imu.present());
  EXPECT_TRUE(none->display.gpu);  // default: the board has a GPU driver
  expectError(boardWith("driver = \"libcamera\"\ncamera = \"imx219\"", "chip = \"none\"\nbus = \"/dev/i2c-1\""),
              "imu.bus", "unknown key (allowed here: chip)");
  expectError(boardWith("driver = \"libcamera\"\ncamera = \"imx219\"",
                        "bus = \"/dev/i2c-1\"\naddress = 0x68\nchip = \"mpu6050\""),
              "imu.chip", "bno055, none");
  auto llvmpipe = parse(boardWith("driver = \"libcamera\"\ncamera = \"imx219\"", "chip = \"none\"", "gpu = false\n"));
  ASSERT_TRUE(llvmpipe.ok()) << llvmpipe.error().message;
  EXPECT_FALSE(llvmpipe->display.gpu);
}

}  // namespace facelight::board
