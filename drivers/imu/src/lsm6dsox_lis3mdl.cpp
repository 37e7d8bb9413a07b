#include "facelight/drivers/lsm6dsox_lis3mdl.hpp"

#include <array>
#include <cmath>

#include "facelight/core/motion_truth.hpp"
#include "facelight/drivers/lsm6dsox_registers.hpp"

namespace facelight::drivers {

namespace xg = lsm6dsox;
namespace mg = lis3mdl;

namespace {

template <std::size_t N>
int codeFor(int value, const int (&table)[N]) {
  for (std::size_t i = 0; i < N; ++i) {
    if (table[i] == value) return static_cast<int>(i);
  }
  return -1;
}

int odrCode(double rate_Hz) {
  for (int i = 1; i <= 10; ++i) {
    if (xg::kOdr_Hz[i] >= rate_Hz * 0.999) return i;
  }
  return -1;
}

/// DO code, or 8 for the ultra-high-performance FAST_ODR (155 Hz); -1 when not a supported rate.
int magRateCode(double rate_Hz) {
  if (std::abs(rate_Hz - mg::kFastOdr_Hz[3]) < 1e-9) return 8;
  for (int i = 0; i < 8; ++i) {
    if (std::abs(mg::kDo_Hz[i] - rate_Hz) < 1e-9) return i;
  }
  return -1;
}

}  // namespace

Status validate(const Lsm6dsoxLis3mdlConfig& c) {
  const std::string who = "LSM6DSOX+LIS3MDL config";
  if (c.imuAddress != xg::kAddressLow && c.imuAddress != xg::kAddressHigh) {
    return makeError(who + ": imuAddress must be 0x6a or 0x6b, got " + hexByte(c.imuAddress));
  }
  if (c.magAddress != mg::kAddressLow && c.magAddress != mg::kAddressHigh) {
    return makeError(who + ": magAddress must be 0x1c or 0x1e, got " + hexByte(c.magAddress));
  }
  if (codeFor(c.accelRange_g, xg::kAccelRangeForCode) < 0) {
    return makeError(who + ": accelRange_g must be 2, 4, 8 or 16, got " + std::to_string(c.accelRange_g));
  }
  if (codeFor(c.gyroRange_dps, xg::kGyroRangeForCode) < 0) {
    return makeError(who + ": gyroRange_dps must be 250, 500, 1000 or 2000, got " + std::to_string(c.gyroRange_dps));
  }
  if (!(c.sampleRate_Hz > 0) || odrCode(c.sampleRate_Hz) < 0) {
    return makeError(who + ": sampleRate_Hz must be in (0, 6667], got " + std::to_string(c.sampleRate_Hz));
  }
  if (c.gyroLpf1Ftype < -1 || c.gyroLpf1Ftype > 7) return makeError(who + ": gyroLpf1Ftype must be -1..7");
  if (codeFor(c.magRange_gauss, mg::kRangeGaussForCode) < 0) {
    return makeError(who + ": magRange_gauss must be 4, 8, 12 or 16, got " + std::to_string(c.magRange_gauss));
  }
  if (magRateCode(c.magRate_Hz) < 0) {
    return makeError(who + ": magRate_Hz must be 0.625, 1.25, 2.5, 5, 10, 20, 40, 80 or 155, got " +
                     std::to_string(c.magRate_Hz));
  }
  if (c.stuckLimit < 0) return makeError(who + ": stuckLimit must be >= 0");
  if (Status s = validateAxisMap(c.imuAxisMap, who + " imuAxisMap"); !s) return s;
  return validateAxisMap(c.magAxisMap, who + " magAxisMap");
}

Result<std::unique_ptr<Lsm6dsoxLis3mdl>> Lsm6dsoxLis3mdl::open(I2cBus& bus, Clock& clock,
                                                               const Lsm6dsoxLis3mdlConfig& config) {
  if (Status s = validate(config); !s) return s.error();
  std::unique_ptr<Lsm6dsoxLis3mdl> dev(new Lsm6dsoxLis3mdl(bus, clock, config));
  if (Status s = dev->init(); !s) return s.error();
  return dev;
}

Status Lsm6dsoxLis3mdl::writeChecked(std::uint16_t address, const char* chip, std::uint8_t r, std::uint8_t value) {
  const std::string who = std::string(chip) + " @" + hexByte(address) + " on " + bus_.name();
  if (const I2cStatus s = writeRegister(bus_, address, r, value); !s) {
    return makeError(who + ": write " + hexByte(r) + ": " + s.error().message);
  }
  auto back = readRegister(bus_, address, r);
  if (!back) return makeError(who + ": read back " + hexByte(r) + ": " + back.error().message);
  if (*back != value) {
    return makeError(who + ": register " + hexByte(r) + " reads back " + hexByte(*back) + " after writing " +
                     hexByte(value));
  }
  return {};
}

Status Lsm6dsoxLis3mdl::init() {
  const std::string xgName = "LSM6DSOX @" + hexByte(config_.imuAddress) + " on " + bus_.name();
  auto who = readRegister(bus_, config_.imuAddress, xg::WHO_AM_I);
  if (!who) return makeError(xgName + ": read WHO_AM_I: " + who.error().message);
  if (*who != xg::kWhoAmIValue) {
    return makeError(xgName + ": WHO_AM_I is " + hexByte(*who) + ", expected 0x6c (wrong part or address?)");
  }
  if (const I2cStatus s = writeRegister(bus_, config_.imuAddress, xg::CTRL3_C, xg::CTRL3_SW_RESET); !s) {
    return makeError(xgName + ": software reset: " + s.error().message);
  }
  const Timestamp start = clock_.now();
  for (;;) {
    clock_.sleepFor(std::chrono::microseconds(100));
    auto c3 = readRegister(bus_, config_.imuAddress, xg::CTRL3_C);
    if (c3 && (*c3 & xg::CTRL3_SW_RESET) == 0) break;
    if (clock_.now() - start > config_.resetWait) return makeError(xgName + ": SW_RESET did not complete");
  }
  const int fsXl = codeFor(config_.accelRange_g, xg::kAccelRangeForCode);
  const int fsG = codeFor(config_.gyroRange_dps, xg::kGyroRangeForCode);
  const int odr = odrCode(config_.sampleRate_Hz);
  // Block data update: a burst never mixes halves of two samples; auto-increment for bursts.
  if (Status s = writeChecked(config_.imuAddress, "LSM6DSOX", xg::CTRL3_C, xg::CTRL3_BDU | xg::CTRL3_IF_INC); !s) {
    return s;
  }
  if (config_.gyroLpf1Ftype >= 0) {
    if (Status s =
            writeChecked(config_.imuAddress, "LSM6DSOX", xg::CTRL6_C, static_cast<std::uint8_t>(config_.gyroLpf1Ftype));
        !s) {
      return s;
    }
    if (Status s = writeChecked(config_.imuAddress, "LSM6DSOX", xg::CTRL4_C, 0x02); !s) return s;
  }
  if (config_.accelLpf2) {
    if (Status s = writeChecked(config_.imuAddress, "LSM6DSOX", xg::CTRL8_XL, 0x20); !s) return s;
  }
  if (Status s = writeChecked(config_.imuAddress, "LSM6DSOX", xg::CTRL1_XL,
                              static_cast<std::uint8_t>(odr << 4 | fsXl << 2 | (config_.accelLpf2 ? 0x02 : 0)));
      !s) {
    return s;
  }
  if (Status s =
          writeChecked(config_.imuAddress, "LSM6DSOX", xg::CTRL2_G, static_cast<std::uint8_t>(odr << 4 | fsG << 2));
      !s) {
    return s;
  }
  accelScale_ = xg::kAccelMgPerLsbForCode[fsXl] * 1e-3 * kStandardGravity_mps2;
  gyroScale_ = degToRad(xg::kGyroMdpsPerLsbForCode[fsG] * 1e-3);
  info_.name = xgName;
  info_.accelRange_mps2 = config_.accelRange_g * kStandardGravity_mps2;
  info_.gyroRange_radps = degToRad(config_.gyroRange_dps);
  info_.accelGyroRate_Hz = xg::kOdr_Hz[odr];

  if (config_.magEnabled) {
    const std::string mgName = "LIS3MDL @" + hexByte(config_.magAddress) + " on " + bus_.name();
    auto mw = readRegister(bus_, config_.magAddress, mg::WHO_AM_I);
    if (!mw) return makeError(mgName + ": read WHO_AM_I: " + mw.error().message);
    if (*mw != mg::kWhoAmIValue) {
      return makeError(mgName + ": WHO_AM_I is " + hexByte(*mw) + ", expected 0x3d (wrong part or address?)");
    }
    if (const I2cStatus s = writeRegister(bus_, config_.magAddress, mg::CTRL_REG2, mg::CTRL2_SOFT_RST); !s) {
      return makeError(mgName + ": soft reset: " + s.error().message);
    }
    clock_.sleepFor(std::chrono::milliseconds(1));
    const int fs = codeFor(config_.magRange_gauss, mg::kRangeGaussForCode);
    const int rc = magRateCode(config_.magRate_Hz);
    // Ultra-high-performance on X/Y (OM=11) and Z (OMZ=11); FAST_ODR for 155 Hz.
    const std::uint8_t reg1 = static_cast<std::uint8_t>(0x80 | 0x60 | (rc == 8 ? 0x02 : rc << 2));
    if (Status s = writeChecked(config_.magAddress, "LIS3MDL", mg::CTRL_REG1, reg1); !s) return s;
    if (Status s = writeChecked(config_.magAddress, "LIS3MDL", mg::CTRL_REG2, static_cast<std::uint8_t>(fs << 5)); !s) {
      return s;
    }
    if (Status s = writeChecked(config_.magAddress, "LIS3MDL", mg::CTRL_REG4, 0x0C); !s) return s;
    if (Status s = writeChecked(config_.magAddress, "LIS3MDL", mg::CTRL_REG5, 0x40); !s) return s;
    if (Status s = writeChecked(config_.magAddress, "LIS3MDL", mg::CTRL_REG3, 0x00); !s) return s;  // continuous
    magScale_ = mg::kUtPerGauss / mg::kLsbPerGaussForCode[fs];
    info_.magRange_uT = config_.magRange_gauss * mg::kUtPerGauss;
    info_.magRate_Hz = config_.magRate_Hz;
    info_.name += " + " + mgName;
  }
  return {};
}

Result<std::optional<ImuSample>> Lsm6dsoxLis3mdl::poll() {
  const Timestamp stamp = clock_.now();
  // STATUS_REG (0x1E), reserved 0x1F, then temperature, gyro, accel: one burst.
  std::array<std::uint8_t, xg::kStatusToAccelBytes> raw{};
  if (const I2cStatus s = readRegisters(bus_, config_.imuAddress, xg::STATUS_REG, raw); !s) {
    return makeError("LSM6DSOX @" + hexByte(config_.imuAddress) + " on " + bus_.name() +
                     ": read data: " + s.error().message);
  }
  const std::uint8_t status = raw[0];
  if ((status & (xg::STATUS_GDA | xg::STATUS_XLDA)) != (xg::STATUS_GDA | xg::STATUS_XLDA)) {
    return std::optional<ImuSample>{};
  }
  if (stuck_.update(raw.data() + 2, raw.size() - 2)) {
    return makeError(info_.name + ": output frozen (" + std::to_string(config_.stuckLimit) +
                     " identical raw frames in a row)");
  }
  const std::uint8_t* d = raw.data() + 2;
  std::array<std::int16_t, 7> v{};
  for (int i = 0; i < 7; ++i) v[i] = le16(d + 2 * i);
  ImuSample s;
  s.stamp = stamp;
  s.temperature_C = v[0] / xg::kTempLsbPerC + xg::kTempOffsetC;
  s.gyro_radps = config_.imuAxisMap * Vec3(v[1], v[2], v[3]) * gyroScale_;
  s.accel_mps2 = config_.imuAxisMap * Vec3(v[4], v[5], v[6]) * accelScale_;
  s.gyroSaturated = atFullScale(v[1]) || atFullScale(v[2]) || atFullScale(v[3]);
  s.accelSaturated = atFullScale(v[4]) || atFullScale(v[5]) || atFullScale(v[6]);
  s.hasAccel = s.hasGyro = true;

  if (config_.magEnabled) {
    std::array<std::uint8_t, mg::kStatusToZBytes> m{};
    if (const I2cStatus st = readRegisters(bus_, config_.magAddress, mg::STATUS_REG | mg::kAutoIncrement, m); !st) {
      return makeError("LIS3MDL @" + hexByte(config_.magAddress) + " on " + bus_.name() +
                       ": read data: " + st.error().message);
    }
    if ((m[0] & mg::STATUS_ZYXDA) != 0) {
      s.mag_uT = config_.magAxisMap * Vec3(le16(&m[1]), le16(&m[3]), le16(&m[5])) * magScale_;
      s.hasMag = true;
    }
  }
  return std::optional<ImuSample>{s};
}

}  // namespace facelight::drivers
