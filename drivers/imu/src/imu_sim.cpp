#include "facelight/drivers/imu_sim.hpp"

#include <cmath>

#include "facelight/drivers/icm20948_registers.hpp"
#include "facelight/drivers/lsm6dsox_registers.hpp"

namespace facelight::drivers {

namespace {

void putBe16(std::uint8_t* p, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  p[0] = static_cast<std::uint8_t>(u >> 8);
  p[1] = static_cast<std::uint8_t>(u & 0xff);
}
void putLe16(std::uint8_t* p, std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  p[0] = static_cast<std::uint8_t>(u & 0xff);
  p[1] = static_cast<std::uint8_t>(u >> 8);
}

}  // namespace

std::int16_t quantise(double value, double unitsPerLsb) {
  const double counts = std::round(value / unitsPerLsb);
  if (!(counts < 32767.0)) return INT16_MAX;  // also NaN: a broken scene reads as full scale, not zero
  if (counts < -32768.0) return INT16_MIN;
  return static_cast<std::int16_t>(counts);
}

std::int64_t SimSampleClock::tick(Timestamp t) const {
  if (rate_Hz_ <= 0 || t < start_) return -1;
  const double dt = (t - start_).count() * 1e-9;
  return static_cast<std::int64_t>(std::floor(dt * rate_Hz_)) - 1;  // the first sample completes after 1/ODR
}

Timestamp SimSampleClock::tickTime(std::int64_t k) const {
  const double dt = static_cast<double>(k + 1) / rate_Hz_;
  return start_ + Duration(static_cast<std::int64_t>(std::llround(dt * 1e9)));
}

std::optional<SensorTruth> SimSensorBase::latchNewSample(bool& fresh) {
  const std::int64_t k = odr_.tick(clock_.now());
  fresh = k > latched_;
  if (!fresh) return std::nullopt;
  latched_ = k;
  if (stuck_) return std::nullopt;
  ++samples_;
  return scene_.at(odr_.tickTime(k));
}

// ---- ICM-20948 -----------------------------------------------------------------------------------------------

namespace ir = icm20948;

SimIcm20948::SimIcm20948(const SensorScene& scene, ManualClock& clock, const AxisMap& chipToDevice)
    : SimSensorBase(scene, clock, chipToDevice), mag_(scene, clock, chipToDevice, *this) {
  reset();
  resetUntil_ = Timestamp{};
}

void SimIcm20948::attachTo(SimI2cBus& bus, std::uint16_t address) {
  bus.attach(address, *this);
  bus.attach(ak09916::kAddress, mag_);
}

bool SimIcm20948::present() const { return clock_.now() >= resetUntil_; }

void SimIcm20948::reset() {
  for (auto& b : banks_) b.fill(0);
  bank_ = 0;
  banks_[0][ir::PWR_MGMT_1] = 0x41;  // SLEEP, CLKSEL=1
  banks_[2][ir::GYRO_CONFIG_1] = 0x01;
  banks_[2][ir::ACCEL_CONFIG] = 0x01;
  odr_.stop();
  latched_ = -1;
  dataReady_ = false;
  resetUntil_ = clock_.now() + std::chrono::milliseconds(2);  // NACKs while the reset runs
}

void SimIcm20948::reconfigure() {
  const bool asleep = (banks_[0][ir::PWR_MGMT_1] & ir::PWR_SLEEP) != 0;
  if (asleep) {
    odr_.stop();
    return;
  }
  odr_.start(clock_.now(), ir::kGyroBaseRate_Hz / (1 + banks_[2][ir::GYRO_SMPLRT_DIV]));
  latched_ = -1;
}

void SimIcm20948::refresh() {
  bool fresh = false;
  const std::optional<SensorTruth> sample = latchNewSample(fresh);
  if (fresh) dataReady_ = true;
  if (!sample) return;
  const SensorTruth& truth = *sample;
  const int accelFs = (banks_[2][ir::ACCEL_CONFIG] >> 1) & 3;
  const int gyroFs = (banks_[2][ir::GYRO_CONFIG_1] >> 1) & 3;
  const Vec3 a = toChip(truth.specificForce_device_mps2);
  const Vec3 w = toChip(truth.omega_device_radps);
  const double aLsb = kStandardGravity_mps2 / ir::kAccelLsbPerG[accelFs];
  const double wLsb = degToRad(1.0) / ir::kGyroLsbPerDps[gyroFs];
  std::uint8_t* d = &banks_[0][ir::ACCEL_XOUT_H];
  for (int i = 0; i < 3; ++i) putBe16(d + 2 * i, quantise(a[i], aLsb));
  for (int i = 0; i < 3; ++i) putBe16(d + 6 + 2 * i, quantise(w[i], wLsb));
  putBe16(d + 12, quantise(truth.temperature_C - ir::kTempOffsetC, 1.0 / ir::kTempLsbPerC));
}

void SimIcm20948::beginRead() { refresh(); }

std::uint8_t SimIcm20948::readRegister(std::uint8_t r) {
  if (r == ir::REG_BANK_SEL) return static_cast<std::uint8_t>(bank_ << 4);
  if (bank_ == 0 && r == ir::WHO_AM_I) return whoAmI_;
  if (bank_ == 0 && r == ir::INT_STATUS_1) {
    const std::uint8_t v = dataReady_ ? ir::RAW_DATA_0_RDY : 0;
    dataReady_ = false;  // cleared on read
    return v;
  }
  return banks_[bank_][r & 0x7f];
}

void SimIcm20948::writeRegister(std::uint8_t r, std::uint8_t v) {
  if (r == ir::REG_BANK_SEL) {
    bank_ = (v >> 4) & 3;
    return;
  }
  if (bank_ == 0 && r == ir::PWR_MGMT_1 && (v & ir::PWR_DEVICE_RESET)) {
    reset();
    return;
  }
  if (bank_ == 0 && (r == ir::WHO_AM_I || r == ir::INT_STATUS_1 || (r >= ir::ACCEL_XOUT_H && r < 0x3B))) return;
  banks_[bank_][r & 0x7f] = v;
  if ((bank_ == 0 && r == ir::PWR_MGMT_1) || (bank_ == 2 && r == ir::GYRO_SMPLRT_DIV)) reconfigure();
}

// ---- AK09916 -------------------------------------------------------------------------------------------------

namespace ar = ak09916;

bool SimAk09916::present() const { return host_.bypassEnabled() && host_.present(); }

void SimAk09916::refresh() {
  const bool unread = latched_ > consumed_;
  bool fresh = false;
  const std::optional<SensorTruth> sample = latchNewSample(fresh);
  if (fresh && unread) overrun_ = true;
  if (!sample) return;
  const SensorTruth& truth = *sample;
  const Vec3 icm = toChip(truth.mag_device_uT);
  const Vec3 ak(icm.x(), -icm.y(), -icm.z());  // AK09916 axes vs the ICM's (DS-000189 §11)
  overflow_ = false;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(ak[i]) > ar::kRange_uT) overflow_ = true;
    putLe16(&data_[2 * i], quantise(std::clamp(ak[i], -ar::kRange_uT, ar::kRange_uT), ar::kUtPerLsb));
  }
}

