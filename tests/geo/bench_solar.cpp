// Run time of the two solar algorithms (their error is measured by `facelight-sun accuracy`, asserted in
// geo_test FastSolar.WithinItsClaimedErrorOverAYear). Times advance each iteration so nothing is constant-folded.
#include <benchmark/benchmark.h>

#include "facelight/geo/frames.hpp"
#include "facelight/geo/solar.hpp"
#include "facelight/geo/spa.hpp"
#include "facelight/geo/sun_fusion.hpp"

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

// The per-frame geometry the daemon adds on top of the solar position: projecting an estimate (2 lights + SH
// ambient) into the world, and fusing the strongest light with the sun.
void BM_FrameChainProjectToWorld(benchmark::State& state) {
  Iso3 front = Iso3::Identity();
  front.linear() = Vec3(-1, -1, 1).asDiagonal();
  Iso3 back = Iso3::Identity();
  back.linear() = Vec3(1, -1, -1).asDiagonal();
  Result<FrameChain> chain = FrameChain::create(
      front, back, DeviceOrientation{Quat(0.9, 0.1, -0.3, 0.2).normalized(), orientationCovariance(0.01, 0.05)});
  LightEstimate est;
  est.valid = true;
  est.lights.resize(2);
  est.lights[0].direction = Vec3(0.3, -0.5, 0.8).normalized();
  est.lights[1].direction = Vec3(-0.6, 0.1, 0.7).normalized();
  for (auto _ : state) {
    ProjectedLightEstimate p = chain->projectToWorld(est);
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_FrameChainProjectToWorld);

void BM_FuseSun(benchmark::State& state) {
  SunFusionInput in;
  int minute = 600;
  in.astronomical = *solarPosition(nextInput(minute), SolarAlgorithm::Spa);
  const Vec3 d = enuFromAzimuthZenith(in.astronomical.azimuth + 0.1, in.astronomical.zenith);
  in.faceSunWorld = UncertainDirection{d, isotropicTangentCovariance(d, 0.05)};
  in.faceConfidence = 0.8;
  for (auto _ : state) {
    SunFusionResult r = fuseSun(in);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_FuseSun);

}  // namespace

BENCHMARK_MAIN();
