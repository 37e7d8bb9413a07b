// The real V4L2 capture code against the strict fake device: bit-exact round trips (single- and multi-planar,
// MJPEG, via a recording), the buffer pool as back-pressure, the ioctl state machine's errnos, and every fault.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "facelight/drivers/recording/reader.hpp"
#include "facelight/drivers/recording/writer.hpp"
#include "facelight/drivers/v4l2/capture.hpp"
#include "facelight/drivers/v4l2/fake_device.hpp"

using namespace facelight;
using namespace facelight::drivers;
using namespace facelight::drivers::v4l2;
using namespace facelight::drivers::recording;
using namespace std::chrono_literals;

namespace {

Timestamp ms(std::int64_t v) { return Timestamp{std::chrono::milliseconds(v)}; }

/// Frames whose controls survive V4L2's units (exposure in 100 us steps, integer gain).
std::vector<OwnedFrame> frames(const FrameFormat& fmt, int n, std::uint32_t seq0 = 7) {
  std::vector<OwnedFrame> out;
  for (int i = 0; i < n; ++i) {
    OwnedFrame f = makeSyntheticFrame(fmt, "front", seq0 + static_cast<std::uint32_t>(i), ms(1000 + 33 * i));
    f.info.controls = {};
    f.info.controls.exposure_us = 100 * (10 + i);
    f.info.controls.analogueGain = 16 + i;
    f.info.controls.whiteBalance_K = 5000 + 10 * i;
    f.info.controls.autoExposure = true;
    f.info.controls.autoWhiteBalance = true;
    out.push_back(std::move(f));
  }
  return out;
}

std::vector<OwnedFrame> jpegFrames(int n) {
  std::vector<OwnedFrame> out;
  for (int i = 0; i < n; ++i) {
    cv::Mat img(32, 48, CV_8UC3, cv::Scalar(10 * i, 100, 200));
    std::vector<std::uint8_t> jpg;
    cv::imencode(".jpg", img, jpg);
    OwnedFrame f;
    f.info.stream = "front";
    f.info.format = {fourcc::kMjpeg, 48, 32, {{0, 48 * 32 * 2}}};
    f.info.sequence = static_cast<std::uint32_t>(i);
    f.info.stamp = ms(33 * i);
    f.planeBytes.push_back(std::move(jpg));
    out.push_back(std::move(f));
  }
  return out;
}

V4l2Config configFor(const FrameFormat& fmt, const std::string& path = "/dev/video-fake0") {
  V4l2Config c;
  c.device = path;
  c.fourcc = fmt.fourcc;
  c.width = fmt.width;
  c.height = fmt.height;
  c.bufferCount = 4;
  c.stallTimeout = 40ms;
  c.reconnectInterval = 0ms;
  return c;
}

void expectSame(const OwnedFrame& want, const Frame& got) {
  EXPECT_EQ(got.format(), want.info.format);
  EXPECT_EQ(got.stamp(), want.info.stamp);
  EXPECT_EQ(got.sequence(), want.info.sequence);
  EXPECT_EQ(got.controls(), want.info.controls);
  ASSERT_EQ(got.planes().size(), want.planeBytes.size());
  for (std::size_t p = 0; p < want.planeBytes.size(); ++p) {
    ASSERT_EQ(got.planes()[p].bytesUsed, want.planeBytes[p].size());
    EXPECT_EQ(0, std::memcmp(got.planes()[p].data, want.planeBytes[p].data(), want.planeBytes[p].size()));
  }
}

Frame nextFrame(V4l2Capture& cap) {
  for (int tries = 0; tries < 50; ++tries) {
    NextFrame n = cap.next(100ms);
    if (n.status == NextStatus::Frame) return n.frame;
    if (n.status == NextStatus::Failed) ADD_FAILURE() << n.message;
  }
  ADD_FAILURE() << "no frame";
  return {};
}

FakeDeviceConfig device(bool multiplanar, bool loop = false) {
  FakeDeviceConfig c;
  c.multiplanar = multiplanar;
  c.loop = loop;
  return c;
}

struct Case {
  const char* name;
  FrameFormat format;
  bool multiplanar;
};

}  // namespace

