// ./run bench bench_gl  (or build-*/tests/gl/bench_gl). Mesa llvmpipe here; on the unit, the real GPU.
//   BM_Frame/<shading>/<band>: one 1280×720 frame (shadow pass, background, shadow catcher, the model) + glFinish,
//     model: a fluted column drum of ~100k triangles. shading 0 = transfer (band), 1 = plain Lambert.
//   BM_TransferVsLambert/<band>: both shadings alternately in ONE run; counter `ratio` = transfer / Lambert.
//   BM_LightingRotation/<cached>: the per-object SH rotation of band 8 lighting, computed vs reused.
//   BM_SkippedRedraw: renderIfChanged() when nothing changed.
#include <benchmark/benchmark.h>

#include <chrono>
#include <map>

#include "facelight/render/output.hpp"
#include "facelight/render/procedural.hpp"
#include "facelight/render/renderer.hpp"
#include "facelight/render/scene_presets.hpp"

namespace fg = facelight::gl;
namespace fo = facelight::output;
namespace fp = facelight::prt;
namespace fm = facelight::mesh;
using facelight::Vec3;

namespace {

struct Fixture {
  std::unique_ptr<fo::SurfacelessOutput> out;
  std::unique_ptr<fg::Renderer> renderer;
  fg::ObjectId id = 0;
  std::size_t triangles = 0;
};

/// ~100k triangles: 500 segments around × 100 rings × 2 + caps.
fm::Mesh bigModel() {
  fm::ColumnDrumParams p;
  p.flutes = 20;
  p.segmentsPerFlute = 25;
  p.rings = 100;
  p.height = 1.2f;
  return fm::columnDrum(p);
}

Fixture& fixture(int band) {
  static std::map<int, Fixture> cache;
  auto it = cache.find(band);
  if (it != cache.end()) return it->second;
  Fixture f;
  f.out = std::move(fo::SurfacelessOutput::create({1280, 720, std::nullopt, false}).value());
  (void)f.out->beginFrame();
  f.renderer = std::move(fg::Renderer::create(1280, 720).value());
  auto m = bigModel();
  f.triangles = m.triangleCount();
  fp::BakeSettings s;
  s.kind = fp::TransferKind::Unshadowed;  // the values do not change the frame cost; no rays needed
  s.maxBand = band;
  s.samples = 64;
  auto t = fp::bakeTransfer(m, s);
  f.id = f.renderer->addObject(fp::PrtAsset{std::move(m), std::move(t.value())}).value();
  fg::SkyLightOptions so;
  so.sunDirection = facelight::enuFromAzimuthZenith(facelight::degToRad(135), facelight::degToRad(45));
  so.skyBand = band;
  const auto light = fg::skyLight(so).value();
  (void)f.renderer->setLight(light);
  f.renderer->setCamera(fg::lookAt(Vec3(0, -3.5, 1.4), Vec3(0, 0, 0.6), 1280, 720, 1.0));
  f.renderer->setBackgroundColour(Vec3(0.5, 0.5, 0.45));
  return cache.emplace(band, std::move(f)).first->second;
}

double frameSeconds(Fixture& f) {
  const auto t0 = std::chrono::steady_clock::now();
  (void)f.out->beginFrame();
  (void)f.renderer->render(f.out->drawFramebuffer());
  (void)f.out->present();  // readBack off: glFinish
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

static void BM_Frame(benchmark::State& state) {
  auto& f = fixture(static_cast<int>(state.range(1)));
  f.renderer->setShadingModel(state.range(0) == 0 ? fg::ShadingModel::Transfer : fg::ShadingModel::Lambert);
  for (auto _ : state) state.SetIterationTime(frameSeconds(f));
  state.SetLabel(std::string(state.range(0) == 0 ? "transfer" : "lambert") + ", " + std::to_string(f.triangles) +
                 " triangles, 1280x720");
}
BENCHMARK(BM_Frame)
    ->Args({0, 2})
    ->Args({0, 8})
    ->Args({1, 2})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

static void BM_TransferVsLambert(benchmark::State& state) {
  auto& f = fixture(static_cast<int>(state.range(0)));
  double transfer = 0, lambert = 0;
  for (auto _ : state) {
    f.renderer->setShadingModel(fg::ShadingModel::Transfer);
    const double a = frameSeconds(f);
    f.renderer->setShadingModel(fg::ShadingModel::Lambert);
    const double b = frameSeconds(f);
    transfer += a;
    lambert += b;
    state.SetIterationTime(a + b);
  }
  const auto n = static_cast<double>(state.iterations());
  state.counters["transfer_ms"] = 1e3 * transfer / n;
  state.counters["lambert_ms"] = 1e3 * lambert / n;
  state.counters["ratio"] = transfer / lambert;
  state.SetLabel(std::to_string(f.triangles) + " triangles, 1280x720, band " + std::to_string(state.range(0)));
}
BENCHMARK(BM_TransferVsLambert)->Arg(2)->Arg(8)->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(3.0);

static void BM_LightingRotation(benchmark::State& state) {
  auto& f = fixture(8);
  facelight::Iso3 T = facelight::Iso3::Identity();
  double angle = 0;
  for (auto _ : state) {
    if (state.range(0) == 0) {  // a new pose every call: the rotation is computed
      angle += 0.01;
      T.linear() = Eigen::AngleAxisd(angle, Vec3::UnitZ()).toRotationMatrix();
      f.renderer->setObjectPose(f.id, T);
    }
    benchmark::DoNotOptimize(f.renderer->objectLighting(f.id));
  }
  state.SetLabel(state.range(0) == 0 ? "band 8, computed (object moving)" : "band 8, cached (object still)");
}
BENCHMARK(BM_LightingRotation)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

static void BM_SkippedRedraw(benchmark::State& state) {
  auto& f = fixture(2);
  (void)f.renderer->renderIfChanged(f.out->drawFramebuffer());
  for (auto _ : state) benchmark::DoNotOptimize(f.renderer->renderIfChanged(f.out->drawFramebuffer()));
}
BENCHMARK(BM_SkippedRedraw)->Unit(benchmark::kNanosecond);

BENCHMARK_MAIN();
