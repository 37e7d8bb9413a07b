#pragma once
// The unit's own hardware as the daemon's sources, opened from its board file: each camera through its `driver`,
// V4L2 (drivers/v4l2: UVC webcams) or libcamera (drivers/libcamera: CSI sensors through the ISP), and the IMU chip on
// its I2C bus (drivers/i2c + drivers/imu, retried with back-off), polled by LiveImuSource. Every failure names the
// board file, the device node and the reason; nothing is half-opened.
//
// Threads: built on the supervisor thread; afterwards each source belongs to its worker (see daemon.hpp).
#include <memory>

#include "facelight/board/board_config.hpp"
#include "facelight/daemon/daemon.hpp"
#include "facelight/drivers/clock.hpp"
#include "facelight/drivers/i2c_bus.hpp"
#include "facelight/drivers/imu_device.hpp"

namespace facelight::drivers::v4l2 {
class V4l2Io;
}
namespace facelight::drivers::libcam {
class CameraBackend;
}

namespace facelight::daemon {

/// Owns what the live sources borrow (bus, clock, chip driver): it must outlive the Daemon that uses them.
struct LiveHardware {
  std::unique_ptr<drivers::Clock> clock;
  std::unique_ptr<drivers::I2cBus> rawBus;
  std::unique_ptr<drivers::I2cBus> bus;  ///< rawBus with the retry policy
  std::unique_ptr<drivers::ImuDevice> imu;
};

enum class CameraSide { Front, Back };

/// The seams the cameras open through; null: the kernel's V4L2 calls and libcamera itself. Tests (and
/// facelightd --check-board's tests) put the fake V4L2 device or the fake libcamera here.
struct CameraBackends {
  std::shared_ptr<drivers::v4l2::V4l2Io> v4l2;
  std::shared_ptr<drivers::libcam::CameraBackend> libcamera;
};

/// The front or back camera of `board` through its driver (not started: Daemon::start starts it).
[[nodiscard]] Result<std::unique_ptr<drivers::FrameSource>> openCamera(const board::BoardConfig& board, CameraSide side,
                                                                       const CameraBackends& backends = {});

/// The IMU of `board`: bus opened, chip identified and configured. `hw` receives the owned parts; the returned
/// source borrows them.
[[nodiscard]] Result<std::unique_ptr<drivers::ImuSource>> openImu(const board::BoardConfig& board, LiveHardware& hw);

}  // namespace facelight::daemon
