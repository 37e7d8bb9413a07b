// Bake throughput. ./run bench bench_prt  (or build-*/tests/prt/bench_prt)
//   BM_OccludedRays/<backend>: shadow rays per second against the arch (random origins near the model).
//   BM_BakeShadowed/<band>: a whole shadowed bake of the arch, 1024 directions, one thread: rays/s and vertices/s.
#include <benchmark/benchmark.h>

#include <random>

#include "facelight/render/procedural.hpp"
#include "facelight/render/transfer.hpp"

namespace fp = facelight::prt;
namespace fm = facelight::mesh;
using facelight::Vec3f;

static void BM_OccludedRays(benchmark::State& state) {
  const auto m = fm::arch();
  const auto backend = state.range(0) == 0 ? fp::RayBackend::Embree : fp::RayBackend::BruteForce;
  auto c = fp::makeRayCaster(m, backend);
  if (!c) {
    state.SkipWithError(c.error().message.c_str());
    return;
  }
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<fp::Ray> rays;
  const auto b = fm::bounds(m);
  for (int i = 0; i < 4096; ++i) {
    const auto& p = m.positions[static_cast<std::size_t>(rng() % m.positions.size())];
    Vec3f d(u(rng), u(rng), u(rng));
    rays.push_back(fp::Ray{p + 1e-3f * b.radius() * d, d.normalized()});
  }
  std::size_t hits = 0;
  for (auto _ : state) {
    for (const auto& r : rays) hits += (*c)->occluded(r);
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(rays.size()));
  state.SetLabel(std::string((*c)->backend()) + ", " + std::to_string(m.triangleCount()) + " triangles");
}
BENCHMARK(BM_OccludedRays)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

static void BM_BakeShadowed(benchmark::State& state) {
  const auto m = fm::arch();
  fp::BakeSettings s;
  s.kind = fp::TransferKind::Shadowed;
  s.maxBand = static_cast<int>(state.range(0));
  s.samples = 1024;
  std::uint64_t rays = 0;
  for (auto _ : state) {
    auto b = fp::TransferBaker::create(m, s);
    rays += (*b)->run(0, 0, m.vertexCount());
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
  state.counters["vertices_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * m.vertexCount()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BakeShadowed)->Arg(2)->Arg(8)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
