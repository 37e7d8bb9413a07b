// Sky benchmarks: model setup, one radiance evaluation, projection to SH for the cheap plan and the band-8 reference.
#include <benchmark/benchmark.h>

#include "facelight/render/sky.hpp"
#include "facelight/render/sky_lighting.hpp"

namespace facelight::sky {
namespace {

SkyParams clearParams() {
  SkyParams p;
  p.sunDirection = Vec3(0.5, 0.3, 0.8).normalized();
  p.turbidity = 3;
  return p;
}

void BM_SkyCreate(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(Sky::create(clearParams()));
}
BENCHMARK(BM_SkyCreate);

void BM_SkyRadiance(benchmark::State& state) {
  const Sky sky = *Sky::create(clearParams());
  Vec3 d = Vec3(-0.2, 0.4, 0.5).normalized();
  for (auto _ : state) {
    benchmark::DoNotOptimize(sky.radiance(d));
    d.x() += 1e-9;
  }
}
BENCHMARK(BM_SkyRadiance);

void BM_ProjectSkyPlanned(benchmark::State& state) {
  const Sky sky = *Sky::create(clearParams());
  const LightingPlan plan = planLighting(sky);
  for (auto _ : state) benchmark::DoNotOptimize(projectSky(sky, plan));
}
BENCHMARK(BM_ProjectSkyPlanned);

void BM_ProjectSkyBand(benchmark::State& state) {
  const Sky sky = *Sky::create(clearParams());
  const LightingPlan plan = fullPlan(sky, static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(projectSky(sky, plan));
}
BENCHMARK(BM_ProjectSkyBand)->Arg(1)->Arg(2)->Arg(4)->Arg(8);

}  // namespace
}  // namespace facelight::sky

BENCHMARK_MAIN();