class V4l2RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(V4l2RoundTrip, CaptureDeliversTheFeedBitExact) {
  const Case& c = GetParam();
  auto feed = frames(c.format, 10);
  auto io = FakeV4l2Io::fromFrames(feed, device(c.multiplanar));
  ASSERT_TRUE(io.ok()) << io.error().message;
  V4l2Capture cap(*io, configFor(c.format));
  ASSERT_TRUE(cap.start().ok());
  EXPECT_EQ(cap.format(), c.format);
  EXPECT_EQ(cap.deviceInfo().multiplanar, c.multiplanar);
  for (const auto& want : feed) expectSame(want, nextFrame(cap));
  const FrameSourceStats st = cap.stats();
  EXPECT_EQ(st.frames, 10u);
  EXPECT_EQ(st.dropped + st.corrupt + st.stalls + st.reordered, 0u);
  EXPECT_TRUE((*io)->stats().rejected.empty()) << (*io)->stats().rejected.front();
}

INSTANTIATE_TEST_SUITE_P(Formats, V4l2RoundTrip,
                         ::testing::Values(Case{"yuyv_padded", rawFormat(fourcc::kYuyv, 64, 16, 128), false},
                                           Case{"grey", rawFormat(fourcc::kGrey, 40, 10, 0), false},
                                           Case{"nv12", rawFormat(fourcc::kNv12, 32, 8, 32), false},
                                           Case{"nv12m_mplane", rawFormat(fourcc::kNv12M, 32, 8, 0), true},
                                           Case{"yuyv_mplane", rawFormat(fourcc::kYuyv, 16, 4, 0), true}),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(V4l2, MjpegAndCopyPathAreBitExactToo) {
  auto feed = jpegFrames(6);
  auto io = FakeV4l2Io::fromFrames(feed, {});
  ASSERT_TRUE(io.ok());
  V4l2Config cfg = configFor(feed[0].info.format);
  cfg.copyFrames = true;
  V4l2Capture cap(*io, cfg);
  ASSERT_TRUE(cap.start().ok());
  for (const auto& want : feed) {
    Frame f = nextFrame(cap);
    ASSERT_EQ(f.planes()[0].bytesUsed, want.planeBytes[0].size());
    EXPECT_EQ(0, std::memcmp(f.planes()[0].data, want.planeBytes[0].data(), want.planeBytes[0].size()));
    EXPECT_EQ(f.stamp(), want.info.stamp);
  }
}

TEST(V4l2, RecordToFakeDeviceToRecordIsBitExact) {
  const FrameFormat fmt = rawFormat(fourcc::kYuyv, 32, 8, 16);
  auto feed = frames(fmt, 8);
  const auto dir = std::filesystem::temp_directory_path();
  const auto a = dir / ("fl-a-" + std::to_string(::getpid()) + ".flrec");
  const auto b = dir / ("fl-b-" + std::to_string(::getpid()) + ".flrec");
  std::filesystem::remove(a);
  std::filesystem::remove(b);
  {
    auto w = RecordingWriter::create(std::move(openFileSink(a.string()).value()));
    ASSERT_TRUE(w.ok());
    for (const auto& f : feed) ASSERT_TRUE((*w)->writeFrame(f.info, f.planes()).ok());
  }
  auto ra = RecordingReader::open(a.string(), {.strict = true});
  ASSERT_TRUE(ra.ok());
  auto io = FakeV4l2Io::fromRecording(*ra, "front", {});
  ASSERT_TRUE(io.ok()) << io.error().message;
  {
    V4l2Capture cap(*io, configFor(fmt));
    ASSERT_TRUE(cap.start().ok());
    auto w = RecordingWriter::create(std::move(openFileSink(b.string()).value()));
    ASSERT_TRUE(w.ok());
    for (std::size_t i = 0; i < feed.size(); ++i) ASSERT_TRUE((*w)->writeFrame(nextFrame(cap)).ok());
  }
  auto rb = RecordingReader::open(b.string(), {.strict = true});
  ASSERT_TRUE(rb.ok());
  ASSERT_EQ((*ra)->records().size(), (*rb)->records().size());
  for (std::size_t i = 0; i < (*ra)->records().size(); ++i) {
    const auto pa = (*ra)->payload((*ra)->records()[i]);
    const auto pb = (*rb)->payload((*rb)->records()[i]);
    ASSERT_EQ(pa.size(), pb.size());
    EXPECT_EQ(0, std::memcmp(pa.data(), pb.data(), pa.size())) << "record " << i;
  }
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST(V4l2, ACraftedRecordingThroughTheFakeDeviceNeitherCrashesNorOverflows) {
  // `facelight-record --fake-from` on a CRC-valid recording with a frame stamped INT64_MIN (issue 26, break 1): the
  // frame does not decode and is not fed; the stamps at the format's edge (±(2^62 − 1) ns) are, paced and looped,
  // through the loop's stamp offsets, the pacing and the capture's sequence tracker without a signed overflow.
  constexpr std::int64_t edge = recording::kMaxStampNs;
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 16, 4);
  const auto file = std::filesystem::temp_directory_path() / ("fl-crafted-" + std::to_string(::getpid()) + ".flrec");
  std::filesystem::remove(file);
  {
    auto w = RecordingWriter::create(std::move(openFileSink(file.string()).value()));
    ASSERT_TRUE(w.ok());
    std::uint32_t seq = 0;
    for (std::int64_t t : {edge, std::numeric_limits<std::int64_t>::min(), -edge, std::int64_t{2'000'000'000}}) {
      auto f = makeSyntheticFrame(fmt, "front", seq++, Timestamp{Duration{t}});
      ASSERT_TRUE((*w)->writeFrame(f.info, f.planes()).ok());
    }
  }
  auto r = RecordingReader::open(file.string(), {.strict = true});  // every checksum is right
  std::filesystem::remove(file);
  ASSERT_TRUE(r.ok()) << r.error().message;
  FakeDeviceConfig dc = device(false, true);
  dc.paced = true;
  auto io = FakeV4l2Io::fromRecording(*r, "front", dc);
  ASSERT_TRUE(io.ok()) << io.error().message;
  V4l2Capture cap(*io, configFor(fmt));
  ASSERT_TRUE(cap.start().ok());
  std::vector<std::int64_t> us;
  for (int i = 0; i < 9; ++i) us.push_back(nextFrame(cap).stamp().sinceEpoch.count() / 1000);
  // The first lap as recorded (to the microsecond a V4L2 timeval holds), then laps that keep within the range.
  EXPECT_EQ(std::vector<std::int64_t>(us.begin(), us.begin() + 3),
            (std::vector<std::int64_t>{edge / 1000, -edge / 1000, 2'000'000}));
  EXPECT_GE(cap.stats().reordered, 1u);
  EXPECT_TRUE((*io)->stats().rejected.empty()) << (*io)->stats().rejected.front();
}

TEST(V4l2, ReleasingTheLastHandleRequeuesAndThePoolIsTheBackPressure) {
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 16, 4);
  auto io = FakeV4l2Io::fromFrames(frames(fmt, 3), device(false, true));
  ASSERT_TRUE(io.ok());
  V4l2Capture cap(*io, configFor(fmt));
  ASSERT_TRUE(cap.start().ok());
  std::vector<Frame> held;
  for (int i = 0; i < 4; ++i) held.push_back(nextFrame(cap));
  EXPECT_EQ(cap.queuedBuffers(), 0u);
  // With every buffer held, next() times out; that is back-pressure, not a stall (even past the watchdog).
  EXPECT_EQ(cap.next(100ms).status, NextStatus::Timeout);
  FrameSourceStats st = cap.stats();
  EXPECT_EQ(st.stalls, 0u);
  EXPECT_EQ(st.poolExhausted, 1u);
  Frame copy = held[1];
  held[1].reset();
  EXPECT_EQ(cap.queuedBuffers(), 0u);           // a copy still holds it
  std::thread releaser([&] { copy.reset(); });  // frames may be released on any thread
  releaser.join();
  EXPECT_EQ(cap.queuedBuffers(), 1u);
  Frame f = nextFrame(cap);
  EXPECT_EQ(f.sequence(), held[3].sequence() + 1);
  // The loop keeps sequence numbers and stamps increasing: no spurious drops or reorders.
  held.clear();
  f.reset();
  for (int i = 0; i < 10; ++i) (void)nextFrame(cap);
  st = cap.stats();
  EXPECT_EQ(st.dropped + st.reordered, 0u);
}

TEST(V4l2, FramesOutliveStopAndTheDevice) {
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 16, 4);
  auto feed = frames(fmt, 3);
  auto io = FakeV4l2Io::fromFrames(feed, {});
  ASSERT_TRUE(io.ok());
  Frame kept;
  {
    V4l2Capture cap(*io, configFor(fmt));
    ASSERT_TRUE(cap.start().ok());
    kept = nextFrame(cap);
    cap.stop();
  }
  expectSame(feed[0], kept);  // the mapping stays valid until the last handle goes
  kept.reset();
}

TEST(V4l2, DmabufExportGivesDescriptorsOfTheSameMemory) {
  const FrameFormat fmt = rawFormat(fourcc::kNv12M, 16, 4);
  auto feed = frames(fmt, 2);
  auto io = FakeV4l2Io::fromFrames(feed, device(true));
  ASSERT_TRUE(io.ok());
  V4l2Config cfg = configFor(fmt);
  cfg.exportDmabuf = true;
  V4l2Capture cap(*io, cfg);
  ASSERT_TRUE(cap.start().ok()) << cap.stats().frames;
  Frame f = nextFrame(cap);
  for (std::size_t p = 0; p < 2; ++p) {
    const FramePlane& pl = f.planes()[p];
    ASSERT_GE(pl.dmabufFd, 0);
    void* m = ::mmap(nullptr, pl.bytesUsed, PROT_READ, MAP_SHARED, pl.dmabufFd, 0);
    ASSERT_NE(m, MAP_FAILED);
    EXPECT_EQ(0, std::memcmp(m, feed[0].planeBytes[p].data(), pl.bytesUsed));
    ::munmap(m, pl.bytesUsed);
  }
}

TEST(V4l2, StrictStateMachineRejectsWithTheKernelsErrno) {
  const FrameFormat fmt = rawFormat(fourcc::kYuyv, 16, 4);
  auto made = FakeV4l2Io::fromFrames(frames(fmt, 2), {});
  ASSERT_TRUE(made.ok());
  FakeV4l2Io& io = **made;
  EXPECT_EQ(io.open("/dev/video9", O_RDWR), -ENOENT);
  const int fd = io.open("/dev/video-fake0", O_RDWR | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  const std::uint32_t type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  v4l2_buffer b{};
  b.type = type;
  b.memory = V4L2_MEMORY_MMAP;
  EXPECT_EQ(io.ioctl(fd, VIDIOC_QBUF, &b), -EINVAL);  // before REQBUFS
  std::uint32_t t = type;
  EXPECT_EQ(io.ioctl(fd, VIDIOC_STREAMON, &t), -EINVAL);  // no buffers
  v4l2_requestbuffers req{};
  req.count = 3;
  req.type = type;
  req.memory = V4L2_MEMORY_USERPTR;
  EXPECT_EQ(io.ioctl(fd, VIDIOC_REQBUFS, &req), -EINVAL);
  req.memory = V4L2_MEMORY_MMAP;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;
  EXPECT_EQ(io.ioctl(fd, VIDIOC_REQBUFS, &req), -EINVAL);  // wrong API for this device
  req.type = type;
  ASSERT_EQ(io.ioctl(fd, VIDIOC_REQBUFS, &req), 0);
  EXPECT_EQ(req.count, 3u);
  const int other = io.open("/dev/video-fake0", O_RDWR);
  v4l2_requestbuffers req2 = req;
  EXPECT_EQ(io.ioctl(other, VIDIOC_REQBUFS, &req2), -EBUSY);  // another handle owns the queue
  v4l2_format f{};
  f.type = type;
  f.fmt.pix.pixelformat = fourcc::kMjpeg;  // unsupported: substituted on TRY_FMT, never an error
  ASSERT_EQ(io.ioctl(fd, VIDIOC_TRY_FMT, &f), 0);
  EXPECT_EQ(f.fmt.pix.pixelformat, fourcc::kYuyv);
  EXPECT_EQ(io.ioctl(fd, VIDIOC_S_FMT, &f), -EBUSY);  // buffers allocated
  b.index = 3;
  EXPECT_EQ(io.ioctl(fd, VIDIOC_QUERYBUF, &b), -EINVAL);  // index out of range
  b.index = 1;
  ASSERT_EQ(io.ioctl(fd, VIDIOC_QUERYBUF, &b), 0);
  int e = 0;
  EXPECT_EQ(io.mmap(b.length, PROT_READ, MAP_PRIVATE, fd, b.m.offset, &e), nullptr);
  EXPECT_EQ(e, EINVAL);
  EXPECT_EQ(io.mmap(b.length, PROT_READ, MAP_SHARED, fd, 12345 * 4096, &e), nullptr);
  EXPECT_EQ(e, EINVAL);
  void* m = io.mmap(b.length, PROT_READ, MAP_SHARED, fd, b.m.offset, &e);
  ASSERT_NE(m, nullptr);
  v4l2_requestbuffers zero{};
  zero.type = type;
  zero.memory = V4L2_MEMORY_MMAP;
  EXPECT_EQ(io.ioctl(fd, VIDIOC_REQBUFS, &zero), -EBUSY);  // still mapped
  ASSERT_EQ(io.ioctl(fd, VIDIOC_QBUF, &b), 0);
  EXPECT_EQ(io.ioctl(fd, VIDIOC_QBUF, &b), -EINVAL);  // double QBUF
  v4l2_buffer d{};
  d.type = type;
  d.memory = V4L2_MEMORY_MMAP;
  EXPECT_EQ(io.ioctl(fd, VIDIOC_DQBUF, &d), -EINVAL);  // not streaming
  ASSERT_EQ(io.ioctl(fd, VIDIOC_STREAMON, &t), 0);
  EXPECT_EQ(io.ioctl(fd, VIDIOC_STREAMON, &t), 0);  // already streaming is fine
  ASSERT_EQ(io.ioctl(fd, VIDIOC_DQBUF, &d), 0);
  EXPECT_EQ(d.index, 1u);
  EXPECT_EQ(d.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
  EXPECT_EQ(io.ioctl(fd, VIDIOC_DQBUF, &d), -EAGAIN);  // nothing queued, non-blocking
  v4l2_control ctrl{V4L2_CID_EXPOSURE_AUTO, 2};        // shutter priority: not in this camera's menu
  EXPECT_EQ(io.ioctl(fd, VIDIOC_S_CTRL, &ctrl), -EINVAL);
  ctrl = {0x00980999, 1};
  EXPECT_EQ(io.ioctl(fd, VIDIOC_S_CTRL, &ctrl), -EINVAL);
  ctrl = {V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL};  // else the gain reads what auto exposure chose
  ASSERT_EQ(io.ioctl(fd, VIDIOC_S_CTRL, &ctrl), 0);
  ctrl = {V4L2_CID_GAIN, 100000};
  ASSERT_EQ(io.ioctl(fd, VIDIOC_S_CTRL, &ctrl), 0);  // clamped, like the control framework
  ASSERT_EQ(io.ioctl(fd, VIDIOC_G_CTRL, &ctrl), 0);
  EXPECT_EQ(ctrl.value, 255);
  EXPECT_EQ(io.ioctl(fd, _IOR('V', 250, int), &ctrl), -ENOTTY);
  ASSERT_EQ(io.ioctl(fd, VIDIOC_STREAMOFF, &t), 0);
  EXPECT_EQ(io.munmap(m, b.length), 0);
  EXPECT_EQ(io.ioctl(fd, VIDIOC_REQBUFS, &zero), 0);
  io.close(other);
  io.close(fd);
  EXPECT_GE(io.stats().rejected.size(), 10u);
}

TEST(V4l2, MultiplanarCallsWithoutPlaneArraysAreRejected) {
  const FrameFormat fmt = rawFormat(fourcc::kNv12M, 16, 4);
  auto made = FakeV4l2Io::fromFrames(frames(fmt, 2), device(true));
  ASSERT_TRUE(made.ok());
  FakeV4l2Io& io = **made;
  const int fd = io.open("/dev/video-fake0", O_RDWR | O_NONBLOCK);
  v4l2_requestbuffers req{};
  req.count = 2;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;
  req.memory = V4L2_MEMORY_MMAP;
  ASSERT_EQ(io.ioctl(fd, VIDIOC_REQBUFS, &req), 0);
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE;
  b.memory = V4L2_MEMORY_MMAP;
  EXPECT_EQ(io.ioctl(fd, VIDIOC_QUERYBUF, &b), -EINVAL);
  v4l2_plane pl[1]{};
  b.m.planes = pl;
  b.length = 1;  // NM12 has two planes
  EXPECT_EQ(io.ioctl(fd, VIDIOC_QBUF, &b), -EINVAL);
  // A single-planar feed format refuses a two-plane stream at construction.
  auto bad = FakeV4l2Io::fromFrames(frames(fmt, 1), {});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("multi-planar"), std::string::npos);
}

TEST(V4l2, AFormatTheDeviceLacksIsRefusedNamingWhatItOffers) {
  const FrameFormat fmt = rawFormat(fourcc::kYuyv, 16, 4);
  auto io = FakeV4l2Io::fromFrames(frames(fmt, 2), {});
  ASSERT_TRUE(io.ok());
  V4l2Config cfg = configFor(fmt);
  cfg.fourcc = fourcc::kMjpeg;
  V4l2Capture cap(*io, cfg);
  Status s = cap.start();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("MJPG not offered; the device offers: YUYV"), std::string::npos)
      << s.error().message;
  V4l2Config missing = configFor(fmt, "/dev/video-none");
  V4l2Capture cap2(*io, missing);
  Status s2 = cap2.start();
  ASSERT_FALSE(s2.ok());
  EXPECT_NE(s2.error().message.find("/dev/video-none: open"), std::string::npos) << s2.error().message;
}

TEST(V4l2, ManualControlsAreSetAndReadBackWithEveryFrame) {
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 16, 4);
  auto io = FakeV4l2Io::fromFrames(frames(fmt, 4), {});
  ASSERT_TRUE(io.ok());
  V4l2Config cfg = configFor(fmt);
  cfg.controls.autoExposure = false;
  cfg.controls.exposure_us = 4960;  // rounds to 50 x 100 us
  cfg.controls.gain = 40;
  cfg.controls.autoWhiteBalance = false;
  cfg.controls.whiteBalance_K = 6000;
  V4l2Capture cap(*io, cfg);
  ASSERT_TRUE(cap.start().ok());
  Frame f = nextFrame(cap);
  EXPECT_EQ(f.controls().exposure_us, 5000);
  EXPECT_EQ(f.controls().analogueGain, 40.0);
  EXPECT_EQ(f.controls().whiteBalance_K, 6000);
  EXPECT_EQ(f.controls().autoExposure, false);
  EXPECT_EQ(f.controls().autoWhiteBalance, false);
  ControlSettings autoOn;
  autoOn.autoExposure = true;
  ASSERT_TRUE(cap.setControls(autoOn).ok());
  f = nextFrame(cap);
  EXPECT_EQ(f.controls().autoExposure, true);
  EXPECT_EQ(f.controls().exposure_us, 100 * (10 + 1));  // the device's auto loop: the recorded value
  ControlSettings negative;
  negative.exposure_us = -5;
  EXPECT_FALSE(cap.setControls(negative).ok());
}

