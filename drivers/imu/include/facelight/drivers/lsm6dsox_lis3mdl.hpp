#pragma once
// Driver for the ST pair LSM6DSOX (accel + gyro) + LIS3MDL (magnetometer), two chips on the host bus, presented
// as one ImuDevice. Registers: lsm6dsox_registers.hpp. Each chip has its own axis map (the board places them).
// Thread safety: one thread at a time.
#include <memory>

#include "facelight/drivers/i2c_bus.hpp"
#include "facelight/drivers/imu_device.hpp"

namespace facelight::drivers {

struct Lsm6dsoxLis3mdlConfig {
  std::uint16_t imuAddress = 0x6A;
  std::uint16_t magAddress = 0x1C;
  int accelRange_g = 4;        ///< 2, 4, 8, 16
  int gyroRange_dps = 1000;    ///< 250, 500, 1000, 2000
  double sampleRate_Hz = 208;  ///< accel/gyro ODR: the smallest table rate >= this (12.5 .. 6667 Hz)
  bool accelLpf2 = true;       ///< second accel low-pass (CTRL1_XL.LPF2_XL_EN) at ODR/10 (CTRL8_XL.HPCF_XL=001)
  int gyroLpf1Ftype = 0;       ///< CTRL6_C.FTYPE 0..7 when LPF1 is selected (-1: LPF1 off)
  bool magEnabled = true;
  int magRange_gauss = 4;  ///< 4, 8, 12, 16
  double magRate_Hz = 80;  ///< one of the DO rates, or 155 (ultra-high-performance FAST_ODR)
  AxisMap imuAxisMap = AxisMap::Identity();
  AxisMap magAxisMap = AxisMap::Identity();
  int stuckLimit = 200;
  Duration resetWait = std::chrono::milliseconds(50);
};

[[nodiscard]] Status validate(const Lsm6dsoxLis3mdlConfig& c);

class Lsm6dsoxLis3mdl final : public ImuDevice {
 public:
  [[nodiscard]] static Result<std::unique_ptr<Lsm6dsoxLis3mdl>> open(I2cBus& bus, Clock& clock,
                                                                     const Lsm6dsoxLis3mdlConfig& config);
  [[nodiscard]] Result<std::optional<ImuSample>> poll() override;
  [[nodiscard]] const ImuDeviceInfo& info() const override { return info_; }

 private:
  Lsm6dsoxLis3mdl(I2cBus& bus, Clock& clock, const Lsm6dsoxLis3mdlConfig& c)
      : bus_(bus), clock_(clock), config_(c), stuck_(c.stuckLimit) {}
  Status init();
  Status writeChecked(std::uint16_t address, const char* chip, std::uint8_t reg, std::uint8_t value);

  I2cBus& bus_;
  Clock& clock_;
  Lsm6dsoxLis3mdlConfig config_;
  ImuDeviceInfo info_;
  double accelScale_ = 0;
  double gyroScale_ = 0;
  double magScale_ = 0;
  StuckDetector stuck_;
};

}  // namespace facelight::drivers
