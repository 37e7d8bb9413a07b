// The libcamera backend behind FrameSource. Without a camera libcamera can drive (CI, this machine) it must refuse
// cleanly with a reason; with one it must stream a frame whose format matches what start() negotiated.
#include <gtest/gtest.h>

#include "facelight/drivers/libcamera/libcamera_capture.hpp"

using namespace facelight::drivers;
using namespace facelight::drivers::libcam;

namespace {
bool haveCamera() {
  auto cams = listCameras();
  return cams.ok() && !cams->empty();
}
LibcameraConfig vga() {
  LibcameraConfig cfg;
  cfg.width = 640;
  cfg.height = 480;
  return cfg;
}
}  // namespace

TEST(Libcamera, RefusesCleanlyWithoutACamera) {
  if (haveCamera()) GTEST_SKIP() << "a camera is present; see StreamsAFrame";
  LibcameraCapture cap(vga());
  FrameSource& src = cap;
  auto s = src.start();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("libcamera"), std::string::npos) << s.error().message;
  EXPECT_EQ(src.next(std::chrono::milliseconds(1)).status, NextStatus::Failed);
}

TEST(Libcamera, StreamsAFrame) {
  if (!haveCamera()) GTEST_SKIP() << "no camera libcamera can drive here";
  LibcameraCapture cap(vga());
  FrameSource& src = cap;
  auto s = src.start();
  if (!s.ok()) GTEST_SKIP() << s.error().message;  // e.g. a camera that offers other formats only
  NextFrame n = src.next(std::chrono::seconds(3));
  ASSERT_EQ(n.status, NextStatus::Frame) << n.message;
  EXPECT_EQ(n.frame.format(), src.format());
}

TEST(Libcamera, RejectsFormatsItCannotExpressAndBadConfigs) {
  LibcameraConfig cfg;
  cfg.fourcc = makeFourcc('Z', 'Z', 'Z', 'Z');
  LibcameraCapture cap(cfg);
  auto s = cap.start();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("ZZZZ has no libcamera equivalent"), std::string::npos) << s.error().message;
  LibcameraConfig bad;
  bad.bufferCount = 1;
  LibcameraCapture cap2(bad);
  EXPECT_FALSE(cap2.start().ok());
  EXPECT_FALSE(cap2.setControls({}).ok());
}