void SimAk09916::beginRead() { refresh(); }

std::uint8_t SimAk09916::readRegister(std::uint8_t r) {
  switch (r) {
    case ar::WIA1: return ar::kWia1Value;
    case ar::WIA2: return ar::kWia2Value;
    case ar::ST1:
      return static_cast<std::uint8_t>((latched_ > consumed_ ? ar::ST1_DRDY : 0) | (overrun_ ? ar::ST1_DOR : 0));
    case ar::ST2: {
      const std::uint8_t v = overflow_ ? ar::ST2_HOFL : 0;
      consumed_ = latched_;
      overrun_ = false;
      return v;
    }
    case ar::CNTL2: return mode_;
    default:
      if (r >= ar::HXL && r < ar::HXL + 6) return data_[r - ar::HXL];
      return 0;
  }
}

void SimAk09916::writeRegister(std::uint8_t r, std::uint8_t v) {
  if (r == ar::CNTL3 && (v & 1)) {
    mode_ = ar::kModePowerDown;
    odr_.stop();
    latched_ = consumed_ = -1;
    return;
  }
  if (r != ar::CNTL2) return;
  mode_ = v & 0x1f;
  double rate = 0;
  switch (mode_) {
    case ar::kModeContinuous10Hz: rate = 10; break;
    case ar::kModeContinuous20Hz: rate = 20; break;
    case ar::kModeContinuous50Hz: rate = 50; break;
    case ar::kModeContinuous100Hz: rate = 100; break;
    default: break;
  }
  latched_ = consumed_ = -1;
  if (rate > 0) {
    odr_.start(clock_.now(), rate);
  } else {
    odr_.stop();
  }
}

