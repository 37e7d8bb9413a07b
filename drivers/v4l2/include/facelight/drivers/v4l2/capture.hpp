#pragma once
// V4L2 capture (single- and multi-planar, mmap buffers, optional DMABUF export) as a FrameSource.
//
// Frames are zero-copy views of the mmap'd driver buffers: a Frame's last release re-queues its buffer (VIDIOC_QBUF),
// so the REQBUFS count is the pool and the back-pressure (DESIGN.md §4). `copyFrames` selects the copy path instead
// (each frame copied out and its buffer re-queued at once) — measured by bench_v4l2_capture.
//
// Faults become counted events and the source recovers or reports: a sequence gap is FrameDropped; a frame the
// driver flags, a short raw frame or an MJPEG frame without SOI/EOI markers is CorruptFrame (skipped, re-queued);
// no frame within `stallTimeout` while buffers are queued is a Stall, answered by STREAMOFF/STREAMON (Failed after
// `maxRestarts` in a row); ENODEV/POLLERR is Disconnected, and later next() calls try to reopen the device every
// `reconnectInterval` (Reconnected when it streams again).
//
// Threads: one capture thread calls start/next/stop/setControls; frames may be released on any thread.
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "facelight/drivers/frame_source.hpp"
#include "facelight/drivers/v4l2/io.hpp"

namespace facelight::drivers::v4l2 {

struct V4l2Config {
  std::string device = "/dev/video0";
  std::string stream = "front";  ///< the name frames carry
  std::uint32_t fourcc = fourcc::kYuyv;
  int width = 640;
  int height = 480;
  std::uint32_t fps = 30;  ///< requested frame rate (VIDIOC_S_PARM); 0 leaves the device's
  std::uint32_t bufferCount = 4;
  bool exportDmabuf = false;  ///< VIDIOC_EXPBUF every buffer (FramePlane::dmabufFd)
  bool copyFrames = false;    ///< the copy path (see above)
  bool checkMjpeg = true;     ///< SOI/EOI marker check of compressed frames
  ControlSettings controls;   ///< applied after format negotiation; unset = left as the device has it
  std::chrono::milliseconds stallTimeout{1000};
  int maxRestarts = 3;
  std::chrono::milliseconds reconnectInterval{500};
};

[[nodiscard]] Status validate(const V4l2Config& c);

/// What the device reported at open (for logs and diagnostics).
struct DeviceInfo {
  std::string driver;
  std::string card;
  std::string busInfo;
  bool multiplanar = false;
  std::vector<std::uint32_t> formats;  ///< offered fourccs (VIDIOC_ENUM_FMT)
  std::uint32_t frameIntervalNum = 0, frameIntervalDen = 0;
};

class V4l2Capture final : public FrameSource {
 public:
  V4l2Capture(std::shared_ptr<V4l2Io> io, V4l2Config config);
  ~V4l2Capture() override;
  V4l2Capture(const V4l2Capture&) = delete;
  V4l2Capture& operator=(const V4l2Capture&) = delete;

  Status start() override;
  void stop() override;
  NextFrame next(std::chrono::milliseconds timeout) override;
  Status setControls(const ControlSettings& settings) override;
  const FrameFormat& format() const override { return format_; }
  std::string name() const override { return config_.device + " [" + config_.stream + "]"; }
  FrameSourceStats stats() const override { return log_.stats(); }
  std::vector<SourceEvent> takeEvents() override { return log_.take(); }

  [[nodiscard]] const DeviceInfo& deviceInfo() const { return info_; }
  [[nodiscard]] std::size_t queuedBuffers() const;

  struct BufferSet;  // shared with frames (defined in capture.cpp)

 private:
  Status open();
  void close();
  Status restartStream();
  void markDisconnected(const std::string& why);
  NextFrame dequeue();

  std::shared_ptr<V4l2Io> io_;
  V4l2Config config_;
  DeviceInfo info_;
  FrameFormat format_;
  std::shared_ptr<BufferSet> set_;
  EventLog log_;
  SequenceTracker tracker_;
  enum class State : std::uint8_t { Stopped, Streaming, Disconnected, Failed } state_ = State::Stopped;
  std::string failure_;
  std::chrono::steady_clock::time_point lastFrame_{};
  std::chrono::steady_clock::time_point lastReconnectTry_{};
  int restartsInARow_ = 0;
  bool poolExhaustedReported_ = false;
};

/// True if `data` starts with an SOI marker and ends (ignoring zero padding) with EOI.
[[nodiscard]] bool looksLikeWholeJpeg(const std::uint8_t* data, std::size_t size);

}  // namespace facelight::drivers::v4l2
