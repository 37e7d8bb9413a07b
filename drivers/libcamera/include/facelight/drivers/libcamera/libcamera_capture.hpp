#pragma once
// libcamera (Debian's 0.0.3) as a FrameSource, for CSI cameras whose ISP pipeline V4L2 alone does not drive.
// Same contract as V4l2Capture: frames are zero-copy views of the mmap'd dmabuf planes of libcamera's buffers, and
// the last release of a frame re-queues its Request (the allocator's buffer count is the pool). Per-frame metadata
// gives the frame's controls (ExposureTime, AnalogueGain, ColourTemperature, AeEnable, AwbEnable) and its stamp
// (SensorTimestamp, mapped to CLOCK_MONOTONIC: `sensorClock`). A camera that goes away is Disconnected (the capture
// stops cleanly; later next() calls look for it again every `reconnectInterval`, Reconnected when it streams); no
// completed request within `stallTimeout` while requests are queued is a Stall answered by stop/start (Failed after
// `maxRestarts` in a row); a request that completes with an error is a CorruptFrame. A format or size the camera
// does not give is refused at start() with what it offers.
//
// Everything libcamera hands out is owned here through the CameraBackend seam (camera_backend.hpp): the shared
// CameraManager, the acquired Camera (released last), the allocator, the requests; the mmap'd planes are unmapped
// when the last frame that reads them is gone — also when the camera disappeared mid-stream.
//
// Threads: one capture thread calls start/next/stop/setControls; libcamera completes requests on its own thread
// (we only enqueue them there); frames may be released on any thread.
#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "facelight/drivers/frame_source.hpp"
#include "facelight/drivers/libcamera/camera_backend.hpp"

namespace facelight::drivers::libcam {

/// Where SensorTimestamp counts from. libcamera documents it as CLOCK_BOOTTIME; the V4L2-based pipeline handlers
/// of 0.0.3 copy the vb2 buffer stamp, which is CLOCK_MONOTONIC. The two differ only by time spent suspended.
enum class SensorClock : std::uint8_t { Monotonic, Boottime };

/// Fixed or automatic controls with libcamera's units (board file `[cameras.*.controls]`).
struct LibcameraControls {
  std::optional<bool> autoExposure;
  std::optional<std::int32_t> exposure_us;
  std::optional<float> analogueGain;  ///< linear
  std::optional<bool> autoWhiteBalance;
  std::optional<std::array<float, 2>> colourGains;  ///< red, blue (relative to green)
};

struct LibcameraConfig {
  std::string cameraId;  ///< selectCamera(): libcamera id, sensor model or part of the id; empty = the only camera
  std::string stream = "back";
  std::uint32_t fourcc = fourcc::kNv12;  ///< V4L2 code wanted: NV12, YUYV, MJPG, GREY, RGB3, BGR3
  int width = 1280;
  int height = 720;
  double fps = 0;  ///< FrameDurationLimits fixed at 1/fps; 0 leaves the camera's
  std::uint32_t bufferCount = 4;
  LibcameraControls controls;
  SensorClock sensorClock = SensorClock::Monotonic;
  std::chrono::milliseconds stallTimeout{1000};
  int maxRestarts = 3;
  std::chrono::milliseconds reconnectInterval{500};
  std::shared_ptr<CameraBackend> backend;  ///< null: libcamera itself (libcameraBackend())
};

/// A CLOCK_BOOTTIME stamp as CLOCK_MONOTONIC (their offset now; exact unless the system suspends in between).
[[nodiscard]] Timestamp boottimeToMonotonic(std::int64_t boottime_ns);

/// "id (model)" of every camera libcamera sees, or an error saying why it could not look.
[[nodiscard]] Result<std::vector<std::string>> listCameras(std::shared_ptr<CameraBackend> backend = nullptr);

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

  /// The camera selectCamera() chose at the last start() ("id (model)"); empty before.
  [[nodiscard]] const std::string& chosenCamera() const { return chosen_; }

  struct Impl;

 private:
  Status open();
  NextFrame reconnect();

  LibcameraConfig config_;
  FrameFormat format_;
  EventLog log_;
  SequenceTracker tracker_;
  std::shared_ptr<Impl> impl_;
  std::string chosen_;
  bool disconnected_ = false;  ///< the camera went away: next() looks for it again
  std::chrono::steady_clock::time_point lastReconnectTry_{};
};

}  // namespace facelight::drivers::libcam
