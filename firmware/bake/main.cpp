// facelight-bake MODEL --bands N --samples S -o OUT.flprt
// facelight-bake report [--model arch] [--out-dir docs/reports]   (report.cpp)
//   also the bands x samples sweep: [--sweep-bands 1,2,3] [--sweep-samples 256,4096] [--sweep-only]
//   MODEL: a glTF / OBJ / PLY file (assimp), or a procedural site model: column_drum, arch, wall_stretch.
// Splits each pass over vertex ranges across threads (the result does not depend on the split: tests/prt) and
// draws a progress bar on stderr.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "facelight/render/mesh_import.hpp"
#include "facelight/render/prt_asset.hpp"
#include "facelight/render/scene_presets.hpp"
#include "facelight/render/transfer.hpp"
#include "report.hpp"

namespace {

void drawBar(std::size_t done, std::size_t total, double seconds, std::uint64_t rays, bool tty) {
  const int width = 40;
  const double f = total == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total);
  const int fill = static_cast<int>(f * width);
  std::string bar(static_cast<std::size_t>(fill), '#');
  bar.resize(width, ' ');
  std::fprintf(stderr, "%s[%s] %5.1f%%  %zu/%zu vertex passes  %.2f Mrays/s%s", tty ? "\r" : "", bar.c_str(), 100.0 * f,
               done, total, seconds > 0 ? static_cast<double>(rays) / seconds / 1e6 : 0.0, tty ? "" : "\n");
  std::fflush(stderr);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace facelight;
  std::string model, out, kind = "shadowed", backend = "best";
  prt::BakeSettings s;
  s.maxBand = 3;
  s.samples = 4096;
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  bool yUp = true;
  CLI::App app{"Bake per-vertex SH transfer (PRT) of a model into a .flprt asset"};
  app.add_option("model", model, "glTF/OBJ/PLY file, or column_drum | arch | wall_stretch");
  app.add_option("--bands", s.maxBand, "highest SH band L ((L+1)^2 coefficients)")->capture_default_str();
  app.add_option("--samples", s.samples, "directions per vertex (rounded down to a square)")->capture_default_str();
  app.add_option("--kind", kind, "unshadowed | shadowed | interreflected")->capture_default_str();
  app.add_option("--bounces", s.bounces, "interreflection bounces")->capture_default_str();
  app.add_option("--seed", s.seed, "seed of the stratified jitter")->capture_default_str();
  app.add_option("--ray-offset", s.rayOffset, "shadow-ray offset, fraction of the bounding radius")
      ->capture_default_str();
  app.add_option("--threads", threads, "worker threads")->capture_default_str();
  app.add_option("--backend", backend, "best | embree | brute-force")->capture_default_str();
  app.add_option("--y-up", yUp, "the file is y-up (glTF, most OBJ): rotate to z-up")->capture_default_str();
  app.add_option("-o,--output", out, "the .flprt asset to write");
  facelight::bake::ReportOptions ro;
  CLI::App* report = app.add_subcommand(
      "report", "transfer error of SH order 1..8 vs brute force, bake/frame time; error vs bake CPU, bands x samples");
  report->add_option("--model", ro.model, "column_drum | arch | wall_stretch")->capture_default_str();
  report->add_option("--reference-samples", ro.referenceSamples)->capture_default_str();
  report->add_option("--bake-samples", ro.bakeSamples)->capture_default_str();
  report->add_option("--frames", ro.frames)->capture_default_str();
  report->add_option("--out-dir", ro.outDir, "where the .md, .csv and .png go")->capture_default_str();
  report->add_option("--sweep-bands", ro.sweepBands, "bands L of the bands x samples sweep (prt_bake_sweep.csv)")
      ->delimiter(',')
      ->capture_default_str();
  report->add_option("--sweep-samples", ro.sweepSamples, "directions per vertex of the sweep")
      ->delimiter(',')
      ->capture_default_str();
  report->add_option("--sweep-reference-samples", ro.sweepReferenceSamples, "the sweep's brute-force reference")
      ->capture_default_str();
  report->add_option("--sweep-repeats", ro.sweepRepeats, "bakes per setting (the CPU time is their median)")
      ->capture_default_str();
  report->add_flag("--sweep-only", ro.sweepOnly, "only the sweep (no prt_order_report.*)");
  CLI11_PARSE(app, argc, argv);
  for (int i = 0; i < argc; ++i) ro.commandLine += (i ? " " : "") + std::string(i ? argv[i] : "facelight-bake");
  if (report->parsed()) return facelight::bake::runReport(ro);
  if (model.empty() || out.empty()) {
    std::fprintf(stderr, "facelight-bake: MODEL and -o OUT are required (or use the 'report' subcommand)\n");
    return 2;
  }