// ---- LSM6DSOX ------------------------------------------------------------------------------------------------

namespace xr = lsm6dsox;

SimLsm6dsox::SimLsm6dsox(const SensorScene& scene, ManualClock& clock, const AxisMap& chipToDevice)
    : SimSensorBase(scene, clock, chipToDevice) {
  reset();
  resetUntil_ = Timestamp{};
}

void SimLsm6dsox::reset() {
  const std::uint8_t who = regs_[xr::WHO_AM_I] != 0 ? regs_[xr::WHO_AM_I] : xr::kWhoAmIValue;
  regs_.fill(0);
  regs_[xr::WHO_AM_I] = who;
  regs_[xr::CTRL3_C] = xr::CTRL3_IF_INC;
  odr_.stop();
  latched_ = -1;
  ready_ = false;
  resetUntil_ = clock_.now() + std::chrono::microseconds(50);
}

void SimLsm6dsox::refresh() {
  bool fresh = false;
  const std::optional<SensorTruth> sample = latchNewSample(fresh);
  if (fresh) ready_ = true;
  if (!sample) return;
  const SensorTruth& truth = *sample;
  const int fsXl = (regs_[xr::CTRL1_XL] >> 2) & 3;
  const int fsG = (regs_[xr::CTRL2_G] >> 2) & 3;
  const Vec3 a = toChip(truth.specificForce_device_mps2);
  const Vec3 w = toChip(truth.omega_device_radps);
  const double aLsb = xr::kAccelMgPerLsbForCode[fsXl] * 1e-3 * kStandardGravity_mps2;
  const double wLsb = degToRad(xr::kGyroMdpsPerLsbForCode[fsG] * 1e-3);
  std::uint8_t* d = &regs_[xr::OUT_TEMP_L];
  putLe16(d, quantise(truth.temperature_C - xr::kTempOffsetC, 1.0 / xr::kTempLsbPerC));
  for (int i = 0; i < 3; ++i) putLe16(d + 2 + 2 * i, quantise(w[i], wLsb));
  for (int i = 0; i < 3; ++i) putLe16(d + 8 + 2 * i, quantise(a[i], aLsb));
}

void SimLsm6dsox::beginRead() { refresh(); }

std::uint8_t SimLsm6dsox::nextRegister(std::uint8_t r) const {
  return (regs_[xr::CTRL3_C] & xr::CTRL3_IF_INC) ? static_cast<std::uint8_t>((r + 1) & 0x7f) : r;
}

std::uint8_t SimLsm6dsox::readRegister(std::uint8_t r) {
  r &= 0x7f;
  if (r == xr::CTRL3_C && clock_.now() < resetUntil_) return regs_[r] | xr::CTRL3_SW_RESET;
  if (r == xr::STATUS_REG) return ready_ ? static_cast<std::uint8_t>(0x07) : static_cast<std::uint8_t>(0x04);
  if (r >= 0x22 && r <= 0x2D) ready_ = false;  // reading the outputs releases the data-ready flags
  return regs_[r];
}

