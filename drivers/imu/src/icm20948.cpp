#include "facelight/drivers/icm20948.hpp"

#include <array>
#include <cmath>

#include "facelight/core/motion_truth.hpp"
#include "facelight/drivers/icm20948_registers.hpp"

namespace facelight::drivers {

namespace reg = icm20948;
namespace mag = ak09916;

namespace {

int rangeIndex(int value, std::initializer_list<int> allowed) {
  int i = 0;
  for (int a : allowed) {
    if (a == value) return i;
    ++i;
  }
  return -1;
}

std::uint8_t magMode(int rate_Hz) {
  switch (rate_Hz) {
    case 10: return mag::kModeContinuous10Hz;
    case 20: return mag::kModeContinuous20Hz;
    case 50: return mag::kModeContinuous50Hz;
    default: return mag::kModeContinuous100Hz;
  }
}

}  // namespace

Status validate(const Icm20948Config& c) {
  const std::string who = "ICM-20948 config";
  if (c.address != reg::kAddressLow && c.address != reg::kAddressHigh) {
    return makeError(who + ": address must be 0x68 or 0x69, got " + hexByte(c.address));
  }
  if (rangeIndex(c.accelRange_g, {2, 4, 8, 16}) < 0) {
    return makeError(who + ": accelRange_g must be 2, 4, 8 or 16, got " + std::to_string(c.accelRange_g));
  }
  if (rangeIndex(c.gyroRange_dps, {250, 500, 1000, 2000}) < 0) {
    return makeError(who + ": gyroRange_dps must be 250, 500, 1000 or 2000, got " + std::to_string(c.gyroRange_dps));
  }
  if (!(c.sampleRate_Hz >= reg::kGyroBaseRate_Hz / 256.0 && c.sampleRate_Hz <= reg::kGyroBaseRate_Hz)) {
    return makeError(who + ": sampleRate_Hz must be in [4.3, 1100], got " + std::to_string(c.sampleRate_Hz));
  }
  if (c.accelDlpf < 0 || c.accelDlpf > 7 || c.gyroDlpf < 0 || c.gyroDlpf > 7) {
    return makeError(who + ": accelDlpf and gyroDlpf must be 0..7");
  }
  if (rangeIndex(c.magRate_Hz, {10, 20, 50, 100}) < 0) {
    return makeError(who + ": magRate_Hz must be 10, 20, 50 or 100, got " + std::to_string(c.magRate_Hz));
  }
  if (c.stuckLimit < 0) return makeError(who + ": stuckLimit must be >= 0");
  return validateAxisMap(c.axisMap, who);
}

Icm20948::Icm20948(I2cBus& bus, Clock& clock, const Icm20948Config& config)
    : bus_(bus), clock_(clock), config_(config), stuck_(config.stuckLimit) {}

Result<std::unique_ptr<Icm20948>> Icm20948::open(I2cBus& bus, Clock& clock, const Icm20948Config& config) {
  if (Status s = validate(config); !s) return s.error();
  std::unique_ptr<Icm20948> dev(new Icm20948(bus, clock, config));
  if (Status s = dev->init(); !s) return s.error();
  return dev;
}

Error Icm20948::fail(const std::string& what, const Error& cause) const {
  return makeError("ICM-20948 @" + hexByte(config_.address) + " on " + bus_.name() + ": " + what + ": " +
                   cause.message);
}

Status Icm20948::selectBank(std::uint8_t bank) {
  if (currentBank_ == bank) return {};
  const I2cStatus s = writeRegister(bus_, config_.address, reg::REG_BANK_SEL, static_cast<std::uint8_t>(bank << 4));
  if (!s) {
    currentBank_ = -1;
    return fail("select bank " + std::to_string(bank), s.error());
  }
  currentBank_ = bank;
  return {};
}

Result<std::uint8_t> Icm20948::read(std::uint8_t bank, std::uint8_t r) {
  if (Status s = selectBank(bank); !s) return s.error();
  auto v = readRegister(bus_, config_.address, r);
  if (!v) {
    currentBank_ = -1;
    return fail("read " + hexByte(r), v.error());
  }
  return v;
}

Status Icm20948::write(std::uint8_t bank, std::uint8_t r, std::uint8_t value, bool verify) {
  if (Status s = selectBank(bank); !s) return s;
  if (const I2cStatus s = writeRegister(bus_, config_.address, r, value); !s) {
    currentBank_ = -1;
    return fail("write " + hexByte(r), s.error());
  }
  if (!verify) return {};
  auto back = read(bank, r);
  if (!back) return back.error();
  if (*back != value) {
    return makeError("ICM-20948 @" + hexByte(config_.address) + " on " + bus_.name() + ": bank " +
                     std::to_string(bank) + " register " + hexByte(r) + " reads back " + hexByte(*back) +
                     " after writing " + hexByte(value));
  }
  return {};
}

Status Icm20948::init() {
  // Identity first: a wrong part must not be reset or reconfigured.
  currentBank_ = -1;
  auto who = read(0, reg::WHO_AM_I);
  if (!who) return who.error();
  if (*who != reg::kWhoAmIValue) {
    return makeError("ICM-20948 @" + hexByte(config_.address) + " on " + bus_.name() + ": WHO_AM_I is " +
                     hexByte(*who) + ", expected 0xea (wrong part or address?)");
  }
  // Reset; DEVICE_RESET self-clears and the bank select returns to 0.
  if (Status s = write(0, reg::PWR_MGMT_1, reg::PWR_DEVICE_RESET, false); !s) return s;
  currentBank_ = -1;
  const Timestamp resetStart = clock_.now();
  for (;;) {
    clock_.sleepFor(std::chrono::milliseconds(1));
    auto p = readRegister(bus_, config_.address, reg::PWR_MGMT_1);  // bank 0 after reset
    if (p && (*p & reg::PWR_DEVICE_RESET) == 0) break;
    if (clock_.now() - resetStart > config_.resetWait) {
      return makeError(
          "ICM-20948 @" + hexByte(config_.address) + " on " + bus_.name() + ": DEVICE_RESET did not complete within " +
          std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(config_.resetWait).count()) + " ms" +
          (p ? "" : " (" + p.error().message + ")"));
    }
  }
  currentBank_ = 0;
  // Wake with the auto-selected PLL clock, all axes on.
  if (Status s = write(0, reg::PWR_MGMT_1, reg::PWR_CLKSEL_AUTO, true); !s) return s;
  if (Status s = write(0, reg::PWR_MGMT_2, 0x00, true); !s) return s;

