// Per-frame capture overhead against the fake device: the zero-copy mmap path (the frame is a view of the driver
// buffer, re-queued on release) vs the copy path (copied out, re-queued at once), and the bare ioctl loop without
// the capture layer as the floor. The fake's own cost (copying the recorded frame into the buffer, as a DMA would)
// is in every variant, so the differences are what the capture code and the copy cost.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include "facelight/drivers/recording/synthetic.hpp"
#include "facelight/drivers/v4l2/capture.hpp"
#include "facelight/drivers/v4l2/fake_device.hpp"

using namespace facelight;
using namespace facelight::drivers;
using namespace facelight::drivers::v4l2;
using namespace facelight::drivers::recording;

namespace {

std::shared_ptr<FakeV4l2Io> device(int w, int h) {
  const FrameFormat fmt = rawFormat(fourcc::kYuyv, w, h);
  std::vector<OwnedFrame> feed;
  for (std::uint32_t i = 0; i < 4; ++i)
    feed.push_back(makeSyntheticFrame(fmt, "front", i, Timestamp{Duration{i * 33'000'000}}));
  FakeDeviceConfig dc;
  dc.loop = true;
  return FakeV4l2Io::fromFrames(std::move(feed), dc).value();
}

void captureLoop(benchmark::State& state, bool copy) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  auto io = device(w, h);
  V4l2Config cfg;
  cfg.device = "/dev/video-fake0";
  cfg.width = w;
  cfg.height = h;
  cfg.copyFrames = copy;
  V4l2Capture cap(io, cfg);
  if (!cap.start()) {
    state.SkipWithError("start failed");
    return;
  }
  std::uint64_t sum = 0;
  for (auto _ : state) {
    NextFrame n = cap.next(std::chrono::milliseconds(100));
    if (n.status != NextStatus::Frame) {
      state.SkipWithError("no frame");
      break;
    }
    sum += n.frame.planes()[0].data[static_cast<std::size_t>(w)];  // touch the pixels a consumer would read
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(w) * h * 2);
}

void BM_CaptureMmap(benchmark::State& state) { captureLoop(state, false); }
void BM_CaptureCopy(benchmark::State& state) { captureLoop(state, true); }

/// The floor: QBUF / poll / DQBUF straight on the fake device, no capture layer, no controls read.
void BM_FakeDeviceBareLoop(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  auto io = device(w, h);
  const int fd = io->open("/dev/video-fake0", O_RDWR | O_NONBLOCK);
  v4l2_requestbuffers req{};
  req.count = 4;
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  (void)io->ioctl(fd, VIDIOC_REQBUFS, &req);
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = req.type;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    (void)io->ioctl(fd, VIDIOC_QBUF, &b);
  }
  std::uint32_t t = req.type;
  (void)io->ioctl(fd, VIDIOC_STREAMON, &t);
  for (auto _ : state) {
    pollfd p{fd, POLLIN, 0};
    (void)io->poll(&p, 1, 100);
    v4l2_buffer b{};
    b.type = req.type;
    b.memory = V4L2_MEMORY_MMAP;
    if (io->ioctl(fd, VIDIOC_DQBUF, &b) != 0) {
      state.SkipWithError("dqbuf");
      break;
    }
    (void)io->ioctl(fd, VIDIOC_QBUF, &b);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(w) * h * 2);
  (void)io->ioctl(fd, VIDIOC_STREAMOFF, &t);
  io->close(fd);
}

}  // namespace

BENCHMARK(BM_FakeDeviceBareLoop)->Args({640, 480})->Args({1280, 720})->Args({1920, 1080});
BENCHMARK(BM_CaptureMmap)->Args({640, 480})->Args({1280, 720})->Args({1920, 1080});
BENCHMARK(BM_CaptureCopy)->Args({640, 480})->Args({1280, 720})->Args({1920, 1080});
BENCHMARK_MAIN();
