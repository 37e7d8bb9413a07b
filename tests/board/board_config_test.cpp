// The board files in board/ and the parser in pipeline/board: every shipped board parses, its calibration files
// load with OpenCV and match the camera sizes, the devkit's mounts and axis maps mean what their comments say,
// and broken files fail with the file, line and key named.
#include "facelight/board/board_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>

namespace facelight::board {
namespace {

const std::string kBoardDir = std::string(FACELIGHT_SOURCE_DIR) + "/board";

std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string devkitText() { return readText(kBoardDir + "/devkit.toml"); }

BoardConfig devkit() {
  Result<BoardConfig> b = parseBoardConfig(devkitText(), kBoardDir + "/devkit.toml");
  EXPECT_TRUE(b.ok()) << b.error().message;
  return b.ok() ? *b : BoardConfig{};
}

/// 1-based line of the first occurrence of `needle` in `text`.
int lineOf(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

TEST(BoardFiles, EveryShippedBoardParsesAndItsCalibrationsLoad) {
  int boards = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kBoardDir)) {
    if (entry.path().extension() != ".toml") continue;
    ++boards;
    const std::string path = entry.path().string();
    Result<BoardConfig> b = parseBoardConfig(readText(path), path);
    ASSERT_TRUE(b.ok()) << b.error().message;
    EXPECT_EQ(b->name + ".toml", entry.path().filename().string()) << "a board's name is its file name";
    for (const CameraConfig* cam : {&b->front, &b->back}) {
      const std::string yaml = b->resolve(cam->calibration);
      cv::FileStorage fs(yaml, cv::FileStorage::READ);
      ASSERT_TRUE(fs.isOpened()) << path << ": calibration " << yaml << " does not open";
      cv::Mat k, dist;
      int w = 0, h = 0;
      fs["camera_matrix"] >> k;
      fs["distortion_coefficients"] >> dist;
      fs["image_width"] >> w;
      fs["image_height"] >> h;
      ASSERT_EQ(k.rows, 3);
      ASSERT_EQ(k.cols, 3);
      EXPECT_EQ(w, cam->width) << yaml;
      EXPECT_EQ(h, cam->height) << yaml;
      EXPECT_GT(k.at<double>(0, 0), 0);
      EXPECT_GT(k.at<double>(1, 1), 0);
      EXPECT_GT(k.at<double>(0, 2), 0);
      EXPECT_LT(k.at<double>(0, 2), w);
      EXPECT_GT(k.at<double>(1, 2), 0);
      EXPECT_LT(k.at<double>(1, 2), h);
      EXPECT_EQ(k.at<double>(2, 2), 1.0);
      EXPECT_TRUE(dist.total() == 4 || dist.total() == 5 || dist.total() == 8) << yaml;
    }
  }
  EXPECT_GE(boards, 1);
}

TEST(BoardFiles, DevkitValues) {
  const BoardConfig b = devkit();
  EXPECT_EQ(b.name, "devkit");
  EXPECT_EQ(b.front.width, 1280);
  EXPECT_EQ(b.back.height, 1080);
  EXPECT_EQ(b.front.fourcc, "NV12");  // the ISP's YUV: the CSI modules go through libcamera
  EXPECT_EQ(b.front.driver, "libcamera");
  EXPECT_EQ(b.front.camera, "i2c0mux/i2c@1/imx219");
  EXPECT_TRUE(b.front.node.empty());
  EXPECT_EQ(b.imu.bus, "/dev/i2c-1");
  EXPECT_EQ(b.imu.address, 0x68);
  EXPECT_EQ(b.imu.chip, "icm20948");
  ASSERT_TRUE(b.imu.magnetometer.has_value());
  EXPECT_EQ(b.imu.magnetometer->address, 0x0C);
  EXPECT_EQ(b.gpio.buttons.at("record").line, "GPIO22");
  EXPECT_TRUE(b.gpio.buttons.at("calibrate").activeLow);
  EXPECT_EQ(b.gpio.buttons.at("snapshot").debounce_ms, 20);
  EXPECT_EQ(b.gpio.leds.at("status").line, "GPIO23");
  EXPECT_EQ(b.display.connector, "DSI-1");
  EXPECT_EQ(b.resolve(b.front.calibration), kBoardDir + "/calibration/devkit_front.yaml");
  EXPECT_EQ(b.quality.preset, QualityPreset::Default);
}

TEST(BoardFiles, CameraPhotometryDefaultsToAnUnknownResponse) {
  const BoardConfig b = devkit();
  EXPECT_EQ(b.front.response, "unknown");
  EXPECT_DOUBLE_EQ(b.front.fNumber, 2.0);
  EXPECT_DOUBLE_EQ(b.front.calibration_cds_m2, 1.2);
  std::string text = devkitText();
  const std::string at = "fps = 30\ncalibration = \"calibration/devkit_front.yaml\"";
  text.replace(text.find(at), at.size(),
               "fps = 30\nresponse = \"gamma 2.2\"\nf_number = 2.4\ncalibration_cds_m2 = 0.6\n"
               "calibration = \"calibration/devkit_front.yaml\"");
  auto p = parseBoardConfig(text, "x.toml");
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->front.response, "gamma 2.2");
  EXPECT_DOUBLE_EQ(p->front.fNumber, 2.4);
  EXPECT_DOUBLE_EQ(p->front.calibration_cds_m2, 0.6);
  // The devkit's front IMX219 is a colour sensor; its back camera does not say (false: no chroma is read).
  EXPECT_TRUE(b.front.colour);
  EXPECT_FALSE(b.back.colour);
  std::string bad = devkitText();
  bad.replace(bad.find("colour = true"), 13, "colour = \"yes\"");
  EXPECT_FALSE(parseBoardConfig(bad, "x.toml").ok());
}

