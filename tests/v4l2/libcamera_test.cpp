// The libcamera backend behind FrameSource. Without a camera libcamera can drive (CI, this machine) it must refuse
// cleanly with a reason; with one it must stream a frame whose format matches what start() negotiated. The rest runs
// the capture's own code against the fake libcamera (Debian 12's libcamera 0.0.3 has no vimc/virtual handler).
#include <gtest/gtest.h>
#include <time.h>

#include "facelight/drivers/libcamera/fake_camera.hpp"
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

// ---- LibcameraCapture's own code against the fake libcamera (fake_camera.hpp) -----------------------------------

namespace {
namespace lc = libcamera;
using namespace std::chrono_literals;

std::shared_ptr<FakeLibcameraBackend> twoCameras(FakeCameraConfig a = {}) {
  FakeCameraConfig b;
  b.entry = {"/base/fake/i2c@80000/imx708@1a", "imx708"};
  return std::make_shared<FakeLibcameraBackend>(std::vector<FakeCameraConfig>{a, b});
}
LibcameraConfig onFake(std::shared_ptr<CameraBackend> backend, std::string camera = "imx219") {
  LibcameraConfig cfg;
  cfg.backend = std::move(backend);
  cfg.cameraId = std::move(camera);
  cfg.width = 640;
  cfg.height = 480;
  cfg.stallTimeout = 300ms;
  return cfg;
}
}  // namespace

TEST(LibcameraFake, AutoControlsAndSensorStampsReachTheFrame) {
  auto fake = twoCameras();
  LibcameraCapture cap(onFake(fake));
  ASSERT_TRUE(cap.start().ok());
  EXPECT_EQ(cap.chosenCamera(), "/base/fake/i2c@88000/imx219@10 (imx219)");
  EXPECT_EQ(cap.format().fourcc, fourcc::kNv12);
  EXPECT_EQ(cap.format().planes.size(), 1U);  // NV12's two planes of one dmabuf: the single-buffer layout
  for (std::uint32_t i = 0; i < 3; ++i) {
    NextFrame n = cap.next(1s);
    ASSERT_EQ(n.status, NextStatus::Frame) << n.message;
    EXPECT_EQ(n.frame.sequence(), i);
    // SensorTimestamp (CLOCK_MONOTONIC in 0.0.3's V4L2 pipeline handlers), not FrameMetadata's buffer stamp.
    EXPECT_EQ(n.frame.stamp().sinceEpoch.count(), 5'000'000'000 + 33'333'333LL * i);
    EXPECT_EQ(n.frame.controls().exposure_us, 12000);
    EXPECT_FLOAT_EQ(static_cast<float>(n.frame.controls().analogueGain.value_or(0)), 2.5F);
    EXPECT_EQ(n.frame.controls().whiteBalance_K, 5200);
    EXPECT_EQ(n.frame.controls().autoExposure, true);
    EXPECT_EQ(n.frame.controls().autoWhiteBalance, true);
    auto img = n.frame.image();
    ASSERT_TRUE(img.ok()) << img.error().message;
    EXPECT_EQ(n.frame.planes()[0].data[0], i);  // the pixels are this frame's
    EXPECT_EQ(n.frame.planes()[0].bytesUsed, 640U * 480U * 3U / 2U);
  }
  cap.stop();
  EXPECT_FALSE(fake->stats("/base/fake/i2c@88000/imx219@10").running);
}

TEST(LibcameraFake, FixedControlsFromTheConfigAreAppliedAndReadBack) {
  auto fake = twoCameras();
  LibcameraConfig cfg = onFake(fake, "i2c@80000");  // by a part of the id: CAM1 on a Pi 5
  cfg.fps = 25;
  cfg.controls.autoExposure = false;
  cfg.controls.exposure_us = 4000;
  cfg.controls.analogueGain = 1.5F;
  cfg.controls.autoWhiteBalance = false;
  cfg.controls.colourGains = std::array<float, 2>{2.0F, 1.25F};
  LibcameraCapture cap(cfg);
  ASSERT_TRUE(cap.start().ok());
  EXPECT_EQ(cap.chosenCamera(), "/base/fake/i2c@80000/imx708@1a (imx708)");
  NextFrame n = cap.next(1s);
  ASSERT_EQ(n.status, NextStatus::Frame) << n.message;
  EXPECT_EQ(n.frame.controls().exposure_us, 4000);
  EXPECT_FLOAT_EQ(static_cast<float>(n.frame.controls().analogueGain.value_or(0)), 1.5F);
  EXPECT_EQ(n.frame.controls().autoExposure, false);
  EXPECT_EQ(n.frame.controls().autoWhiteBalance, false);
  EXPECT_FALSE(n.frame.controls().whiteBalance_K.has_value());  // fixed gains: the AWB reports no temperature
  const FakeCameraStats st = fake->stats("/base/fake/i2c@80000/imx708@1a");
  auto limits = st.applied.get(lc::controls::FrameDurationLimits);
  ASSERT_TRUE(limits.has_value());
  EXPECT_EQ((*limits)[0], 40000);
  EXPECT_EQ((*limits)[1], 40000);
  // A change on the way reaches a later request's controls and comes back in its metadata.
  ControlSettings s;
  s.exposure_us = 6000;
  ASSERT_TRUE(cap.setControls(s).ok());
  n.frame.reset();  // re-queued with the pending controls
  bool seen = false;
  for (int i = 0; i < 10 && !seen; ++i) {
    NextFrame m = cap.next(1s);
    ASSERT_EQ(m.status, NextStatus::Frame) << m.message;
    seen = m.frame.controls().exposure_us == 6000;
  }
  EXPECT_TRUE(seen);
}

TEST(LibcameraFake, BoottimeStampsAreMappedToMonotonic) {
  timespec b{}, m{};
  ::clock_gettime(CLOCK_BOOTTIME, &b);
  ::clock_gettime(CLOCK_MONOTONIC, &m);
  const std::int64_t boot = b.tv_sec * 1'000'000'000LL + b.tv_nsec;
  const std::int64_t mono = m.tv_sec * 1'000'000'000LL + m.tv_nsec;
  const facelight::Timestamp t = boottimeToMonotonic(boot);
  EXPECT_NEAR(static_cast<double>(t.sinceEpoch.count()), static_cast<double>(mono), 5e6);
  FakeCameraConfig c;
  c.sensorEpoch_ns = boot;
  auto fake = std::make_shared<FakeLibcameraBackend>(std::vector<FakeCameraConfig>{c});
  LibcameraConfig cfg = onFake(fake, "");  // the only camera
  cfg.sensorClock = SensorClock::Boottime;
  LibcameraCapture cap(cfg);
  ASSERT_TRUE(cap.start().ok());
  NextFrame n = cap.next(1s);
  ASSERT_EQ(n.status, NextStatus::Frame) << n.message;
  EXPECT_NEAR(static_cast<double>(n.frame.stamp().sinceEpoch.count()), static_cast<double>(mono), 5e6);
}

TEST(LibcameraFake, ACameraRemovedMidStreamIsAFaultACleanStopAndARelease) {
  FakeCameraConfig c;
  c.unplugAfter = 3;
  auto fake = std::make_shared<FakeLibcameraBackend>(std::vector<FakeCameraConfig>{c});
  const std::string id = c.entry.id;
  LibcameraCapture cap(onFake(fake));
  ASSERT_TRUE(cap.start().ok());
  Frame held;
  int frames = 0;
  NextFrame n;
  for (int i = 0; i < 20; ++i) {
    n = cap.next(1s);
    if (n.status != NextStatus::Frame) break;
    if (!held) held = n.frame;  // a consumer still reads a frame when the camera goes
    ++frames;
  }
  EXPECT_EQ(frames, 3);
  ASSERT_EQ(n.status, NextStatus::Disconnected) << n.message;
  bool event = false;
  for (const auto& e : cap.takeEvents()) event |= e.kind == SourceEventKind::Disconnected;
  EXPECT_TRUE(event);
  EXPECT_EQ(cap.stats().disconnects, 1U);
  EXPECT_FALSE(fake->stats(id).running);
  EXPECT_EQ(held.planes()[0].data[0], 0);   // still readable: its mapping lives with it
  EXPECT_EQ(fake->stats(id).releases, 0U);  // the held frame keeps the camera's buffers...
  held.reset();
  EXPECT_EQ(fake->stats(id).releases, 1U);  // ...and its last release releases the camera
  // Later calls look for it again (it is gone: still Disconnected, no crash, bounded).
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(cap.next(50ms).status, NextStatus::Disconnected);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s);
  cap.stop();
}

