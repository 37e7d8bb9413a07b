// facelightd --check-board: the check itself against the fake V4L2 device and the fake libcamera (in process: a
// board file cannot reach the fakes, which are objects behind the drivers' seams, not device nodes), and the program
// on this machine against board/devkit.toml (nothing there: a table, the fixes, exit 1, bounded time).
#include "facelight/daemon/check_board.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "facelight/drivers/libcamera/fake_camera.hpp"
#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/v4l2/fake_device.hpp"

namespace facelight::daemon {
namespace {

using namespace std::chrono_literals;

const char* kBoard = R"(schema = 1
name = "fakes"
[cameras.front]
driver = "v4l2"
node = "/dev/video-fake0"
format = "YUYV"
width = 640
height = 480
fps = 30
calibration = "c.yaml"
[cameras.front.mount]
rotation_wxyz = [1.0, 0.0, 0.0, 0.0]
translation_m = [0.0, 0.0, 0.0]
[cameras.back]
driver = "libcamera"
camera = "imx219"
format = "NV12"
width = 1280
height = 720
fps = 30
calibration = "c.yaml"
[cameras.back.mount]
rotation_wxyz = [1.0, 0.0, 0.0, 0.0]
translation_m = [0.0, 0.0, 0.0]
[imu]
chip = "none"
[gpio]
chip = "gpiochip-none"
[gpio.buttons]
calibrate = { line = "GPIO17" }
snapshot = { line = "GPIO27" }
record = { line = "GPIO22" }
[gpio.leds]
status = { line = "GPIO23" }
[display]
connector = "HDMI-A-1"
width = 640
height = 480
refresh_hz = 60
)";

const CheckRow* rowOf(const CheckReport& r, const std::string& device) {
  for (const auto& row : r.rows)
    if (row.device == device) return &row;
  return nullptr;
}

struct Output {
  int status = -1;
  std::string text;
};

Output run(const std::string& cmd) {
  Output o;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return o;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) o.text.append(buf, n);
  const int st = ::pclose(p);
  o.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return o;
}

}  // namespace

TEST(CheckBoard, CamerasOnTheFakesAnswerWithFormatAndRateAndTheRestIsMissing) {
  auto board = board::parseBoardConfig(kBoard, "fakes.toml");
  ASSERT_TRUE(board.ok()) << board.error().message;
  drivers::FrameFormat fmt{drivers::fourcc::kYuyv, 640, 480, {{1280, 1280 * 480}}};
  std::vector<drivers::recording::OwnedFrame> feed;
  for (std::uint32_t i = 0; i < 40; ++i)
    feed.push_back(
        drivers::recording::makeSyntheticFrame(fmt, "front", i, Timestamp{Duration{1'000'000'000 + 33'333'333LL * i}}));
  drivers::v4l2::FakeDeviceConfig dev;
  dev.path = "/dev/video-fake0";
  dev.paced = true;
  auto io = drivers::v4l2::FakeV4l2Io::fromFrames(std::move(feed), dev);
  ASSERT_TRUE(io.ok()) << io.error().message;
  CheckOptions o;
  o.backends.v4l2 = *io;
  o.backends.libcamera =
      std::make_shared<drivers::libcam::FakeLibcameraBackend>(std::vector<drivers::libcam::FakeCameraConfig>{{}});
  o.rateWindow = 300ms;
  o.sysfsDrm = "/nonexistent/drm";
  o.devDri = "/nonexistent/dri";
  const auto t0 = std::chrono::steady_clock::now();
  const CheckReport r = checkBoard(*board, o);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  const CheckRow* front = rowOf(r, "cameras.front");
  ASSERT_NE(front, nullptr);
  EXPECT_TRUE(front->found) << front->fix;
  EXPECT_NE(front->format.find("YUYV 640x480"), std::string::npos) << front->format;
  EXPECT_NE(front->rate.find("30.0 fps"), std::string::npos) << front->rate;  // from the frames' own stamps
  const CheckRow* back = rowOf(r, "cameras.back");
  ASSERT_NE(back, nullptr);
  EXPECT_TRUE(back->found) << back->fix;
  EXPECT_NE(back->format.find("NV12 1280x720"), std::string::npos) << back->format;
  EXPECT_NE(back->rate.find("30.0 fps"), std::string::npos) << back->rate;  // the fake's SensorTimestamp step
  const CheckRow* imu = rowOf(r, "imu");
  ASSERT_NE(imu, nullptr);
  EXPECT_FALSE(imu->required);
  const CheckRow* button = rowOf(r, "gpio.buttons.record");
  ASSERT_NE(button, nullptr);
  EXPECT_FALSE(button->found);
  EXPECT_NE(button->fix.find("gpiodetect"), std::string::npos);
  EXPECT_FALSE(r.ok());
  const std::string text = r.text();
  EXPECT_NE(text.find("to fix:"), std::string::npos) << text;
  // The four lines of one missing chip: one fix line naming them all.
  EXPECT_NE(text.find("gpio.buttons.calibrate, gpio.buttons.record, gpio.buttons.snapshot, gpio.leds.status: no "
                      "/dev/gpiochip-none"),
            std::string::npos)
      << text;
}

TEST(CheckBoard, ARefusedLibcameraFormatIsMissingWithWhatTheCameraOffers) {
  std::string text = kBoard;
  text.replace(text.find("format = \"NV12\""), 15, "format = \"MJPG\"");
  auto board = board::parseBoardConfig(text, "fakes.toml");
  ASSERT_TRUE(board.ok()) << board.error().message;
  CheckOptions o;
  o.backends.v4l2 = nullptr;
  o.backends.libcamera =
      std::make_shared<drivers::libcam::FakeLibcameraBackend>(std::vector<drivers::libcam::FakeCameraConfig>{{}});
  const CheckReport r = checkBoard(*board, o);
  const CheckRow* back = rowOf(r, "cameras.back");
  ASSERT_NE(back, nullptr);
  EXPECT_FALSE(back->found);
  EXPECT_NE(back->fix.find("it offers NV12"), std::string::npos) << back->fix;
  const CheckRow* front = rowOf(r, "cameras.front");  // the kernel's V4L2 here: no such node
  ASSERT_NE(front, nullptr);
  EXPECT_FALSE(front->found);
  EXPECT_NE(front->fix.find("no /dev/video-fake0"), std::string::npos) << front->fix;
}

TEST(CheckBoard, TheProgramOnThisMachineExplainsTheDevkitAndExitsNonZero) {
  const auto t0 = std::chrono::steady_clock::now();
  const Output o = run(std::string(FACELIGHTD) + " --check-board " + FACELIGHT_SOURCE_DIR + "/board/devkit.toml");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 20s);
  EXPECT_EQ(o.status, 1) << o.text;
  for (const char* s : {"device", "found", "format", "rate", "permission", "cameras.front", "cameras.back", "imu",
                        "gpio.buttons.record", "gpio.leds.status", "display", "to fix:", "dtoverlay=imx219,cam1"})
    EXPECT_NE(o.text.find(s), std::string::npos) << s << "\n" << o.text;
  if (!systemdRuns()) {
    EXPECT_NE(o.text.find("systemd does not run here"), std::string::npos) << o.text;
  }
  const Output bad = run(std::string(FACELIGHTD) + " --check-board /no/such/board.toml");
  EXPECT_EQ(bad.status, 2) << bad.text;
  EXPECT_NE(bad.text.find("cannot open"), std::string::npos) << bad.text;
}

}  // namespace facelight::daemon