TEST(BoardFiles, DevkitMountsMeanWhatTheySay) {
  const BoardConfig b = devkit();
  // The front camera's optical axis (+z_camera) points at the user (+z_device), the back one away from them.
  EXPECT_LT((b.front.T_device_camera.linear() * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 1e-12);
  EXPECT_LT((b.back.T_device_camera.linear() * Vec3::UnitZ() + Vec3::UnitZ()).norm(), 1e-12);
  // Image "down" (+y_camera) is device −y for both cameras (the unit is held upright).
  EXPECT_LT((b.front.T_device_camera.linear() * Vec3::UnitY() + Vec3::UnitY()).norm(), 1e-12);
  EXPECT_LT((b.back.T_device_camera.linear() * Vec3::UnitY() + Vec3::UnitY()).norm(), 1e-12);
  for (const Iso3* t : {&b.front.T_device_camera, &b.back.T_device_camera, &b.imu.T_device_imu}) {
    EXPECT_NEAR(t->linear().determinant(), 1.0, 1e-12);
    EXPECT_LT((t->linear() * t->linear().transpose() - Mat3::Identity()).norm(), 1e-12);
  }
  // Both cameras above the screen centre, the back one behind the screen plane.
  EXPECT_GT(b.front.T_device_camera.translation().y(), 0);
  EXPECT_LT(b.back.T_device_camera.translation().z(), 0);
  // IMU: device x = −chip y, device y = +chip x, device z = +chip z.
  const Mat3 m = b.imu.R_device_chip();
  EXPECT_LT((m * Vec3::UnitY() - Vec3(-1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((m * Vec3::UnitX() - Vec3(0, 1, 0)).norm(), 1e-12);
  EXPECT_LT((m * Vec3::UnitZ() - Vec3(0, 0, 1)).norm(), 1e-12);
  // The AK09916's axes are the accelerometer's with y and z flipped (ICM-20948 datasheet): the two maps in the
  // file must satisfy M_mag = M_accel · diag(1, −1, −1).
  const Mat3 mag = b.imu.T_device_imu.linear() * b.imu.magnetometer->axes.matrix();
  EXPECT_LT((mag - m * Vec3(1, -1, -1).asDiagonal().toDenseMatrix()).norm(), 1e-12);
}

TEST(AxisMap, ParsesSignedPermutationsAndRejectsBadOnes) {
  Result<AxisMap> ok = parseAxisMap({"-y", "+x", "+z"});
  ASSERT_TRUE(ok.ok());
  EXPECT_NEAR(ok->matrix().determinant(), 1.0, 0);
  EXPECT_FALSE(parseAxisMap({"+x", "+x", "+z"}).ok());
  EXPECT_FALSE(parseAxisMap({"x", "+y", "+z"}).ok());
  EXPECT_FALSE(parseAxisMap({"+w", "+y", "+z"}).ok());
  Result<AxisMap> left = parseAxisMap({"+x", "+y", "-z"});
  ASSERT_FALSE(left.ok());
  EXPECT_NE(left.error().message.find("left-handed"), std::string::npos);
}

struct Broken {
  const char* what;
  std::string from;  ///< text in devkit.toml to replace (its line is the expected error line)
  std::string to;
  std::string key;              ///< the dotted key the message must name
  std::string mentions;         ///< and a word of the reason
  std::string lineNeedle = {};  ///< text on the line the error must name, when not `from`'s first line
};

TEST(BoardParser, ErrorsNameFileLineAndKey) {
  const std::string text = devkitText();
  const std::vector<Broken> cases = {
      {"type", "width = 1280", "width = \"wide\"", "cameras.front.width", "integer"},
      {"range", "width = 1280", "width = 8", "cameras.front.width", "out of range"},
      {"odd size", "width = 1280", "width = 1281", "cameras.front.width", "even"},
      {"typo", "fps = 30\ncalibration = \"calibration/devkit_front.yaml\"",
       "fsp = 30\ncalibration = \"calibration/devkit_front.yaml\"", "cameras.front.fsp", "unknown key"},
      {"driver", "driver = \"libcamera\"", "driver = \"gstreamer\"", "cameras.front.driver", "not one of"},
      {"response", "fps = 30\ncalibration = \"calibration/devkit_front.yaml\"",
       "response = \"gamma two\"\nfps = 30\ncalibration = \"calibration/devkit_front.yaml\"", "cameras.front.response",
       "not one of"},
      {"f-number", "fps = 30\ncalibration = \"calibration/devkit_front.yaml\"",
       "f_number = 0\nfps = 30\ncalibration = \"calibration/devkit_front.yaml\"", "cameras.front.f_number",
       "out of range"},
      {"fourcc", "format = \"NV12\"", "format = \"YUV\"", "cameras.front.format", "FourCC"},
      {"node with libcamera", "camera = \"i2c0mux/i2c@1/imx219\"", "node = \"/dev/video0\"", "cameras.front.node",
       "driver libcamera takes camera"},
      {"calibration", "calibration = \"calibration/devkit_front.yaml\"", "calibration = \"front.json\"",
       "cameras.front.calibration", "yaml"},
      {"i2c address", "address = 0x68", "address = 0x80", "imu.address", "out of range"},
      {"bus", "bus = \"/dev/i2c-1\"", "bus = \"i2c1\"", "imu.bus", "/dev/i2c-N"},
      {"chip", "chip = \"icm20948\"", "chip = \"mpu9250\"", "imu.chip", "not one of"},
      {"axes twice", "axes = [\"-y\", \"+x\", \"+z\"]", "axes = [\"-y\", \"+y\", \"+z\"]", "imu.axes", "twice"},
      {"axes handedness", "axes = [\"-y\", \"+x\", \"+z\"]", "axes = [\"+y\", \"+x\", \"+z\"]", "imu.axes",
       "left-handed"},
      {"mount not orthonormal", "            [ 0,-1, 0],\n            [ 0, 0, 1]]",
       "            [ 0,-1, 0.2],\n            [ 0, 0, 1]]", "cameras.front.mount.rotation", "orthonormal",
       "rotation = [[-1, 0, 0]"},
      {"mount reflection", "rotation = [[-1, 0, 0]", "rotation = [[1, 0, 0]", "cameras.front.mount.rotation",
       "reflection"},
      {"quaternion", "rotation_wxyz = [1.0, 0.0, 0.0, 0.0]", "rotation_wxyz = [1.0, 0.1, 0.0, 0.0]",
       "imu.mount.rotation_wxyz", "unit quaternion"},
      {"millimetres", "translation_m = [0.031, -0.024, -0.0045]", "translation_m = [31, -24, -4.5]",
       "imu.mount.translation_m", "1 m"},
      {"missing button", "record = { line = \"GPIO22\", active_low = true, debounce_ms = 20 }", "",
       "gpio.buttons.record", "missing"},
      {"duplicate line", "record = { line = \"GPIO22\"", "record = { line = \"GPIO27\"", "gpio.buttons.snapshot.line",
       "already used by gpio.buttons.record", "snapshot = {"},
      {"display rotation", "rotation_deg = 0", "rotation_deg = 45", "display.rotation_deg", "0, 90, 180 or 270"},
      {"schema", "schema = 1", "schema = 2", "schema", "out of range"},
      {"unknown preset", "preset = \"default\"", "preset = \"turbo\"", "quality.preset",
       "\"turbo\" is not one of eco, default, best"},
      {"preset case", "preset = \"default\"", "preset = \"Eco\"", "quality.preset", "is not one of"},
      {"preset type", "preset = \"default\"", "preset = 1", "quality.preset", "must be a string"},
      {"quality typo", "preset = \"default\"", "presets = \"eco\"", "quality.presets", "unknown key"},
  };
  for (const auto& c : cases) {
    std::string broken = text;
    const auto pos = broken.find(c.from);
    ASSERT_NE(pos, std::string::npos) << c.what;
    broken.replace(pos, c.from.size(), c.to);
    Result<BoardConfig> r = parseBoardConfig(broken, "board/devkit.toml");
    ASSERT_FALSE(r.ok()) << c.what << " was accepted";
    const std::string& msg = r.error().message;
    EXPECT_EQ(msg.rfind("board/devkit.toml:", 0), 0u) << c.what << ": " << msg;
    EXPECT_NE(msg.find("'" + c.key + "'"), std::string::npos) << c.what << ": " << msg;
    EXPECT_NE(msg.find(c.mentions), std::string::npos) << c.what << ": " << msg;
    if (!c.to.empty() && c.what != std::string("missing button")) {
      const int line = lineOf(text, c.lineNeedle.empty() ? c.from : c.lineNeedle);
      EXPECT_NE(msg.find("devkit.toml:" + std::to_string(line) + ":"), std::string::npos)
          << c.what << ": expected line " << line << " in " << msg;
    }
  }
}

TEST(BoardParser, TheQualityPresetIsOptionalAndNamed) {
  const std::string text = devkitText();
  const std::string table = "\n[quality]";
  const auto pos = text.find(table);
  ASSERT_NE(pos, std::string::npos) << "the devkit sets its preset explicitly";
  // Without the table (an older board file): the default preset.
  Result<BoardConfig> absent = parseBoardConfig(text.substr(0, pos) + "\n", "board/devkit.toml");
  ASSERT_TRUE(absent.ok()) << absent.error().message;
  EXPECT_EQ(absent->quality.preset, QualityPreset::Default);
  // An empty table: the default too.
  Result<BoardConfig> empty = parseBoardConfig(text.substr(0, pos) + "\n[quality]\n", "board/devkit.toml");
  ASSERT_TRUE(empty.ok()) << empty.error().message;
  EXPECT_EQ(empty->quality.preset, QualityPreset::Default);
  for (QualityPreset p : kQualityPresets) {
    const std::string name = qualityPresetName(p);
    Result<BoardConfig> b =
        parseBoardConfig(text.substr(0, pos) + "\n[quality]\npreset = \"" + name + "\"\n", "board/devkit.toml");
    ASSERT_TRUE(b.ok()) << name << ": " << b.error().message;
    EXPECT_EQ(b->quality.preset, p) << name;
    EXPECT_EQ(parseQualityPreset(name), p);
  }
  EXPECT_EQ(qualityPresetNames(), "eco, default, best");
  EXPECT_FALSE(parseQualityPreset("").has_value());
  EXPECT_FALSE(parseQualityPreset("best ").has_value());
  Result<BoardConfig> notTable = parseBoardConfig("quality = \"eco\"\n" + text.substr(0, pos), "b.toml");
  ASSERT_FALSE(notTable.ok());
  EXPECT_NE(notTable.error().message.find("'quality': must be a table"), std::string::npos) << notTable.error().message;
}

TEST(BoardParser, SyntaxErrorsAndMissingTables) {
  Result<BoardConfig> r = parseBoardConfig("schema = 1\nname = \"x\"\n[imu\nbus = 1\n", "bad.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.rfind("bad.toml:3:", 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find("TOML syntax"), std::string::npos);
  r = parseBoardConfig("schema = 1\nname = \"x\"\n", "empty.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("'cameras'"), std::string::npos) << r.error().message;
  r = parseBoardConfig("", "nothing.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("nothing.toml"), std::string::npos);
}

}  // namespace
}  // namespace facelight::board
