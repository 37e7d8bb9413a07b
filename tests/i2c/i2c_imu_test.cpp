// The I2C stack and the IMU chip drivers, exercised against the register-level simulators: identity checks,
// configuration read-back, SI scaling against the scene's truth, data-ready handling, timestamps, saturation,
// and injected NACKs, arbitration loss, stalls and frozen outputs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "facelight/drivers/calibration_file.hpp"
#include "facelight/drivers/icm20948.hpp"
#include "facelight/drivers/icm20948_registers.hpp"
#include "facelight/drivers/imu_sim.hpp"
#include "facelight/drivers/linux_i2c_bus.hpp"
#include "facelight/drivers/lsm6dsox_lis3mdl.hpp"
#include "facelight/drivers/retrying_i2c_bus.hpp"
#include "facelight/drivers/sim_i2c_bus.hpp"
#include "facelight/motion/synthetic.hpp"

namespace facelight::drivers {
namespace {

using namespace std::chrono_literals;
constexpr double kDeg = kPi / 180.0;

/// A scene with a known constant truth (exactly representable checks).
class ConstantScene final : public SensorScene {
 public:
  SensorTruth truth;
  [[nodiscard]] SensorTruth at(Timestamp) const override { return truth; }
};

struct IcmRig {
  ManualClock clock{Timestamp{1s}};
  SimI2cBus bus{clock};
  ConstantScene scene;
  SimIcm20948 chip{scene, clock};
  IcmRig() {
    scene.truth.specificForce_device_mps2 = Vec3(1.0, -2.0, 9.0);
    scene.truth.omega_device_radps = Vec3(0.5, -0.25, 1.0);
    scene.truth.mag_device_uT = Vec3(20, -10, -40);
    scene.truth.temperature_C = 31;
    chip.attachTo(bus);
  }
};

TEST(I2cTest, LinuxBusReportsAMissingDeviceClearly) {
  auto bus = LinuxI2cBus::open({"/dev/i2c-no-such-bus", 20});
  ASSERT_FALSE(bus.ok());
  EXPECT_NE(bus.error().message.find("/dev/i2c-no-such-bus"), std::string::npos);
  EXPECT_NE(bus.error().message.find("No such file"), std::string::npos);
  EXPECT_FALSE(LinuxI2cBus::open({"/dev/null", 0}).ok());
  EXPECT_EQ(faultFromErrno(ENXIO), I2cFault::Nack);
  EXPECT_EQ(faultFromErrno(EREMOTEIO), I2cFault::Nack);
  EXPECT_EQ(faultFromErrno(EAGAIN), I2cFault::ArbitrationLost);
  EXPECT_EQ(faultFromErrno(ETIMEDOUT), I2cFault::Timeout);
  EXPECT_EQ(faultFromErrno(EOPNOTSUPP), I2cFault::Unsupported);
}

TEST(I2cTest, RetryBacksOffThenSucceedsOrGivesUp) {
  IcmRig rig;
  RetryingI2cBus bus(rig.bus, rig.clock, I2cRetryPolicy{4, 200us, 5ms, 30ms});
  rig.bus.failNext(0x68, I2cFault::ArbitrationLost, 2);
  const Timestamp t0 = rig.clock.now();
  auto who = readRegister(bus, 0x68, icm20948::WHO_AM_I);
  ASSERT_TRUE(who.ok());
  EXPECT_EQ(*who, 0xEA);
  EXPECT_EQ(bus.stats().retries, 2u);
  EXPECT_GE(rig.clock.now() - t0, 600us);  // 200 + 400 us of back-off
  // Persistent NACK: 4 attempts, then an error naming the fault — never a zero value.
  rig.bus.failNext(0x68, I2cFault::Nack, 100);
  auto failed = readRegister(bus, 0x68, icm20948::WHO_AM_I);
  ASSERT_FALSE(failed.ok());
  EXPECT_NE(failed.error().message.find("NACK"), std::string::npos);
  EXPECT_NE(failed.error().message.find("0x68"), std::string::npos);
  EXPECT_EQ(bus.stats().retries, 5u);
  // Absent address.
  EXPECT_FALSE(readRegister(bus, 0x33, 0).ok());
  EXPECT_FALSE(validate(I2cRetryPolicy{0, 1us, 1us, 1ms}).ok());
}

TEST(I2cTest, StallBeyondAdapterTimeoutIsATimeoutAndCostsTime) {
  IcmRig rig;
  rig.bus.setAdapterTimeout(20ms);
  rig.bus.stallNext(1s);
  const Timestamp t0 = rig.clock.now();
  std::uint8_t v = 0;
  const I2cStatus s = readRegisters(rig.bus, 0x68, 0, std::span<std::uint8_t>(&v, 1));
  EXPECT_EQ(s.fault(), I2cFault::Timeout);
  EXPECT_GE(rig.clock.now() - t0, 20ms);
  EXPECT_LT(rig.clock.now() - t0, 25ms);
  rig.bus.stallNext(2ms);  // a short stretch only delays
  EXPECT_TRUE(readRegisters(rig.bus, 0x68, 0, std::span<std::uint8_t>(&v, 1)).ok());
  EXPECT_EQ(rig.bus.stats().timeouts, 1u);
}

TEST(Icm20948Test, ScalesToSiAndMapsMagnetometerAxes) {
  IcmRig rig;
  Icm20948Config cfg;
  cfg.accelRange_g = 4;
  cfg.gyroRange_dps = 1000;
  cfg.sampleRate_Hz = 220;
  auto dev = Icm20948::open(rig.bus, rig.clock, cfg);
  ASSERT_TRUE(dev.ok()) << dev.error().message;
  EXPECT_NEAR((*dev)->info().accelGyroRate_Hz, 220.0, 0.1);  // 1100 / (1 + 4)
  LiveImuSource src(**dev, rig.clock, 500us);
  bool sawMag = false;
  for (int i = 0; i < 50; ++i) {
    const ImuRead r = src.next(50ms);
    ASSERT_EQ(r.status, ImuReadStatus::Sample) << r.error.message;
    const ImuSample& s = r.sample;
    // Within half an LSB of the truth (quantisation is the only error on a constant scene).
    EXPECT_LT((s.accel_mps2 - rig.scene.truth.specificForce_device_mps2).cwiseAbs().maxCoeff(),
              0.5 * 9.80665 / 8192 + 1e-12);
    EXPECT_LT((s.gyro_radps - rig.scene.truth.omega_device_radps).cwiseAbs().maxCoeff(), 0.5 * kDeg / 32.8 + 1e-12);
    EXPECT_NEAR(s.temperature_C, 31, 0.5 / 333.87 + 1e-9);
    if (s.hasMag) {
      sawMag = true;
      EXPECT_LT((s.mag_uT - rig.scene.truth.mag_device_uT).cwiseAbs().maxCoeff(), 0.075 + 1e-9);
    }
    EXPECT_FALSE(s.gyroSaturated || s.accelSaturated);
  }
  EXPECT_TRUE(sawMag);
}

TEST(Icm20948Test, OneSamplePerDataReadyAndMonotonicStamps) {
  IcmRig rig;
  Icm20948Config cfg;
  cfg.stuckLimit = 0;  // a constant scene repeats frames exactly
  auto dev = Icm20948::open(rig.bus, rig.clock, cfg);
  ASSERT_TRUE(dev.ok());
  LiveImuSource src(**dev, rig.clock, 200us);
  Timestamp last{};
  const Timestamp start = rig.clock.now();
  int n = 0;
  while (rig.clock.now() - start < 1s) {
    const ImuRead r = src.next(20ms);
    ASSERT_EQ(r.status, ImuReadStatus::Sample);
    EXPECT_GT(r.sample.stamp, last);
    last = r.sample.stamp;
    ++n;
  }
  // 1100/(1+4) = 220 Hz (the default 225 Hz rounds to divider 4), one sample per data-ready.
  EXPECT_NEAR(n, 220, 2);
  EXPECT_NEAR(static_cast<double>(rig.chip.samplesProduced()), 220, 2);
}

TEST(Icm20948Test, WrongIdentityAndAbsentChipAreErrors) {
  IcmRig rig;
  rig.chip.setWhoAmI(0xEA ^ 0xFF);
  auto dev = Icm20948::open(rig.bus, rig.clock, Icm20948Config{});
  ASSERT_FALSE(dev.ok());
  EXPECT_NE(dev.error().message.find("WHO_AM_I"), std::string::npos);
  Icm20948Config other;
  other.address = 0x69;  // nothing there
  auto absent = Icm20948::open(rig.bus, rig.clock, other);
  ASSERT_FALSE(absent.ok());
  EXPECT_NE(absent.error().message.find("NACK"), std::string::npos);
  Icm20948Config bad;
  bad.gyroRange_dps = 300;
  EXPECT_FALSE(Icm20948::open(rig.bus, rig.clock, bad).ok());
  bad = Icm20948Config{};
  bad.axisMap = -AxisMap::Identity();  // a reflection
  EXPECT_FALSE(validate(bad).ok());
}

TEST(Icm20948Test, SaturationIsFlagged) {
  IcmRig rig;
  rig.scene.truth.omega_device_radps = Vec3(0, 0, 40.0);        // 2290 °/s > 2000 °/s full scale
  rig.scene.truth.specificForce_device_mps2 = Vec3(200, 0, 0);  // 20 g > 16 g
  Icm20948Config cfg;
  cfg.gyroRange_dps = 2000;
  cfg.accelRange_g = 16;
  auto dev = Icm20948::open(rig.bus, rig.clock, cfg);
  ASSERT_TRUE(dev.ok());
  LiveImuSource src(**dev, rig.clock, 500us);
  const ImuRead r = src.next(50ms);
  ASSERT_EQ(r.status, ImuReadStatus::Sample);
  EXPECT_TRUE(r.sample.gyroSaturated);
  EXPECT_TRUE(r.sample.accelSaturated);
  EXPECT_NEAR(r.sample.gyro_radps.z(), 32767 * kDeg / 16.4, 1e-9);
}

TEST(Icm20948Test, BusFaultsSurfaceAsFaultsAndTheDriverRecovers) {
  IcmRig rig;
  auto dev = Icm20948::open(rig.bus, rig.clock, Icm20948Config{});
  ASSERT_TRUE(dev.ok());
  LiveImuSource src(**dev, rig.clock, 500us);
  ASSERT_EQ(src.next(50ms).status, ImuReadStatus::Sample);
  rig.bus.failNext(0x68, I2cFault::Nack, 1);
  const ImuRead bad = src.next(50ms);
  EXPECT_EQ(bad.status, ImuReadStatus::Fault);
  EXPECT_NE(bad.error.message.find("NACK"), std::string::npos);
  EXPECT_EQ(src.next(50ms).status, ImuReadStatus::Sample);  // bank re-selected, reads resume
  // With a retrying bus in between, random faults are absorbed: every read still yields a sample.
  IcmRig rig2;
  RetryingI2cBus retry2(rig2.bus, rig2.clock, I2cRetryPolicy{6, 100us, 2ms, 30ms});
  Icm20948Config noStuck;
  noStuck.stuckLimit = 0;
  auto dev2 = Icm20948::open(retry2, rig2.clock, noStuck);
  ASSERT_TRUE(dev2.ok()) << dev2.error().message;
  rig2.bus.setRandomFaults(0.05, 42);
  LiveImuSource src2(**dev2, rig2.clock, 500us);
  for (int i = 0; i < 300; ++i) {
    const ImuRead r = src2.next(50ms);
    ASSERT_EQ(r.status, ImuReadStatus::Sample) << i << " " << r.error.message;
  }
  EXPECT_GT(retry2.stats().retries, 10u);
}

TEST(Icm20948Test, FrozenOutputIsDetected) {
  IcmRig rig;
  Icm20948Config cfg;
  cfg.stuckLimit = 20;
  auto dev = Icm20948::open(rig.bus, rig.clock, cfg);
  ASSERT_TRUE(dev.ok());
  // A moving, noisy scene so healthy frames differ.
  const motion::FieldWalkTrajectory traj;
  const motion::SyntheticSensorScene scene(traj, motion::SensorErrorModel{});
  IcmRig moving;
  SimIcm20948 chip(scene, moving.clock);
  SimI2cBus bus(moving.clock);
  chip.attachTo(bus);
  auto dev2 = Icm20948::open(bus, moving.clock, cfg);
  ASSERT_TRUE(dev2.ok());
  LiveImuSource src(**dev2, moving.clock, 500us);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(src.next(50ms).status, ImuReadStatus::Sample);
  chip.setStuck(true);
  ImuRead r;
  for (int i = 0; i < 30 && r.status != ImuReadStatus::Fault; ++i) r = src.next(50ms);
  EXPECT_EQ(r.status, ImuReadStatus::Fault);
  EXPECT_NE(r.error.message.find("frozen"), std::string::npos);
}

TEST(Icm20948Test, TracksTheFieldWalkAgainstTruth) {
  // Every sample the driver returns matches the scene evaluated at the chip's sample time: the stamp lags it by
  // at most the poll interval plus bus time.
  const motion::FieldWalkTrajectory traj;
  motion::SensorErrorModel errors;
  errors.gyroNoise_radps = errors.accelNoise_mps2 = errors.magNoise_uT = 0;
  const motion::SyntheticSensorScene scene(traj, errors);
  ManualClock clock{Timestamp{38s}};
  SimI2cBus bus(clock);
  SimIcm20948 chip(scene, clock);
  chip.attachTo(bus);
  Icm20948Config cfg;
  cfg.gyroRange_dps = 2000;
  auto dev = Icm20948::open(bus, clock, cfg);
  ASSERT_TRUE(dev.ok());
  LiveImuSource src(**dev, clock, 250us);
  for (int i = 0; i < 400; ++i) {
    const ImuRead r = src.next(50ms);
    ASSERT_EQ(r.status, ImuReadStatus::Sample);
    // The sample was taken at most 1/ODR + poll before the stamp.
    const SensorTruth early = scene.at(r.sample.stamp + Duration(-5ms));
    const SensorTruth late = scene.at(r.sample.stamp);
    const double spread = (early.omega_device_radps - late.omega_device_radps).norm() + 2 * kDeg / 16.4;
    EXPECT_LT((r.sample.gyro_radps - late.omega_device_radps).norm(), spread + 0.05);
  }
}

struct StRig {
  ManualClock clock{Timestamp{1s}};
  SimI2cBus bus{clock};
  ConstantScene scene;
  AxisMap magMap;
  SimLsm6dsox imu{scene, clock};
  SimLis3mdl mag;
  StRig()
      : magMap(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()).toRotationMatrix().array().round().matrix()),
        mag(scene, clock, magMap) {
    scene.truth.specificForce_device_mps2 = Vec3(-3.0, 0.5, 9.0);
    scene.truth.omega_device_radps = Vec3(-0.5, 0.7, 0.1);
    scene.truth.mag_device_uT = Vec3(25, 5, -40);
    scene.truth.temperature_C = 22;
    bus.attach(0x6A, imu);
    bus.attach(0x1C, mag);
  }
};

TEST(Lsm6dsoxLis3mdlTest, ScalesAndAppliesPerChipAxisMaps) {
  StRig rig;
  Lsm6dsoxLis3mdlConfig cfg;
  cfg.magAxisMap = rig.magMap;
  cfg.magRate_Hz = 155;
  auto dev = Lsm6dsoxLis3mdl::open(rig.bus, rig.clock, cfg);
  ASSERT_TRUE(dev.ok()) << dev.error().message;
  EXPECT_EQ((*dev)->info().accelGyroRate_Hz, 208);
  LiveImuSource src(**dev, rig.clock, 500us);
  int mags = 0;
  for (int i = 0; i < 100; ++i) {
    const ImuRead r = src.next(50ms);
    ASSERT_EQ(r.status, ImuReadStatus::Sample) << r.error.message;
    EXPECT_LT((r.sample.accel_mps2 - rig.scene.truth.specificForce_device_mps2).cwiseAbs().maxCoeff(),
              0.5 * 0.122e-3 * 9.80665 + 1e-12);
    EXPECT_LT((r.sample.gyro_radps - rig.scene.truth.omega_device_radps).cwiseAbs().maxCoeff(),
              0.5 * 35e-3 * kDeg + 1e-12);
    EXPECT_NEAR(r.sample.temperature_C, 22, 0.5 / 256 + 1e-9);
    if (r.sample.hasMag) {
      ++mags;
      EXPECT_LT((r.sample.mag_uT - rig.scene.truth.mag_device_uT).cwiseAbs().maxCoeff(), 0.5 * 100 / 6842.0 + 1e-9);
    }
  }
  // 100 samples at 208 Hz ≈ 0.48 s; the magnetometer at 155 Hz gives ~74 (one per accel sample at most).
  EXPECT_NEAR(mags, 74, 3);
}

TEST(Lsm6dsoxLis3mdlTest, IdentityAndConfigurationErrors) {
  StRig rig;
  rig.imu.setWhoAmI(0x69);
  auto dev = Lsm6dsoxLis3mdl::open(rig.bus, rig.clock, Lsm6dsoxLis3mdlConfig{});
  ASSERT_FALSE(dev.ok());
  EXPECT_NE(dev.error().message.find("LSM6DSOX"), std::string::npos);
  EXPECT_NE(dev.error().message.find("0x6c"), std::string::npos);
  Lsm6dsoxLis3mdlConfig c;
  c.magRate_Hz = 100;  // not a LIS3MDL rate
  EXPECT_FALSE(validate(c).ok());
  c = Lsm6dsoxLis3mdlConfig{};
  c.magAddress = 0x1E;  // nothing there
  StRig rig2;
  auto absent = Lsm6dsoxLis3mdl::open(rig2.bus, rig2.clock, c);
  ASSERT_FALSE(absent.ok());
  EXPECT_NE(absent.error().message.find("LIS3MDL @0x1e"), std::string::npos);
}

}  // namespace
}  // namespace facelight::drivers

namespace facelight::drivers {
namespace {

TEST(CalibrationFileTest, SaveLoadRoundTripAndMissingFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("facelight-cal-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  motion::UnitCalibration c;
  c.unitId = "FL-7";
  c.magHardIron_uT = Vec3(1.5, -2.25, 3);
  c.fieldStrength_uT = 47.5;
  ASSERT_TRUE(saveCalibrationFile(dir / "imu.json", c).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "imu.json.tmp"));
  auto back = loadCalibrationFile(dir / "imu.json");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->magHardIron_uT, c.magHardIron_uT);
  auto missing = loadCalibrationFile(dir / "none.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("none.json"), std::string::npos);
  std::ofstream(dir / "bad.json") << "{\"format\": \"facelight-imu-calibration\", \"version\": 2}";
  auto bad = loadCalibrationFile(dir / "bad.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("bad.json: key \"version\""), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace facelight::drivers
