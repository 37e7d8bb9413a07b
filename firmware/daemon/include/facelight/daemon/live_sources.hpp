#pragma once
// The unit's own hardware as the daemon's sources, opened from its board file: the cameras through V4L2
// (drivers/v4l2) and the IMU chip on its I2C bus (drivers/i2c + drivers/imu, retried with back-off), polled by
// LiveImuSource. Every failure names the board file, the device node and the reason; nothing is half-opened.
//
// Threads: built on the supervisor thread; afterwards each source belongs to its worker (see daemon.hpp).
#include <memory>

#include "facelight/board/board_config.hpp"
#include "facelight/daemon/daemon.hpp"
#include "facelight/drivers/clock.hpp"
#include "facelight/drivers/i2c_bus.hpp"
#include "facelight/drivers/imu_device.hpp"

namespace facelight::daemon {

/// Owns what the live sources borrow (bus, clock, chip driver): it must outlive the Daemon that uses them.
struct LiveHardware {
  std::unique_ptr<drivers::Clock> clock;
  std::unique_ptr<drivers::I2cBus> rawBus;
  std::unique_ptr<drivers::I2cBus> bus;  ///< rawBus with the retry policy
  std::unique_ptr<drivers::ImuDevice> imu;
};

enum class CameraSide { Front, Back };
/// The front or back camera of `board` as a V4L2 capture (not started: Daemon::start starts it).
[[nodiscard]] Result<std::unique_ptr<drivers::FrameSource>> openCamera(const board::BoardConfig& board,
                                                                       CameraSide side);

/// The IMU of `board`: bus opened, chip identified and configured. `hw` receives the owned parts; the returned
/// source borrows them.
[[nodiscard]] Result<std::unique_ptr<drivers::ImuSource>> openImu(const board::BoardConfig& board, LiveHardware& hw);

}  // namespace facelight::daemon
