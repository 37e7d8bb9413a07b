#pragma once
// Register-level simulators of the ICM-20948 (+ AK09916 behind its bypass switch), the LSM6DSOX and the LIS3MDL,
// attached to a SimI2cBus. They sample a SensorScene (ground-truth motion plus a sensor error model) at the
// configured output data rate on the simulated clock, quantise to the configured full scale (clipping at the
// int16 limits, as the chips do), raise data-ready flags, and follow each chip's reset, bank-select,
// auto-increment and power-mode rules closely enough that the real drivers run unchanged.
// Not modelled: the digital low-pass filters (samples are instantaneous), FIFOs, interrupts pins, self-test.
// Fault injection beyond the bus's: setStuck() freezes the output registers (data-ready keeps toggling).
#include <array>
#include <cstdint>
#include <optional>

#include "facelight/core/motion_truth.hpp"
#include "facelight/drivers/clock.hpp"
#include "facelight/drivers/imu_device.hpp"
#include "facelight/drivers/sim_i2c_bus.hpp"

namespace facelight::drivers {

/// Ticks of an output data rate on the simulated clock, counted from when the sensor was enabled.
class SimSampleClock {
 public:
  void start(Timestamp t, double rate_Hz) {
    start_ = t;
    rate_Hz_ = rate_Hz;
  }
  void stop() { rate_Hz_ = 0; }
  [[nodiscard]] bool running() const { return rate_Hz_ > 0; }
  /// Index of the latest completed sample at time t (-1 before the first).
  [[nodiscard]] std::int64_t tick(Timestamp t) const;
  [[nodiscard]] Timestamp tickTime(std::int64_t k) const;

 private:
  Timestamp start_{};
  double rate_Hz_ = 0;
};

/// Common behaviour of the sims: a scene, a clock, a chip-to-device axis map, stuck-output injection.
class SimSensorBase {
 public:
  SimSensorBase(const SensorScene& scene, ManualClock& clock, const AxisMap& chipToDevice)
      : scene_(scene), clock_(clock), deviceToChip_(chipToDevice.transpose()) {}
  void setStuck(bool stuck) { stuck_ = stuck; }
  [[nodiscard]] std::uint64_t samplesProduced() const { return samples_; }

 protected:
  [[nodiscard]] Vec3 toChip(const Vec3& device) const { return deviceToChip_ * device; }
  /// Latches the newest completed sample of odr_ if it is newer than latched_ (sets `fresh`), and returns the
  /// scene at its time — or nullopt when nothing is new or the output is stuck.
  [[nodiscard]] std::optional<SensorTruth> latchNewSample(bool& fresh);
  const SensorScene& scene_;
  ManualClock& clock_;
  Mat3 deviceToChip_;
  bool stuck_ = false;
  std::uint64_t samples_ = 0;
  SimSampleClock odr_;
  std::int64_t latched_ = -1;  ///< tick in the output registers
};

class SimIcm20948;

/// The AK09916 inside the ICM-20948 package, visible on the host bus only while BYPASS_EN is set.
class SimAk09916 final : public SimRegisterDevice, public SimSensorBase {
 public:
  SimAk09916(const SensorScene& scene, ManualClock& clock, const AxisMap& chipToDevice, const SimIcm20948& host)
      : SimSensorBase(scene, clock, chipToDevice), host_(host) {}
  [[nodiscard]] bool present() const override;

 protected:
  [[nodiscard]] std::uint8_t readRegister(std::uint8_t reg) override;
  void writeRegister(std::uint8_t reg, std::uint8_t value) override;
  void beginRead() override;

 private:
  void refresh();
  const SimIcm20948& host_;
  std::uint8_t mode_ = 0;
  std::int64_t consumed_ = -1;  ///< tick released by the last ST2 read
  std::array<std::uint8_t, 6> data_{};
  bool overflow_ = false;
  bool overrun_ = false;
};

class SimIcm20948 final : public SimRegisterDevice, public SimSensorBase {
 public:
  /// `chipToDevice` as the board's axis map (the same one the driver is configured with).
  SimIcm20948(const SensorScene& scene, ManualClock& clock, const AxisMap& chipToDevice = AxisMap::Identity());
  /// Attach the ICM at `address` and its magnetometer at 0x0C.
  void attachTo(SimI2cBus& bus, std::uint16_t address = 0x68);
  [[nodiscard]] bool bypassEnabled() const { return (banks_[0][0x0F] & 0x02) != 0; }
  [[nodiscard]] SimAk09916& magnetometer() { return mag_; }
  /// Override WHO_AM_I (to test identity checks).
  void setWhoAmI(std::uint8_t v) { whoAmI_ = v; }
  [[nodiscard]] bool present() const override;

 protected:
  [[nodiscard]] std::uint8_t readRegister(std::uint8_t reg) override;
  void writeRegister(std::uint8_t reg, std::uint8_t value) override;
  void beginRead() override;

 private:
  void reset();
  void reconfigure();
  void refresh();
  std::array<std::array<std::uint8_t, 128>, 4> banks_{};
  int bank_ = 0;
  std::uint8_t whoAmI_ = 0xEA;
  Timestamp resetUntil_{};  ///< NACKs until then after DEVICE_RESET
  bool dataReady_ = false;
  SimAk09916 mag_;
};

class SimLsm6dsox final : public SimRegisterDevice, public SimSensorBase {
 public:
  SimLsm6dsox(const SensorScene& scene, ManualClock& clock, const AxisMap& chipToDevice = AxisMap::Identity());
  void setWhoAmI(std::uint8_t v) { regs_[0x0F] = v; }

 protected:
  [[nodiscard]] std::uint8_t readRegister(std::uint8_t reg) override;
  void writeRegister(std::uint8_t reg, std::uint8_t value) override;
  void beginRead() override;
  [[nodiscard]] std::uint8_t nextRegister(std::uint8_t reg) const override;

 private:
  void reset();
  void refresh();
  std::array<std::uint8_t, 128> regs_{};
  bool ready_ = false;
  Timestamp resetUntil_{};
};

class SimLis3mdl final : public SimRegisterDevice, public SimSensorBase {
 public:
  SimLis3mdl(const SensorScene& scene, ManualClock& clock, const AxisMap& chipToDevice = AxisMap::Identity());

 protected:
  [[nodiscard]] std::uint8_t readRegister(std::uint8_t reg) override;
  void writeRegister(std::uint8_t reg, std::uint8_t value) override;
  void beginRead() override;
  [[nodiscard]] std::uint8_t decodePointer(std::uint8_t pointer) override;
  [[nodiscard]] std::uint8_t nextRegister(std::uint8_t reg) const override;

 private:
  void reset();
  void reconfigure();
  void refresh();
  std::array<std::uint8_t, 64> regs_{};
  bool autoIncrement_ = false;
  bool ready_ = false;
};

/// Quantise a physical value to an int16 count at `unitsPerLsb`, clipping like an ADC at full scale.
[[nodiscard]] std::int16_t quantise(double value, double unitsPerLsb);

}  // namespace facelight::drivers
