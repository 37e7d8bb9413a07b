// Filter update cost per variant, orientation lookup, and the calibration fit.
#include <benchmark/benchmark.h>

#include "facelight/motion/ahrs.hpp"
#include "facelight/motion/calibration.hpp"
#include "facelight/motion/orientation_history.hpp"
#include "facelight/motion/synthetic.hpp"

namespace fm = facelight::motion;
using facelight::ImuSample;
using facelight::Timestamp;

namespace {

std::vector<ImuSample> samples(int n) {
  static const fm::FieldWalkTrajectory traj;
  static const fm::SyntheticSensorScene scene(traj, fm::SensorErrorModel{});
  std::vector<ImuSample> v;
  for (int i = 0; i < n; ++i) {
    const Timestamp t{std::chrono::microseconds(5000 * i + 40'000'000)};  // from 40 s: fast turns, walk
    v.push_back(fm::sampleFromTruth(scene.at(t), t, 160, 40, true));
  }
  return v;
}

void runUpdates(benchmark::State& state, const fm::AhrsSettings& s) {
  const std::vector<ImuSample> v = samples(4096);
  fm::AhrsState st;
  std::size_t i = 0;
  std::int64_t base = 0;
  for (auto _ : state) {
    ImuSample smp = v[i];
    smp.stamp = smp.stamp + std::chrono::nanoseconds(base);
    benchmark::DoNotOptimize(fm::update(st, s, smp).ok());
    if (++i == v.size()) {
      i = 0;
      base += 4096LL * 5'000'000;  // keep stamps increasing
    }
  }
  benchmark::DoNotOptimize(st.q_world_device);
  state.SetItemsProcessed(state.iterations());
}

void BM_AhrsUpdateFull(benchmark::State& state) { runUpdates(state, fm::AhrsSettings{}); }
void BM_AhrsUpdateNoRejection(benchmark::State& state) {
  fm::AhrsSettings s;
  s.accelRejection_rad = s.magRejection_rad = 0;
  s.accelMagnitudeTolerance = s.magFieldTolerance = s.magDipTolerance_rad = 1e9;
  runUpdates(state, s);
}
void BM_AhrsUpdateImuOnly(benchmark::State& state) {
  fm::AhrsSettings s;
  s.useMagnetometer = false;
  runUpdates(state, s);
}
BENCHMARK(BM_AhrsUpdateFull);
BENCHMARK(BM_AhrsUpdateNoRejection);
BENCHMARK(BM_AhrsUpdateImuOnly);

void BM_OrientationHistoryAt(benchmark::State& state) {
  fm::OrientationHistory h(1024);
  for (int i = 0; i < 1024; ++i) {
    (void)h.push(Timestamp{std::chrono::milliseconds(5 * i)}, fm::quatExp(facelight::Vec3(0.1, 0.2, 0.3), i * 0.005),
                 facelight::Vec3(0.1, 0.2, 0.3));
  }
  std::int64_t t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(h.at(Timestamp{std::chrono::microseconds(t)}).ok());
    t = (t + 3331) % 5'115'000;
  }
}
BENCHMARK(BM_OrientationHistoryAt);

void BM_EllipsoidFit(benchmark::State& state) {
  std::vector<facelight::Vec3> pts;
  for (int i = 0; i < state.range(0); ++i) {
    const double u = i * 2.399963, z = 1.0 - 2.0 * (i + 0.5) / static_cast<double>(state.range(0));
    const double r = std::sqrt(1 - z * z);
    pts.push_back(facelight::Vec3(48 * 1.1 * r * std::cos(u) + 20, 48 * 0.9 * r * std::sin(u) - 5, 48 * z + 30));
  }
  for (auto _ : state) benchmark::DoNotOptimize(fm::fitEllipsoid(pts, 48.0).ok());
}
BENCHMARK(BM_EllipsoidFit)->Arg(300)->Arg(3000);

}  // namespace

BENCHMARK_MAIN();