void SimLsm6dsox::writeRegister(std::uint8_t r, std::uint8_t v) {
  r &= 0x7f;
  if (r == xr::CTRL3_C && (v & xr::CTRL3_SW_RESET)) {
    reset();
    return;
  }
  if (r == xr::WHO_AM_I || r == xr::STATUS_REG || (r >= xr::OUT_TEMP_L && r <= 0x2D)) return;
  regs_[r] = v;
  if (r == xr::CTRL1_XL || r == xr::CTRL2_G) {
    const int code = (regs_[xr::CTRL2_G] >> 4) != 0 ? regs_[xr::CTRL2_G] >> 4 : regs_[xr::CTRL1_XL] >> 4;
    if (code >= 1 && code <= 10) {
      odr_.start(clock_.now(), xr::kOdr_Hz[code]);
    } else {
      odr_.stop();
    }
    latched_ = -1;
  }
}

// ---- LIS3MDL -------------------------------------------------------------------------------------------------

namespace mr = lis3mdl;

SimLis3mdl::SimLis3mdl(const SensorScene& scene, ManualClock& clock, const AxisMap& chipToDevice)
    : SimSensorBase(scene, clock, chipToDevice) {
  reset();
}

void SimLis3mdl::reset() {
  regs_.fill(0);
  regs_[mr::WHO_AM_I] = mr::kWhoAmIValue;
  regs_[mr::CTRL_REG1] = 0x10;
  regs_[mr::CTRL_REG3] = 0x03;  // power-down
  odr_.stop();
  latched_ = -1;
  ready_ = false;
}

void SimLis3mdl::reconfigure() {
  if ((regs_[mr::CTRL_REG3] & 0x03) != 0) {
    odr_.stop();
    return;
  }
  const std::uint8_t r1 = regs_[mr::CTRL_REG1];
  const double rate = (r1 & 0x02) ? mr::kFastOdr_Hz[(r1 >> 5) & 3] : mr::kDo_Hz[(r1 >> 2) & 7];
  odr_.start(clock_.now(), rate);
  latched_ = -1;
}

void SimLis3mdl::refresh() {
  bool fresh = false;
  const std::optional<SensorTruth> sample = latchNewSample(fresh);
  if (fresh) ready_ = true;
  if (!sample) return;
  const SensorTruth& truth = *sample;
  const Vec3 m = toChip(truth.mag_device_uT);
  const double uTPerLsb = mr::kUtPerGauss / mr::kLsbPerGaussForCode[(regs_[mr::CTRL_REG2] >> 5) & 3];
  for (int i = 0; i < 3; ++i) putLe16(&regs_[mr::OUT_X_L + 2 * i], quantise(m[i], uTPerLsb));
}

void SimLis3mdl::beginRead() { refresh(); }

std::uint8_t SimLis3mdl::decodePointer(std::uint8_t p) {
  autoIncrement_ = (p & mr::kAutoIncrement) != 0;
  return p & 0x3f;
}

std::uint8_t SimLis3mdl::nextRegister(std::uint8_t r) const {
  return autoIncrement_ ? static_cast<std::uint8_t>((r + 1) & 0x3f) : r;
}

std::uint8_t SimLis3mdl::readRegister(std::uint8_t r) {
  if (r == mr::STATUS_REG) return ready_ ? mr::STATUS_ZYXDA : 0;
  if (r >= mr::OUT_X_L && r < mr::OUT_X_L + 6) ready_ = false;
  return regs_[r];
}

void SimLis3mdl::writeRegister(std::uint8_t r, std::uint8_t v) {
  if (r == mr::CTRL_REG2 && (v & mr::CTRL2_SOFT_RST)) {
    reset();
    return;
  }
  if (r == mr::WHO_AM_I || r == mr::STATUS_REG || (r >= mr::OUT_X_L && r < 0x30)) return;
  regs_[r] = v;
  if (r == mr::CTRL_REG1 || r == mr::CTRL_REG3) reconfigure();
}

}  // namespace facelight::drivers
