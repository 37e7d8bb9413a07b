// Tone-mapping benchmarks, per megapixel: statistics (log-average), the per-pixel operator, both.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "facelight/render/tonemap.hpp"

namespace facelight::tonemap {
namespace {

std::vector<float> frame(int w, int h) {
  std::vector<float> px(3 * static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (std::size_t i = 0; i < px.size(); ++i)
    px[i] = static_cast<float>(std::pow(10.0, -3 + 6 * ((i * 7919) % 1000) / 1000.0));
  return px;
}

void BM_ToneMap1Mpx(benchmark::State& state) {
  const int w = 1280, h = 800;  // 1.024 Mpx
  const auto px = frame(w, h);
  std::vector<float> out(px.size());
  const HdrImageView img{px.data(), w, h, 3 * static_cast<std::size_t>(w)};
  for (auto _ : state) benchmark::DoNotOptimize(toneMap(img, ReinhardParams{}, out).ok());
  state.counters["Mpx/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * w * h / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ToneMap1Mpx)->Unit(benchmark::kMillisecond);

void BM_MeasureOnly1Mpx(benchmark::State& state) {
  const int w = 1280, h = 800;
  const auto px = frame(w, h);
  const HdrImageView img{px.data(), w, h, 3 * static_cast<std::size_t>(w)};
  for (auto _ : state) benchmark::DoNotOptimize(measure(img).ok());
  state.counters["Mpx/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * w * h / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MeasureOnly1Mpx)->Unit(benchmark::kMillisecond);

void BM_ApplyOnly1Mpx(benchmark::State& state) {
  const int w = 1280, h = 800;
  const auto px = frame(w, h);
  std::vector<float> out(px.size());
  const HdrImageView img{px.data(), w, h, 3 * static_cast<std::size_t>(w)};
  const auto u = *uniformsFor(*measure(img), ReinhardParams{});
  for (auto _ : state) benchmark::DoNotOptimize(apply(img, u, out).ok());
  state.counters["Mpx/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * w * h / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ApplyOnly1Mpx)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facelight::tonemap

BENCHMARK_MAIN();