TEST(V4l2Faults, DroppedCorruptAndReorderedFramesAreCounted) {
  const FrameFormat fmt = rawFormat(fourcc::kYuyv, 16, 4);
  auto feed = frames(fmt, 12);
  FakeDeviceConfig dc;
  dc.faults.drop = {3, 4};
  dc.faults.corrupt = {6};
  dc.faults.reorder = {9};
  auto io = FakeV4l2Io::fromFrames(feed, dc);
  ASSERT_TRUE(io.ok());
  V4l2Capture cap(*io, configFor(fmt));
  ASSERT_TRUE(cap.start().ok());
  std::vector<std::uint32_t> seqs;
  for (int i = 0; i < 9; ++i) seqs.push_back(nextFrame(cap).sequence());
  EXPECT_EQ(seqs, (std::vector<std::uint32_t>{7, 8, 9, 12, 14, 15, 16, 17, 18}));  // 10,11 dropped; 13 corrupt
  const FrameSourceStats st = cap.stats();
  EXPECT_EQ(st.dropped, 2u);  // the skipped corrupt frame is no gap: it was seen, counted as corrupt
  EXPECT_EQ(st.corrupt, 1u);
  EXPECT_EQ(st.reordered, 1u);
  bool sawCorrupt = false;
  for (const SourceEvent& e : cap.takeEvents())
    if (e.kind == SourceEventKind::CorruptFrame) {
      sawCorrupt = true;
      EXPECT_NE(e.detail.find("V4L2_BUF_FLAG_ERROR"), std::string::npos) << e.detail;
    }
  EXPECT_TRUE(sawCorrupt);
}

