#include "facelight/daemon/live_sources.hpp"

#include <cmath>

#include "facelight/drivers/icm20948.hpp"
#include "facelight/drivers/linux_i2c_bus.hpp"
#include "facelight/drivers/lsm6dsox_lis3mdl.hpp"
#include "facelight/drivers/retrying_i2c_bus.hpp"
#include "facelight/drivers/v4l2/capture.hpp"
#include "facelight/drivers/v4l2/io.hpp"
#if FACELIGHT_HAVE_LIBCAMERA
#include "facelight/drivers/libcamera/libcamera_capture.hpp"
#endif

namespace facelight::daemon {

namespace {

/// Only what the board fixes: "auto" leaves a UVC camera as it starts (automatic), and a camera without one of the
/// controls is not refused for a control nobody asked for.
drivers::ControlSettings v4l2Controls(const board::CameraControlsConfig& c) {
  drivers::ControlSettings s;
  if (!c.autoExposure) {
    s.autoExposure = false;
    if (c.exposure_us) s.exposure_us = static_cast<std::int32_t>(std::lround(*c.exposure_us));
    if (c.gain) s.gain = static_cast<std::int32_t>(std::lround(*c.gain));
  }
  if (!c.autoWhiteBalance) {
    s.autoWhiteBalance = false;
    if (c.whiteBalance_K) s.whiteBalance_K = *c.whiteBalance_K;
  }
  return s;
}

}  // namespace

Result<std::unique_ptr<drivers::FrameSource>> openCamera(const board::BoardConfig& board, CameraSide side,
                                                         const CameraBackends& backends) {
  const bool front = side == CameraSide::Front;
  const board::CameraConfig& c = front ? board.front : board.back;
  const std::string name = front ? "front" : "back";
  const std::string where = board.sourceName + ": cameras." + name;
  if (c.fourcc.size() != 4) return makeError(where + ": format '" + c.fourcc + "' is not a fourcc");
  const std::uint32_t code = drivers::makeFourcc(c.fourcc[0], c.fourcc[1], c.fourcc[2], c.fourcc[3]);
  if (c.driver == "libcamera") {
#if FACELIGHT_HAVE_LIBCAMERA
    drivers::libcam::LibcameraConfig cfg;
    cfg.cameraId = c.camera;
    cfg.stream = name;
    cfg.fourcc = code;
    cfg.width = c.width;
    cfg.height = c.height;
    cfg.fps = c.fps;
    const board::CameraControlsConfig& k = c.controls;
    cfg.controls.autoExposure = k.autoExposure;
    if (k.exposure_us) cfg.controls.exposure_us = static_cast<std::int32_t>(std::lround(*k.exposure_us));
    if (k.gain) cfg.controls.analogueGain = static_cast<float>(*k.gain);
    cfg.controls.autoWhiteBalance = k.autoWhiteBalance;
    if (k.colourGains)
      cfg.controls.colourGains =
          std::array<float, 2>{static_cast<float>((*k.colourGains)[0]), static_cast<float>((*k.colourGains)[1])};
    cfg.backend = backends.libcamera;
    return std::unique_ptr<drivers::FrameSource>(std::make_unique<drivers::libcam::LibcameraCapture>(cfg));
#else
    return makeError(where + ": driver 'libcamera': this facelightd was built without libcamera (libcamera-dev)");
#endif
  }
  if (c.driver != "v4l2") return makeError(where + ": driver '" + c.driver + "' is not one of v4l2, libcamera");
  drivers::v4l2::V4l2Config cfg;
  cfg.device = c.node;
  cfg.stream = name;
  cfg.fourcc = code;
  cfg.width = c.width;
  cfg.height = c.height;
  cfg.fps = static_cast<std::uint32_t>(std::lround(c.fps));
  cfg.controls = v4l2Controls(c.controls);
  if (Status s = drivers::v4l2::validate(cfg); !s) return makeError(where + ": " + s.error().message);
  return std::unique_ptr<drivers::FrameSource>(
      std::make_unique<drivers::v4l2::V4l2Capture>(backends.v4l2 ? backends.v4l2 : drivers::v4l2::linuxV4l2Io(), cfg));
}

Result<std::unique_ptr<drivers::ImuSource>> openImu(const board::BoardConfig& board, LiveHardware& hw) {
  const board::ImuConfig& c = board.imu;
  if (!c.present()) return makeError(board.sourceName + ": the board has no IMU (imu.chip = \"none\")");
  const std::string where = board.sourceName + ": imu (" + c.chip + " on " + c.bus + ")";
  LiveHardware h;
  h.clock = std::make_unique<drivers::MonotonicClock>();
  auto raw = drivers::LinuxI2cBus::open(drivers::LinuxI2cOptions{c.bus, 20});
  if (!raw) return makeError(where + ": " + raw.error().message);
  h.rawBus = std::move(*raw);
  h.bus = std::make_unique<drivers::RetryingI2cBus>(*h.rawBus, *h.clock);
  const Mat3 axes = c.R_device_chip();
  if (c.chip == "icm20948") {
    drivers::Icm20948Config cfg;
    cfg.address = static_cast<std::uint16_t>(c.address);
    cfg.accelRange_g = static_cast<int>(std::lround(c.accelRange_g));
    cfg.gyroRange_dps = static_cast<int>(std::lround(c.gyroRange_dps));
    cfg.sampleRate_Hz = c.rate_hz;
    cfg.magEnabled = c.magnetometer.has_value();
    cfg.axisMap = axes;
    auto dev = drivers::Icm20948::open(*h.bus, *h.clock, cfg);
    if (!dev) return makeError(where + ": " + dev.error().message);
    h.imu = std::move(*dev);
  } else if (c.chip == "lsm6dsox") {
    drivers::Lsm6dsoxLis3mdlConfig cfg;
    cfg.imuAddress = static_cast<std::uint16_t>(c.address);
    cfg.accelRange_g = static_cast<int>(std::lround(c.accelRange_g));
    cfg.gyroRange_dps = static_cast<int>(std::lround(c.gyroRange_dps));
    cfg.sampleRate_Hz = c.rate_hz;
    cfg.magEnabled = c.magnetometer.has_value();
    if (c.magnetometer) {
      cfg.magAddress = static_cast<std::uint16_t>(c.magnetometer->address);
      cfg.magAxisMap = c.T_device_imu.linear() * c.magnetometer->axes.matrix();
    }
    cfg.imuAxisMap = axes;
    auto dev = drivers::Lsm6dsoxLis3mdl::open(*h.bus, *h.clock, cfg);
    if (!dev) return makeError(where + ": " + dev.error().message);
    h.imu = std::move(*dev);
  } else {
    return makeError(where + ": chip '" + c.chip + "' has no driver (icm20948, lsm6dsox)");
  }
  // Poll at 4× the output rate: a sample waits at most a quarter period for its read.
  const auto poll = std::chrono::microseconds(static_cast<std::int64_t>(1e6 / (4 * std::max(1.0, c.rate_hz))));
  auto src = std::make_unique<drivers::LiveImuSource>(*h.imu, *h.clock, poll);
  hw = std::move(h);
  return std::unique_ptr<drivers::ImuSource>(std::move(src));
}

}  // namespace facelight::daemon