  const int accelFs = rangeIndex(config_.accelRange_g, {2, 4, 8, 16});
  const int gyroFs = rangeIndex(config_.gyroRange_dps, {250, 500, 1000, 2000});
  const int gyroDiv =
      std::clamp(static_cast<int>(std::lround(reg::kGyroBaseRate_Hz / config_.sampleRate_Hz)) - 1, 0, 255);
  const int accelDiv =
      std::clamp(static_cast<int>(std::lround(reg::kAccelBaseRate_Hz / config_.sampleRate_Hz)) - 1, 0, 4095);
  if (Status s = write(2, reg::GYRO_SMPLRT_DIV, static_cast<std::uint8_t>(gyroDiv), true); !s) return s;
  if (Status s = write(2, reg::GYRO_CONFIG_1, static_cast<std::uint8_t>(config_.gyroDlpf << 3 | gyroFs << 1 | 1), true);
      !s) {
    return s;
  }
  if (Status s = write(2, reg::ACCEL_SMPLRT_DIV_1, static_cast<std::uint8_t>(accelDiv >> 8), true); !s) return s;
  if (Status s = write(2, reg::ACCEL_SMPLRT_DIV_2, static_cast<std::uint8_t>(accelDiv & 0xff), true); !s) return s;
  if (Status s =
          write(2, reg::ACCEL_CONFIG, static_cast<std::uint8_t>(config_.accelDlpf << 3 | accelFs << 1 | 1), true);
      !s) {
    return s;
  }
  // Data-ready status for RAW_DATA_0; the AK09916 is reached through the bypass switch (I2C master off).
  if (Status s = write(0, reg::USER_CTRL, 0x00, true); !s) return s;
  if (Status s = write(0, reg::INT_PIN_CFG, reg::INT_BYPASS_EN, true); !s) return s;
  if (Status s = write(0, reg::INT_ENABLE_1, reg::RAW_DATA_0_RDY, true); !s) return s;

  accelScale_ = kStandardGravity_mps2 / reg::kAccelLsbPerG[accelFs];
  gyroScale_ = degToRad(1.0) / reg::kGyroLsbPerDps[gyroFs];
  info_.name = "ICM-20948 @" + hexByte(config_.address) + " on " + bus_.name();
  info_.accelRange_mps2 = config_.accelRange_g * kStandardGravity_mps2;
  info_.gyroRange_radps = degToRad(config_.gyroRange_dps);
  info_.accelGyroRate_Hz = reg::kGyroBaseRate_Hz / (1 + gyroDiv);

