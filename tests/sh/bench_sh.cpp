// SH benchmarks: basis evaluation per band (double and float), rotation (build and apply), projection, zonal path.
// Run: ./run bench (or build-*/tests/sh/bench_sh). Speed is claimed here, never in unit tests.
#include <benchmark/benchmark.h>

#include <vector>

#include "facelight/render/sh.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/sh_projection.hpp"
#include "facelight/render/sh_rotation.hpp"

namespace facelight::sh {
namespace {

void BM_EvalBasisDouble(benchmark::State& state) {
  const int band = static_cast<int>(state.range(0));
  std::vector<double> y(static_cast<std::size_t>(shCount(band)));
  Vec3 d = Vec3(0.3, -0.5, 0.8).normalized();
  for (auto _ : state) {
    evalBasis(d, band, y);
    benchmark::DoNotOptimize(y.data());
    d.x() += 1e-9;
  }
  state.counters["coeffs"] = static_cast<double>(y.size());
}
BENCHMARK(BM_EvalBasisDouble)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Arg(8)->Arg(16)->Arg(30);

void BM_EvalBasisFloat(benchmark::State& state) {
  const int band = static_cast<int>(state.range(0));
  std::vector<float> y(static_cast<std::size_t>(shCount(band)));
  Vec3f d = Vec3f(0.3f, -0.5f, 0.8f).normalized();
  for (auto _ : state) {
    evalBasis(d, band, y);
    benchmark::DoNotOptimize(y.data());
  }
}
BENCHMARK(BM_EvalBasisFloat)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Arg(30);

void BM_RotationBuild(benchmark::State& state) {
  const int band = static_cast<int>(state.range(0));
  const Mat3 r = Eigen::AngleAxisd(0.423, Vec3(1, 2, 3).normalized()).matrix();
  for (auto _ : state) {
    auto rot = Rotation::fromMatrix(r, band);
    benchmark::DoNotOptimize(rot.ok());
  }
}
BENCHMARK(BM_RotationBuild)->Arg(2)->Arg(4)->Arg(8)->Arg(16);

void BM_RotationApply(benchmark::State& state) {
  const int band = static_cast<int>(state.range(0));
  auto rot = Rotation::fromMatrix(Eigen::AngleAxisd(0.423, Vec3(1, 2, 3).normalized()).matrix(), band);
  std::vector<double> c(static_cast<std::size_t>(shCount(band)), 0.5);
  for (auto _ : state) {
    rot->apply(c, c);
    benchmark::DoNotOptimize(c.data());
  }
}
BENCHMARK(BM_RotationApply)->Arg(2)->Arg(4)->Arg(8)->Arg(16);

void BM_ZonalRotate(benchmark::State& state) {
  const int band = static_cast<int>(state.range(0));
  const auto zh = capZonal(0.3, band);
  std::vector<double> out(static_cast<std::size_t>(shCount(band)));
  for (auto _ : state) {
    rotateZonal(zh, Vec3(0.3, -0.5, 0.8).normalized(), out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_ZonalRotate)->Arg(2)->Arg(4)->Arg(8)->Arg(16);

void BM_ProjectExactRule(benchmark::State& state) {
  const int band = static_cast<int>(state.range(0));
  const QuadratureRule rule = exactRule(band);
  auto f = [](const Vec3& d) { return 1 + d.x() * d.y() + d.z() * d.z() * d.z(); };
  for (auto _ : state) benchmark::DoNotOptimize(project(rule, f, band));
  state.counters["samples"] = static_cast<double>(rule.weights.size());
}
BENCHMARK(BM_ProjectExactRule)->Arg(2)->Arg(4)->Arg(8);

void BM_ProjectMonteCarlo(benchmark::State& state) {
  auto f = [](const Vec3& d) { return 1 + d.x() * d.y() + d.z() * d.z() * d.z(); };
  for (auto _ : state) benchmark::DoNotOptimize(projectMonteCarlo(f, 2, static_cast<int>(state.range(0)), 7));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ProjectMonteCarlo)->Arg(4900)->Arg(100000);

void BM_ProjectLatLong256x128(benchmark::State& state) {
  const int band = static_cast<int>(state.range(0));
  std::vector<float> map(3 * 256 * 128, 1.0f);
  for (auto _ : state) benchmark::DoNotOptimize(projectLatLong(map, 256, 128, 3 * 256, band));
}
BENCHMARK(BM_ProjectLatLong256x128)->Arg(2)->Arg(8);

void BM_IrradianceEvalPerNormal(benchmark::State& state) {
  const int band = static_cast<int>(state.range(0));
  std::vector<double> c(static_cast<std::size_t>(shCount(band)), 0.1);
  c[0] = 1;
  convolveIrradiance(c);
  Vec3 n = Vec3(0.3, -0.5, 0.8).normalized();
  for (auto _ : state) benchmark::DoNotOptimize(evalSum(c, n));
}
BENCHMARK(BM_IrradianceEvalPerNormal)->Arg(1)->Arg(2)->Arg(4)->Arg(8);

}  // namespace
}  // namespace facelight::sh

BENCHMARK_MAIN();
