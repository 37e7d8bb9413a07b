// The driver read path (data-ready check + burst reads + decode) against the register-level simulators.
// Measures the host-side cost only: the simulated bus time is not waited for.
#include <benchmark/benchmark.h>

#include "facelight/drivers/icm20948.hpp"
#include "facelight/drivers/imu_sim.hpp"
#include "facelight/drivers/lsm6dsox_lis3mdl.hpp"
#include "facelight/drivers/sim_i2c_bus.hpp"
#include "facelight/motion/synthetic.hpp"

namespace fd = facelight::drivers;
namespace fm = facelight::motion;

namespace {

const fm::FieldWalkTrajectory& trajectory() {
  static const fm::FieldWalkTrajectory t;
  return t;
}

template <class Device>
void pollLoop(benchmark::State& state, fd::ManualClock& clock, Device& dev) {
  std::int64_t samples = 0;
  for (auto _ : state) {
    clock.advance(std::chrono::microseconds(5000));  // one 200 Hz period: every poll finds fresh data
    auto r = dev.poll();
    if (!r || !r->has_value()) {
      state.SkipWithError("poll returned no sample");
      break;
    }
    ++samples;
    benchmark::DoNotOptimize(r);
  }
  state.SetItemsProcessed(samples);
}

void BM_Icm20948Poll(benchmark::State& state) {
  fm::SensorErrorModel e;
  const fm::SyntheticSensorScene scene(trajectory(), e);
  fd::ManualClock clock{facelight::Timestamp{std::chrono::seconds(40)}};
  fd::SimI2cBus bus(clock);
  fd::SimIcm20948 chip(scene, clock);
  chip.attachTo(bus);
  fd::Icm20948Config cfg;
  cfg.sampleRate_Hz = 220;
  auto dev = fd::Icm20948::open(bus, clock, cfg);
  if (!dev) {
    state.SkipWithError(dev.error().message.c_str());
    return;
  }
  pollLoop(state, clock, **dev);
}
BENCHMARK(BM_Icm20948Poll);

/// The same path with a constant scene: what remains is the driver, the bus model and the register models.
class ConstantScene final : public facelight::SensorScene {
 public:
  [[nodiscard]] facelight::SensorTruth at(facelight::Timestamp) const override {
    facelight::SensorTruth t;
    t.specificForce_device_mps2 = facelight::Vec3(0.1, 0.2, 9.8);
    t.mag_device_uT = facelight::Vec3(20, 5, -40);
    return t;
  }
};

void BM_Icm20948PollConstantScene(benchmark::State& state) {
  const ConstantScene scene;
  fd::ManualClock clock{facelight::Timestamp{std::chrono::seconds(40)}};
  fd::SimI2cBus bus(clock);
  fd::SimIcm20948 chip(scene, clock);
  chip.attachTo(bus);
  fd::Icm20948Config cfg;
  cfg.sampleRate_Hz = 220;
  cfg.stuckLimit = 0;  // constant frames are expected here
  auto dev = fd::Icm20948::open(bus, clock, cfg);
  if (!dev) {
    state.SkipWithError(dev.error().message.c_str());
    return;
  }
  pollLoop(state, clock, **dev);
}
BENCHMARK(BM_Icm20948PollConstantScene);

void BM_Lsm6dsoxLis3mdlPoll(benchmark::State& state) {
  const fm::SyntheticSensorScene scene(trajectory(), fm::SensorErrorModel{});
  fd::ManualClock clock{facelight::Timestamp{std::chrono::seconds(40)}};
  fd::SimI2cBus bus(clock);
  fd::SimLsm6dsox imu(scene, clock);
  fd::SimLis3mdl mag(scene, clock);
  bus.attach(0x6A, imu);
  bus.attach(0x1C, mag);
  auto dev = fd::Lsm6dsoxLis3mdl::open(bus, clock, fd::Lsm6dsoxLis3mdlConfig{});
  if (!dev) {
    state.SkipWithError(dev.error().message.c_str());
    return;
  }
  pollLoop(state, clock, **dev);
}
BENCHMARK(BM_Lsm6dsoxLis3mdlPoll);

}  // namespace

BENCHMARK_MAIN();