TEST(LibcameraFake, AFormatTheCameraRefusesNamesWhatItOffers) {
  auto fake = twoCameras();
  LibcameraConfig cfg = onFake(fake);
  cfg.fourcc = fourcc::kMjpeg;
  LibcameraCapture cap(cfg);
  auto s = cap.start();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("does not give MJPEG 640x480"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("it offers NV12 (64x64-1920x1080), YUYV (64x64-1920x1080)"), std::string::npos)
      << s.error().message;
  LibcameraConfig big = onFake(fake);
  big.width = 4096;
  big.height = 2160;
  LibcameraCapture cap2(big);
  s = cap2.start();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("it would give NV12 1920x1080"), std::string::npos) << s.error().message;
  EXPECT_EQ(fake->stats("/base/fake/i2c@88000/imx219@10").releases, 2U);  // refused: released at once
}

TEST(LibcameraFake, CameraSelectionByIdModelOrPartOfTheId) {
  auto fake = twoCameras();
  auto cams = fake->cameras();
  ASSERT_TRUE(cams.ok());
  EXPECT_EQ(selectCamera(*cams, "IMX708")->model, "imx708");
  EXPECT_EQ(selectCamera(*cams, "/base/fake/i2c@88000/imx219@10")->model, "imx219");
  EXPECT_EQ(selectCamera(*cams, "i2c@80000")->model, "imx708");
  auto none = selectCamera(*cams, "ov5647");
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("libcamera sees: /base/fake/i2c@88000/imx219@10 (imx219), "), std::string::npos)
      << none.error().message;
  EXPECT_FALSE(selectCamera(*cams, "").ok());       // two cameras: name one
  EXPECT_FALSE(selectCamera(*cams, "i2c@8").ok());  // ambiguous
  // A camera in use by another capture is refused with the reason.
  LibcameraCapture a(onFake(fake)), b(onFake(fake));
  ASSERT_TRUE(a.start().ok());
  auto s = b.start();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("Device or resource busy"), std::string::npos) << s.error().message;
}

TEST(LibcameraFake, AnErrorFrameIsCorruptAndSkipped) {
  FakeCameraConfig c;
  c.errorFrame = 1;
  auto fake = std::make_shared<FakeLibcameraBackend>(std::vector<FakeCameraConfig>{c});
  LibcameraCapture cap(onFake(fake));
  ASSERT_TRUE(cap.start().ok());
  EXPECT_EQ(cap.next(1s).frame.sequence(), 0U);
  EXPECT_EQ(cap.next(1s).frame.sequence(), 2U);
  EXPECT_EQ(cap.stats().corrupt, 1U);
}