TEST(V4l2Faults, CorruptMjpegIsSkippedAndCounted) {
  auto feed = jpegFrames(5);
  FakeDeviceConfig dc;
  dc.faults.corrupt = {1, 3};
  auto io = FakeV4l2Io::fromFrames(feed, dc);
  ASSERT_TRUE(io.ok());
  V4l2Capture cap(*io, configFor(feed[0].info.format));
  ASSERT_TRUE(cap.start().ok());
  EXPECT_EQ(nextFrame(cap).sequence(), 0u);
  EXPECT_EQ(nextFrame(cap).sequence(), 2u);
  EXPECT_EQ(nextFrame(cap).sequence(), 4u);
  EXPECT_EQ(cap.stats().corrupt, 2u);
}

TEST(V4l2Faults, AStallIsDetectedAndTheStreamRestarted) {
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 16, 4);
  FakeDeviceConfig dc;
  dc.faults.stallBefore = 3;
  auto io = FakeV4l2Io::fromFrames(frames(fmt, 8), dc);
  ASSERT_TRUE(io.ok());
  V4l2Capture cap(*io, configFor(fmt));
  ASSERT_TRUE(cap.start().ok());
  for (int i = 0; i < 3; ++i) (void)nextFrame(cap);
  Frame f = nextFrame(cap);  // arrives after the watchdog restarted the stream
  EXPECT_EQ(f.sequence(), 10u);
  const FrameSourceStats st = cap.stats();
  EXPECT_EQ(st.stalls, 1u);
  EXPECT_EQ(st.restarts, 1u);
  EXPECT_EQ(st.dropped, 0u);
}