  auto k = prt::transferKindFromString(kind);
  if (!k) {
    std::fprintf(stderr, "facelight-bake: %s\n", k.error().message.c_str());
    return 2;
  }
  s.kind = *k;
  prt::RayBackend rb = prt::RayBackend::Best;
  if (backend == "embree") {
    rb = prt::RayBackend::Embree;
  } else if (backend == "brute-force") {
    rb = prt::RayBackend::BruteForce;
  } else if (backend != "best") {
    std::fprintf(stderr, "facelight-bake: --backend '%s': expected best, embree or brute-force\n", backend.c_str());
    return 2;
  }
  Result<mesh::Mesh> m = gl::siteModel(model);
  if (!m) m = mesh::importMesh(model, yUp);
  if (!m) {
    std::fprintf(stderr, "facelight-bake: %s\n", m.error().message.c_str());
    return 1;
  }
  auto baker = prt::TransferBaker::create(*m, s, rb);
  if (!baker) {
    std::fprintf(stderr, "facelight-bake: %s\n", baker.error().message.c_str());
    return 1;
  }
  prt::TransferBaker& b = *baker.value();
  const std::size_t n = b.vertexCount();
  std::fprintf(
      stderr, "facelight-bake: '%s': %zu vertices, %zu triangles, %s transfer, band %d, %zu samples, %s, %u threads\n",
      model.c_str(), n, m->triangleCount(), std::string(prt::toString(s.kind)).c_str(), s.maxBand, b.samples().size(),
      s.kind == prt::TransferKind::Unshadowed ? "no rays" : std::string(b.backend()).c_str(), threads);
  const bool tty = ::isatty(2) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<std::uint64_t> rays{0};
  std::atomic<std::size_t> done{0};
  const std::size_t total = n * static_cast<std::size_t>(b.passes());
  const std::size_t chunk = 64;
  for (int pass = 0; pass < b.passes(); ++pass) {
    std::atomic<std::size_t> next{0};
    auto work = [&] {
      for (;;) {
        const std::size_t first = next.fetch_add(chunk);
        if (first >= n) return;
        rays += b.run(pass, first, first + chunk);
        done += std::min(chunk, n - first);
      }
    };
    std::vector<std::thread> pool;
    for (unsigned i = 1; i < threads; ++i) pool.emplace_back(work);
    // The main thread works too, and redraws the bar between its chunks.
    auto lastDraw = std::chrono::steady_clock::now();
    for (;;) {
      const std::size_t first = next.fetch_add(chunk);
      if (first >= n) break;
      rays += b.run(pass, first, first + chunk);
      done += std::min(chunk, n - first);
      const auto now = std::chrono::steady_clock::now();
      if (now - lastDraw > std::chrono::milliseconds(tty ? 100 : 2000)) {
        drawBar(done, total, std::chrono::duration<double>(now - t0).count(), rays, tty);
        lastDraw = now;
      }
    }
    for (auto& t : pool) t.join();
    b.endPass(pass);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  drawBar(total, total, seconds, rays, tty);
  if (tty) std::fprintf(stderr, "\n");
  prt::PrtAsset asset{std::move(m.value()), b.result()};
  if (Status st = prt::writeAsset(asset, out); !st) {
    std::fprintf(stderr, "facelight-bake: %s\n", st.error().message.c_str());
    return 1;
  }
  std::printf("wrote %s: %zu vertices, band %d, %d channel(s), %.3f s, %llu rays (%.2f Mrays/s)\n", out.c_str(), n,
              s.maxBand, asset.transfer.channels, seconds, static_cast<unsigned long long>(rays.load()),
              seconds > 0 ? static_cast<double>(rays.load()) / seconds / 1e6 : 0.0);
  return 0;
}
