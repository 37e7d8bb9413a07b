#pragma once
// Driver for the TDK ICM-20948 (accel + gyro) with its AK09916 magnetometer reached through the ICM's I2C bypass
// switch (INT_PIN_CFG.BYPASS_EN), so both are read over the host bus. Registers: icm20948_registers.hpp.
// The AK09916 axes are not the ICM's: DS-000189 §11 (orientation of axes) shows the magnetometer with X along
// the accelerometer's X and Y, Z reversed; the driver maps them into the ICM frame before the board's axis map.
// Thread safety: one thread at a time.
#include <cstdint>
#include <memory>

#include "facelight/drivers/i2c_bus.hpp"
#include "facelight/drivers/imu_device.hpp"

namespace facelight::drivers {

struct Icm20948Config {
  std::uint16_t address = 0x68;
  int accelRange_g = 4;        ///< 2, 4, 8 or 16
  int gyroRange_dps = 1000;    ///< 250, 500, 1000 or 2000
  double sampleRate_Hz = 225;  ///< accel and gyro output rate; rounded to the nearest divider (4.4 .. 1100 Hz)
  int accelDlpf = 3;           ///< ACCEL_DLPFCFG 0..7 (3: ~50 Hz 3-dB bandwidth)
  int gyroDlpf = 3;            ///< GYRO_DLPFCFG 0..7 (3: ~51 Hz)
  bool magEnabled = true;
  int magRate_Hz = 100;                   ///< 10, 20, 50 or 100 (AK09916 continuous modes)
  AxisMap axisMap = AxisMap::Identity();  ///< ICM chip axes -> device axes
  int stuckLimit = 200;                   ///< identical raw frames in a row that count as frozen output (0: off)
  Duration resetWait = std::chrono::milliseconds(100);  ///< DEVICE_RESET completion budget
};

[[nodiscard]] Status validate(const Icm20948Config& c);

class Icm20948 final : public ImuDevice {
 public:
  /// Checks identities, resets and configures both chips and reads the configuration back.
  /// `bus` and `clock` are borrowed and must outlive the driver.
  [[nodiscard]] static Result<std::unique_ptr<Icm20948>> open(I2cBus& bus, Clock& clock, const Icm20948Config& config);
  [[nodiscard]] Result<std::optional<ImuSample>> poll() override;
  [[nodiscard]] const ImuDeviceInfo& info() const override { return info_; }

 private:
  Icm20948(I2cBus& bus, Clock& clock, const Icm20948Config& config);
  Status init();
  Status selectBank(std::uint8_t bank);
  Status write(std::uint8_t bank, std::uint8_t reg, std::uint8_t value, bool verify);
  Result<std::uint8_t> read(std::uint8_t bank, std::uint8_t reg);
  Error fail(const std::string& what, const Error& cause) const;

  I2cBus& bus_;
  Clock& clock_;
  Icm20948Config config_;
  ImuDeviceInfo info_;
  int currentBank_ = -1;   ///< -1: unknown (after a bus error, re-select)
  double accelScale_ = 0;  ///< m/s^2 per LSB
  double gyroScale_ = 0;   ///< rad/s per LSB
  StuckDetector stuck_;
};

}  // namespace facelight::drivers