TEST(V4l2Faults, ADeadSensorFailsAfterTheRestartsWithAReason) {
  const FrameFormat fmt = rawFormat(fourcc::kGrey, 16, 4);
  FakeDeviceConfig dc;
  dc.faults.stallBefore = 1;
  dc.faults.stallSurvivesRestart = true;
  auto io = FakeV4l2Io::fromFrames(frames(fmt, 4), dc);
  ASSERT_TRUE(io.ok());
  V4l2Config cfg = configFor(fmt);
  cfg.maxRestarts = 2;
  V4l2Capture cap(*io, cfg);
  ASSERT_TRUE(cap.start().ok());
  (void)nextFrame(cap);
  NextFrame n;
  for (int i = 0; i < 20 && n.status != NextStatus::Failed; ++i) n = cap.next(50ms);
  ASSERT_EQ(n.status, NextStatus::Failed);
  EXPECT_NE(n.message.find("stalled"), std::string::npos) << n.message;
  EXPECT_EQ(cap.stats().stalls, 3u);
  EXPECT_EQ(cap.stats().restarts, 2u);
}

TEST(V4l2Faults, UnplugIsReportedAndReplugRecovers) {
  const FrameFormat fmt = rawFormat(fourcc::kYuyv, 16, 4);
  FakeDeviceConfig dc;
  dc.faults.unplugBefore = 4;
  auto io = FakeV4l2Io::fromFrames(frames(fmt, 10), dc);
  ASSERT_TRUE(io.ok());
  V4l2Capture cap(*io, configFor(fmt));
  ASSERT_TRUE(cap.start().ok());
  Frame held = nextFrame(cap);  // a frame held across the unplug stays readable
  for (int i = 0; i < 3; ++i) (void)nextFrame(cap);
  NextFrame n = cap.next(100ms);
  EXPECT_EQ(n.status, NextStatus::Disconnected);
  EXPECT_EQ(cap.next(10ms).status, NextStatus::Disconnected);  // still gone: open fails (ENOENT)
  EXPECT_EQ(held.planes()[0].bytesUsed, fmt.planes[0].size);
  held.reset();
  (*io)->replug();
  Frame f = nextFrame(cap);
  EXPECT_EQ(f.sequence(), 11u);  // the feed went on
  const FrameSourceStats st = cap.stats();
  EXPECT_EQ(st.disconnects, 1u);
  EXPECT_EQ(st.reconnects, 1u);
}

