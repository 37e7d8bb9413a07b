#pragma once
// A fake libcamera behind CameraBackend (camera_backend.hpp), so LibcameraCapture's own code runs in CI where no
// libcamera pipeline handler finds a camera (Debian 12's libcamera 0.0.3 builds no vimc/virtual handler into
// libcamera.so, and a container has no /dev/media*). It behaves as libcamera does where the capture depends on it:
//   - validate() adjusts an unsupported pixel format to the first one offered (status Adjusted), a size outside the
//     offered range to the nearest inside it; a camera with no formats is Invalid;
//   - acquire() of an acquired camera is EBUSY; queue() before start(), of an unknown cookie or of a request
//     already queued is EINVAL / EBUSY; after unplug() every call is ENODEV;
//   - a worker thread completes the oldest queued request every `interval`: its buffer (a memfd, mmap-able like a
//     dmabuf) filled with the frame's sequence number, FrameMetadata (sequence, timestamp, bytesused) and the
//     request's metadata ControlList — SensorTimestamp, and ExposureTime / AnalogueGain / ColourTemperature /
//     AeEnable / AwbEnable as the controls applied so far set them (auto: the fake's own "algorithm" values);
//   - stop() completes every queued request as RequestCancelled before it returns;
//   - unplug() emits the disconnected signal once and cancels what was queued.
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "facelight/drivers/libcamera/camera_backend.hpp"

namespace facelight::drivers::libcam {

struct FakeCameraConfig {
  CameraEntry entry{"/base/fake/i2c@88000/imx219@10", "imx219"};
  std::map<libcamera::PixelFormat, std::vector<libcamera::SizeRange>> offered{
      {libcamera::formats::NV12, {libcamera::SizeRange({64, 64}, {1920, 1080})}},
      {libcamera::formats::YUYV, {libcamera::SizeRange({64, 64}, {1920, 1080})}}};
  std::chrono::milliseconds interval{2};        ///< between completions
  std::int64_t sensorEpoch_ns = 5'000'000'000;  ///< SensorTimestamp of frame 0 (then + interval per frame)
  std::int64_t sensorStep_ns = 33'333'333;      ///< SensorTimestamp step per frame
  std::int32_t autoExposure_us = 12000;         ///< what the fake's AE settles on
  float autoGain = 2.5F;
  std::int32_t autoColourTemperature_K = 5200;  ///< what the fake's AWB reports
  std::optional<std::size_t> unplugAfter;       ///< the camera disappears after this many completed frames
  std::optional<std::size_t> errorFrame;        ///< this frame completes with FrameError
};

struct FakeCameraStats {
  std::uint64_t completed = 0;
  std::uint64_t cancelled = 0;
  std::uint64_t acquires = 0;
  std::uint64_t releases = 0;
  bool running = false;
  libcamera::ControlList applied;  ///< every control start() and queue() have set, merged
};

class FakeLibcameraBackend final : public CameraBackend {
 public:
  explicit FakeLibcameraBackend(std::vector<FakeCameraConfig> cameras);
  ~FakeLibcameraBackend() override;
  FakeLibcameraBackend(const FakeLibcameraBackend&) = delete;
  FakeLibcameraBackend& operator=(const FakeLibcameraBackend&) = delete;

  Result<std::vector<CameraEntry>> cameras() override;
  Result<std::unique_ptr<CameraHandle>> acquire(const std::string& id) override;

  /// The camera goes away now (its handle signals disconnected; it leaves cameras()).
  void unplug(const std::string& id);
  [[nodiscard]] FakeCameraStats stats(const std::string& id) const;

  struct State;  // per camera, shared with its handle

 private:
  std::vector<std::shared_ptr<State>> cameras_;
};

}  // namespace facelight::drivers::libcam
