// Run time of the two solar algorithms (their error is measured by `facelight-sun accuracy`, asserted in
// geo_test FastSolar.WithinItsClaimedErrorOverAYear). Times advance each iteration so nothing is constant-folded.
#include <benchmark/benchmark.h>

#include "facelight/geo/solar.hpp"
#include "facelight/geo/spa.hpp"

namespace {

using namespace facelight;
using namespace facelight::geo;

SpaInput nextInput(int& minute) {
  minute = (minute + 7) % (24 * 60);
  SpaInput in;
  in.utc = CivilTime{2026, 6, 21, minute / 60, minute % 60, 0.0};
  in.latitude_deg = 41.9;
  in.longitude_deg = 12.5;
  in.deltaT_s = 69.2;
  return in;
}

void BM_SolarSpaFull(benchmark::State& state) {
  int minute = 0;
  for (auto _ : state) {
    SpaInput in = nextInput(minute);
    in.surface = SpaSurface{30, -10};
    Result<SpaResult> r = computeSpa(in);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SolarSpaFull);

void BM_SolarSpaPosition(benchmark::State& state) {
  int minute = 0;
  for (auto _ : state) {
    Result<SunPosition> r = solarPosition(nextInput(minute), SolarAlgorithm::Spa);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SolarSpaPosition);

void BM_SolarFastPosition(benchmark::State& state) {
  int minute = 0;
  for (auto _ : state) {
    Result<SunPosition> r = solarPosition(nextInput(minute), SolarAlgorithm::Fast);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SolarFastPosition);

}  // namespace

BENCHMARK_MAIN();