TEST(V4l2, JpegMarkerCheck) {
  const std::uint8_t good[] = {0xFF, 0xD8, 1, 2, 3, 0xFF, 0xD9};
  const std::uint8_t padded[] = {0xFF, 0xD8, 1, 2, 0xFF, 0xD9, 0, 0, 0};
  const std::uint8_t noSoi[] = {0x00, 0xD8, 1, 2, 0xFF, 0xD9};
  const std::uint8_t cut[] = {0xFF, 0xD8, 1, 2, 3, 4};
  EXPECT_TRUE(looksLikeWholeJpeg(good, sizeof good));
  EXPECT_TRUE(looksLikeWholeJpeg(padded, sizeof padded));
  EXPECT_FALSE(looksLikeWholeJpeg(noSoi, sizeof noSoi));
  EXPECT_FALSE(looksLikeWholeJpeg(cut, sizeof cut));
  EXPECT_FALSE(looksLikeWholeJpeg(good, 3));
  EXPECT_FALSE(looksLikeWholeJpeg(nullptr, 0));
}

TEST(V4l2, ConfigIsValidatedAtTheEdge) {
  V4l2Config c;
  c.bufferCount = 1;
  EXPECT_FALSE(validate(c).ok());
  c = {};
  c.width = 0;
  EXPECT_FALSE(validate(c).ok());
  c = {};
  c.stallTimeout = 0ms;
  EXPECT_FALSE(validate(c).ok());
  EXPECT_TRUE(validate(V4l2Config{}).ok());
}

TEST(V4l2Hardware, RealDeviceStreamsIfPresent) {
  const char* dev = std::getenv("FACELIGHT_TEST_V4L2_DEVICE");
  const std::string path = dev ? dev : "/dev/video0";
  if (::access(path.c_str(), R_OK | W_OK) != 0)
    GTEST_SKIP() << "no V4L2 device at " << path << " (set FACELIGHT_TEST_V4L2_DEVICE)";
  V4l2Config cfg;
  cfg.device = path;
  V4l2Capture cap(linuxV4l2Io(), cfg);
  Status s = cap.start();
  if (!s) GTEST_SKIP() << s.error().message;
  NextFrame n = cap.next(2s);
  EXPECT_EQ(n.status, NextStatus::Frame) << n.message;
}
