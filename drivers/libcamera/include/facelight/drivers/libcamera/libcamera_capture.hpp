#pragma once
// libcamera (Debian's 0.0.3) as a FrameSource, for CSI cameras whose ISP pipeline V4L2 alone does not drive.
// Same contract as V4l2Capture: frames are zero-copy views of the mmap'd dmabuf planes of libcamera's buffers, and
// the last release of a frame re-queues its Request (the allocator's buffer count is the pool). Per-frame metadata
// gives the controls (ExposureTime, AnalogueGain, ColourTemperature, SensorTimestamp). A camera that goes away is
// Disconnected; no completed request within `stallTimeout` while requests are queued is a Stall answered by
// stop/start (Failed after `maxRestarts` in a row); a request that completes with an error is a CorruptFrame.
//
// Threads: one capture thread calls start/next/stop/setControls; libcamera completes requests on its own thread
// (we only enqueue them there); frames may be released on any thread.
#include <chrono>
#include <memory>
#include <string>

#include "facelight/drivers/frame_source.hpp"

namespace facelight::drivers::libcam {

struct LibcameraConfig {
  std::string cameraId;  ///< libcamera id (see listCameras()); empty = the first camera
  std::string stream = "back";
  std::uint32_t fourcc = fourcc::kNv12;  ///< V4L2 code wanted: NV12, YUYV, MJPG, GREY, RGB3, BGR3
  int width = 1280;
  int height = 720;
  std::uint32_t bufferCount = 4;
  ControlSettings controls;
  std::chrono::milliseconds stallTimeout{1000};
  int maxRestarts = 3;
};

/// "id (model)" of every camera libcamera sees, or an error saying why it could not look.
[[nodiscard]] Result<std::vector<std::string>> listCameras();

class LibcameraCapture final : public FrameSource {
 public:
  explicit LibcameraCapture(LibcameraConfig config);
  ~LibcameraCapture() override;
  LibcameraCapture(const LibcameraCapture&) = delete;
  LibcameraCapture& operator=(const LibcameraCapture&) = delete;

  Status start() override;
  void stop() override;
  NextFrame next(std::chrono::milliseconds timeout) override;
  Status setControls(const ControlSettings& settings) override;
  const FrameFormat& format() const override { return format_; }
  std::string name() const override;
  FrameSourceStats stats() const override { return log_.stats(); }
  std::vector<SourceEvent> takeEvents() override { return log_.take(); }

  struct Impl;

 private:
  LibcameraConfig config_;
  FrameFormat format_;
  EventLog log_;
  std::shared_ptr<Impl> impl_;
};

}  // namespace facelight::drivers::libcam