  if (config_.magEnabled) {
    const auto magFail = [&](const std::string& what, const std::string& why) {
      return makeError("AK09916 @0x0c (via ICM-20948 bypass) on " + bus_.name() + ": " + what + ": " + why);
    };
    auto w1 = readRegister(bus_, mag::kAddress, mag::WIA1);
    if (!w1) return magFail("read WIA1", w1.error().message);
    auto w2 = readRegister(bus_, mag::kAddress, mag::WIA2);
    if (!w2) return magFail("read WIA2", w2.error().message);
    if (*w1 != mag::kWia1Value || *w2 != mag::kWia2Value) {
      return magFail("identity", "WIA1/WIA2 read " + hexByte(*w1) + "/" + hexByte(*w2) + ", expected 0x48/0x09");
    }
    if (const I2cStatus s = writeRegister(bus_, mag::kAddress, mag::CNTL3, 0x01); !s) {
      return magFail("soft reset", s.error().message);
    }
    clock_.sleepFor(std::chrono::milliseconds(1));
    const std::uint8_t mode = magMode(config_.magRate_Hz);
    if (const I2cStatus s = writeRegister(bus_, mag::kAddress, mag::CNTL2, mode); !s) {
      return magFail("set mode", s.error().message);
    }
    auto back = readRegister(bus_, mag::kAddress, mag::CNTL2);
    if (!back) return magFail("read back CNTL2", back.error().message);
    if (*back != mode) return magFail("read back CNTL2", "got " + hexByte(*back) + ", wrote " + hexByte(mode));
    info_.magRange_uT = mag::kRange_uT;
    info_.magRate_Hz = config_.magRate_Hz;
  }
  return {};
}

Result<std::optional<ImuSample>> Icm20948::poll() {
  const Timestamp stamp = clock_.now();
  auto status = read(0, reg::INT_STATUS_1);
  if (!status) return status.error();
  if ((*status & reg::RAW_DATA_0_RDY) == 0) return std::optional<ImuSample>{};

  std::array<std::uint8_t, reg::kDataBytes> raw{};
  if (const I2cStatus s = readRegisters(bus_, config_.address, reg::ACCEL_XOUT_H, raw); !s) {
    currentBank_ = -1;
    return fail("read data", s.error());
  }
  if (stuck_.update(raw.data(), raw.size())) {
    return makeError(info_.name + ": output frozen (" + std::to_string(config_.stuckLimit) +
                     " identical raw frames in a row)");
  }
  const Mat3& map = config_.axisMap;
  ImuSample s;
  s.stamp = stamp;
  std::array<std::int16_t, 6> v{};
  for (int i = 0; i < 6; ++i) v[i] = be16(&raw[2 * i]);
  s.accel_mps2 = map * Vec3(v[0], v[1], v[2]) * accelScale_;
  s.gyro_radps = map * Vec3(v[3], v[4], v[5]) * gyroScale_;
  s.accelSaturated = atFullScale(v[0]) || atFullScale(v[1]) || atFullScale(v[2]);
  s.gyroSaturated = atFullScale(v[3]) || atFullScale(v[4]) || atFullScale(v[5]);
  s.temperature_C = be16(&raw[12]) / reg::kTempLsbPerC + reg::kTempOffsetC;
  s.hasAccel = s.hasGyro = true;

  if (config_.magEnabled) {
    std::array<std::uint8_t, mag::kStatusToSt2Bytes> m{};
    if (const I2cStatus st = readRegisters(bus_, mag::kAddress, mag::ST1, m); !st) {
      return makeError("AK09916 @0x0c on " + bus_.name() + ": read data: " + st.error().message);
    }
    const bool ready = (m[0] & mag::ST1_DRDY) != 0;
    const bool overflow = (m[8] & mag::ST2_HOFL) != 0;
    if (ready && !overflow) {
      // AK09916 -> ICM axes: x, -y, -z (DS-000189 §11).
      const Vec3 chip(le16(&m[1]), -static_cast<double>(le16(&m[3])), -static_cast<double>(le16(&m[5])));
      s.mag_uT = map * chip * mag::kUtPerLsb;
      s.hasMag = true;
    }
  }
  return std::optional<ImuSample>{s};
}

}  // namespace facelight::drivers
