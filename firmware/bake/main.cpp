// facelight-bake MODEL --bands N --samples S -o OUT.flprt     a procedural site model (column_drum, arch,
//   wall_stretch): version-1 asset, as before
// facelight-bake SCAN -o find.flprt [--triangles N] [--texture PX] [--unit m|cm|mm] [--up auto|y|z] [--place F]
//   [--report F.json] [--max-file-mib M]: a scanned find (glTF / OBJ / PLY through assimp) with its colour,
//   simplified, texture mipmapped, baked: version-2 asset (scan.cpp)
// facelight-bake --make-test-scan DIR: the deterministic textured test vessel as .glb, .obj(+mtl+png), .ply
// facelight-bake report [--model arch] [--out-dir docs/reports]   (report.cpp)
//   also the bands x samples sweep: [--sweep-bands 1,2,3] [--sweep-samples 256,4096] [--sweep-only]
// Splits each pass over vertex ranges across threads (the result does not depend on the split: tests/prt) and
// draws a progress bar on stderr.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "bake_loop.hpp"
#include "facelight/render/prt_asset.hpp"
#include "facelight/render/scene_presets.hpp"
#include "facelight/render/transfer.hpp"
#include "report.hpp"
#include "scan.hpp"

int main(int argc, char** argv) {
  using namespace facelight;
  std::string model, out, kind = "shadowed", backend = "best";
  prt::BakeSettings s;
  s.maxBand = 3;
  s.samples = 4096;
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  bool yUp = true;
  bake::ScanOptions so;
  std::string unit = "m", up = "auto", makeTestScan;
  std::size_t maxFileMib = 1024, testScanTriangles = 20000;
  int testScanTexture = 1024;
  bool noLockBorder = false, keepOrigin = false;
  CLI::App app{"Bake per-vertex SH transfer (PRT) of a model or a scanned find into a .flprt asset"};
  app.add_option("model", model, "a glTF/OBJ/PLY scan, or column_drum | arch | wall_stretch");
  app.add_option("--bands", s.maxBand, "highest SH band L ((L+1)^2 coefficients)")->capture_default_str();
  app.add_option("--samples", s.samples, "directions per vertex (rounded down to a square)")->capture_default_str();
  app.add_option("--kind", kind, "unshadowed | shadowed | interreflected")->capture_default_str();
  app.add_option("--bounces", s.bounces, "interreflection bounces")->capture_default_str();
  app.add_option("--seed", s.seed, "seed of the stratified jitter")->capture_default_str();
  app.add_option("--ray-offset", s.rayOffset, "shadow-ray offset, fraction of the bounding radius")
      ->capture_default_str();
  app.add_option("--threads", threads, "worker threads")->capture_default_str();
  app.add_option("--backend", backend, "best | embree | brute-force")->capture_default_str();
  CLI::Option* yUpOpt =
      app.add_option("--y-up", yUp, "(old spelling of --up y / --up z) the file is y-up: rotate to z-up");
  app.add_option("-o,--output", out, "the .flprt asset to write");
  // A scan's options.
  app.add_option("--triangles", so.triangles, "scan: the triangle budget (meshoptimizer)")->capture_default_str();
  app.add_option("--texture", so.texturePx, "scan: the texture's longer side at most PX texels (mips below)")
      ->capture_default_str();
  CLI::Option* unitOpt = app.add_option("--unit", unit, "scan: the file's unit, m | cm | mm")->capture_default_str();
  app.add_option("--up", up, "scan: the file's up axis, auto (glTF: y; OBJ, PLY: y, said) | y | z")
      ->capture_default_str();
  app.add_option("--max-file-mib", maxFileMib, "scan: refuse a file above this size before reading it")
      ->capture_default_str();
  app.add_option("--report", so.report, "scan: write the numbers (times, peak memory, errors) as JSON here");
  app.add_option("--place", so.place, "scan: check this find.toml against the asset (written as a template if absent)");
  app.add_flag("--no-lock-border", noLockBorder, "scan: let the simplifier move the open border");
  app.add_flag("--keep-origin", keepOrigin, "scan: keep the file's origin (default: x, y centred, base on z = 0)");
  app.add_option("--error-samples", so.errorSamples, "scan: points per direction of the sampled distance")
      ->capture_default_str();
  app.add_option("--make-test-scan", makeTestScan, "write the test vessel (.glb, .obj+.mtl+.png, .ply) to DIR");
  app.add_option("--test-scan-triangles", testScanTriangles, "the test vessel's triangles")->capture_default_str();
  app.add_option("--test-scan-texture", testScanTexture, "the test vessel's texture size")->capture_default_str();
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
  if (!makeTestScan.empty()) return bake::runMakeTestScan(makeTestScan, testScanTriangles, testScanTexture);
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
  if (!m) {
    // A scan: glTF / OBJ / PLY.
    auto u = mesh::unitFromString(unit);
    auto a = mesh::upAxisFromString(up);
    if (!u || !a) {
      std::fprintf(stderr, "facelight-bake: %s\n", (!u ? u.error() : a.error()).message.c_str());
      return 2;
    }
    so.input = model;
    so.output = out;
    so.import.unit = *u;
    so.import.unitGiven = unitOpt->count() > 0;
    so.import.up = *a;
    if (yUpOpt->count() > 0 && up == "auto") so.import.up = yUp ? mesh::UpAxis::Y : mesh::UpAxis::Z;
    so.import.maxFileBytes = static_cast<std::uint64_t>(maxFileMib) << 20;
    so.bake = s;
    so.threads = threads;
    so.backend = rb;
    so.lockBorder = !noLockBorder;
    so.recentre = !keepOrigin;
    so.commandLine = ro.commandLine;
    if (so.triangles == 0 || so.texturePx < 1) {
      std::fprintf(stderr, "facelight-bake: --triangles and --texture must be at least 1\n");
      return 2;
    }
    return bake::runScanBake(so);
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
  const bake::BakeRun run = bake::runBake(b, threads);
  const double seconds = run.seconds;
  prt::PrtAsset asset{std::move(m.value()), b.result()};
  if (Status st = prt::writeAsset(asset, out, prt::kAssetVersionV1); !st) {
    std::fprintf(stderr, "facelight-bake: %s\n", st.error().message.c_str());
    return 1;
  }
  std::printf("wrote %s: %zu vertices, band %d, %d channel(s), %.3f s, %llu rays (%.2f Mrays/s)\n", out.c_str(), n,
              s.maxBand, asset.transfer.channels, seconds, static_cast<unsigned long long>(run.rays),
              seconds > 0 ? static_cast<double>(run.rays) / seconds / 1e6 : 0.0);
  return 0;
}
