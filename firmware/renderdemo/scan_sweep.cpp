// facelight-renderdemo --scan-sweep: a scanned find at several budgets, error against run time.
//
// The scan: the project's deterministic textured test vessel (render/mesh test_scan.hpp, 0.6 m) made at a source
// size (report: ~200k triangles with a 2048² texture; smoke: ~20k, 512²), taken through what facelight-bake does to a
// scan (scan.cpp): simplified to the row's triangle budget (mesh::simplify, meshoptimizer), its texture downsized to
// the row's size with its mip chain (linear light), shadowed transfer baked (Embree, one thread) — then drawn by the
// back path's renderer as the daemon draws a find: at the origin of the marker, a clear Preetham sky (turbidity 3)
// with the sun at azimuth 135°, elevation 40° as the directional sun with its shadow map (2048, rendered every timed
// frame) and the sky's SH up to the row's band (the transfer's band: both are what "bands" sets), the shadow catcher,
// a flat background, the camera framed on the vessel (gl::frameFind), at the daemon's 640x360 (smoke 320x180),
// one sample per pixel (the daemon's default).
//
// Reference: the source mesh itself (not simplified), band 6 (sky and transfer), the source's full texture, baked with
// the same directions per vertex, drawn with the same camera and size; every row is drawn with the reference's
// exposure (its Reinhard log-average), so that a row's error is its picture's alone. Error: RMS over pixels and R, G, B
// of the 8-bit sRGB picture minus the reference's (0-255). CPU: the render thread's CPU clock around Renderer::render +
// glFinish with LP_NUM_THREADS=0 (llvmpipe rasterises on this thread), median of the timed frames after an
// untimed one. pareto: no other row (the reference left out) has both a lower or equal error and CPU, one lower.
#include "scan_sweep.hpp"

#include <GLES3/gl3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "facelight/render/output.hpp"
#include "facelight/render/renderer.hpp"
#include "facelight/render/scene_presets.hpp"
#include "facelight/render/simplify.hpp"
#include "facelight/render/test_scan.hpp"
#include "facelight/render/texture.hpp"
#include "facelight/render/transfer.hpp"
#include "sweep.hpp"

namespace facelight::renderdemo {
namespace {

// What facelight-bake gives a scan by default (firmware/bake/main.cpp: --triangles 100000 --texture 1024 --bands 3).
constexpr std::size_t kDefaultTriangles = 100000;
constexpr int kDefaultTexture = 1024;
constexpr int kDefaultBand = 3;
constexpr int kReferenceBand = 6;

struct Plan {
  std::size_t sourceTriangles = 200000;
  int sourceTexture = 2048;
  std::vector<std::size_t> triangles{5000, 20000, 100000};
  std::vector<int> bands{2, 3};
  std::vector<int> textures{256, 1024};
  int bakeSamples = 1024;
  int width = 640, height = 360;
  int frames = 10;
};

Plan planFor(const std::string& size) {
  Plan p;
  if (size == "smoke") {
    p.sourceTriangles = 20000;
    p.sourceTexture = 512;
    p.triangles = {2000, 8000};
    p.textures = {128, 512};
    p.bakeSamples = 256;
    p.width = 320;
    p.height = 180;
    p.frames = 2;
  }
  return p;
}

struct Row {
  std::string name;
  std::size_t triangles = 0, vertices = 0;
  int band = 0, texture = 0;
  bool isDefault = false, isReference = false, pareto = false;
  double error = 0, cpuMs = 0, cpuMsMax = 0, bakeS = 0;
};

/// Draws `asset` `frames` + 1 times (the first untimed); returns the last picture (RGB) and fills the row's times.
/// `tone`: the reference's exposure, every row is drawn with it (a row's error is its picture's, not another
/// log-average over another set of vertices); `ownTone`: estimated from `asset` into `tone` (the reference).
Result<cv::Mat> draw(const prt::PrtAsset& asset, int band, const gl::DemoScene& scene, int frames, Row& row,
                     gl::ToneMapping& tone, bool ownTone) {
  auto out = output::SurfacelessOutput::create({scene.width, scene.height, std::nullopt, false});
  if (!out) return out.error();
  if (Status st = (*out)->beginFrame(); !st) return st.error();
  gl::RendererOptions ro;
  ro.reuseShadowMap = false;  // every timed frame draws its shadow map (a frame whose sun or find moved)
  ro.maxBand = band;
  auto r = gl::Renderer::create(scene.width, scene.height, ro);
  if (!r) return r.error();
  auto id = (*r)->addObject(asset);
  if (!id) return id.error();
  (*r)->setObjectPose(*id, Iso3::Identity());
  (*r)->setCamera(gl::demoCamera(scene));
  (*r)->setBackgroundColour(scene.backgroundColour);
  gl::SkyLightOptions so;
  so.sunDirection = enuFromAzimuthZenith(degToRad(scene.sunAzimuth_deg), degToRad(90.0 - scene.sunElevation_deg));
  so.turbidity = 3.0;
  so.skyBand = band;
  auto light = gl::skyLight(so);
  if (!light) return light.error();
  if (Status st = (*r)->setLight(*light); !st) return st.error();
  if (ownTone) tone = gl::estimateToneMapping(asset, Iso3::Identity(), *light);
  (*r)->setToneMapping(tone);
  std::vector<double> cpu;
  cv::Mat picture;
  for (int f = 0; f <= frames; ++f) {
    if (Status st = (*out)->beginFrame(); !st) return st.error();
    const double c0 = threadCpuMs();
    if (Status st = (*r)->render((*out)->drawFramebuffer()); !st) return st.error();
    glFinish();
    if (f > 0) cpu.push_back(threadCpuMs() - c0);
    if (f == frames) {
      auto drawn = (*out)->readDrawn();
      if (!drawn) return drawn.error();
      const cv::Mat rgba(drawn->height, drawn->width, CV_8UC4, drawn->pixels.data());
      cv::cvtColor(rgba, picture, cv::COLOR_RGBA2RGB);
    }
    if (Status st = (*out)->present(); !st) return st.error();
  }
  row.cpuMs = median(cpu);
  row.cpuMsMax = cpu.empty() ? 0.0 : *std::max_element(cpu.begin(), cpu.end());
  return picture;
}

}  // namespace

int runScanSweep(const ScanSweepOptions& o) {
  if (o.size != "smoke" && o.size != "report") {
    std::fprintf(stderr, "facelight-renderdemo: --scan-sweep-size '%s': smoke or report\n", o.size.c_str());
    return 2;
  }
  ::setenv("LP_NUM_THREADS", "0", 1);  // before any EGL display exists
  const Plan plan = planFor(o.size);
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  std::filesystem::create_directories(o.outDir, ec);
  if (ec) {
    std::fprintf(stderr, "facelight-renderdemo: cannot create '%s': %s\n", o.outDir.string().c_str(),
                 ec.message().c_str());
    return 1;
  }
  auto fail = [](const std::string& what) {
    std::fprintf(stderr, "facelight-renderdemo: --scan-sweep: %s\n", what.c_str());
    return 1;
  };
  mesh::TestScanParams sp = mesh::testScanParamsFor(plan.sourceTriangles);
  sp.texturePx = plan.sourceTexture;
  mesh::TestScan scan = mesh::makeTestScan(sp);
  scan.mesh.colours.clear();  // a textured scan's asset carries its texture, not colours (as facelight-bake)
  std::fprintf(stderr, "scan: the test vessel, %zu triangles, %zu vertices, texture %dx%d\n", scan.mesh.triangleCount(),
               scan.mesh.vertexCount(), scan.texture.width, scan.texture.height);
  auto bake = [&](const mesh::Mesh& m, int band, double& seconds) -> Result<prt::TransferSet> {
    prt::BakeSettings b;
    b.kind = prt::TransferKind::Shadowed;
    b.maxBand = band;
    b.samples = plan.bakeSamples;
    const auto b0 = std::chrono::steady_clock::now();
    auto t = prt::bakeTransfer(m, b);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - b0).count();
    return t;
  };
  std::map<int, mesh::TextureMips> textures;
  auto textureOf = [&](int px) -> const mesh::TextureMips& {
    if (!textures.contains(px)) textures.emplace(px, mesh::buildMips(mesh::downsize(scan.texture, px), true));
    return textures.at(px);
  };
  gl::DemoScene scene;
  scene.width = plan.width;
  scene.height = plan.height;
  scene.cameraAzimuth_deg = 200;
  gl::frameFind(scene, mesh::bounds(scan.mesh), Iso3::Identity());

  // The reference.
  std::vector<Row> rows;
  cv::Mat reference;
  gl::ToneMapping tone;
  {
    Row ref;
    ref.name = "reference";
    ref.isReference = true;
    ref.triangles = scan.mesh.triangleCount();
    ref.vertices = scan.mesh.vertexCount();
    ref.band = kReferenceBand;
    ref.texture = plan.sourceTexture;
    auto t = bake(scan.mesh, kReferenceBand, ref.bakeS);
    if (!t) return fail(t.error().message);
    prt::PrtAsset asset{scan.mesh, std::move(*t), textureOf(plan.sourceTexture)};
    auto picture = draw(asset, kReferenceBand, scene, plan.frames, ref, tone, true);
    if (!picture) return fail(picture.error().message);
    reference = *picture;
    std::fprintf(stderr, "%-40s error %7.3f  cpu %7.2f ms/frame (bake %.1f s)\n", ref.name.c_str(), 0.0, ref.cpuMs,
                 ref.bakeS);
    rows.push_back(ref);
  }
  const std::size_t defaultTriangles = o.size == "smoke" ? plan.triangles.back() : kDefaultTriangles;
  const int defaultTexture = o.size == "smoke" ? plan.textures.back() : kDefaultTexture;
  for (std::size_t tris : plan.triangles) {
    mesh::SimplifyOptions so;
    so.targetTriangles = tris;
    auto simp = mesh::simplify(scan.mesh, so);
    if (!simp) return fail(simp.error().message);
    const mesh::Mesh& m = simp->mesh;
    // One bake at the highest band per budget: a lower band's transfer is its first coefficients (the same
    // directions' projection), which is what the renderer draws when its band is lower.
    const int bakeBand = *std::max_element(plan.bands.begin(), plan.bands.end());
    double bakeS = 0;
    auto t = bake(m, bakeBand, bakeS);
    if (!t) return fail(t.error().message);
    for (int band : plan.bands) {
      for (int px : plan.textures) {
        Row row;
        row.triangles = m.triangleCount();
        row.vertices = m.vertexCount();
        row.band = band;
        row.texture = px;
        row.bakeS = bakeS;
        row.name =
            "triangles=" + std::to_string(tris) + " bands=" + std::to_string(band) + " texture=" + std::to_string(px);
        row.isDefault = tris == defaultTriangles && band == kDefaultBand && px == defaultTexture;
        prt::PrtAsset asset{m, *t, textureOf(px)};
        auto picture = draw(asset, band, scene, plan.frames, row, tone, false);
        if (!picture) return fail(picture.error().message);
        row.error = comparePictures(*picture, reference).rms;
        std::fprintf(stderr, "%-40s error %7.3f  cpu %7.2f ms/frame\n", row.name.c_str(), row.error, row.cpuMs);
        rows.push_back(row);
      }
    }
  }
  for (auto& r : rows) {
    if (r.isReference) continue;
    r.pareto = std::none_of(rows.begin(), rows.end(), [&](const Row& q) {
      return !q.isReference && &q != &r && q.error <= r.error && q.cpuMs <= r.cpuMs &&
             (q.error < r.error || q.cpuMs < r.cpuMs);
    });
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  {
    std::ofstream csv(o.outDir / "scan_budget.csv");
    csv << "setting,is_default,error,error_unit,cpu_ms,triangles,vertices,bands,texture,is_reference,pareto,"
           "cpu_ms_max,bake_s,bake_samples,frames,width,height\n";
    char line[400];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "%s,%d,%.4f,8-bit sRGB RMS,%.3f,%zu,%zu,%d,%d,%d,%d,%.3f,%.2f,%d,%d,%d,%d\n",
                    r.name.c_str(), r.isDefault ? 1 : 0, r.error, r.cpuMs, r.triangles, r.vertices, r.band, r.texture,
                    r.isReference ? 1 : 0, r.pareto ? 1 : 0, r.cpuMsMax, r.bakeS, plan.bakeSamples, plan.frames,
                    plan.width, plan.height);
      csv << line;
    }
  }
  {
    std::ofstream md(o.outDir / "scan_budget.md");
    md << "```sh\n"
       << (o.commandLine.empty() ? "facelight-renderdemo --scan-sweep " + o.outDir.string() : o.commandLine)
       << "\n```\n\n# A scanned find's budget: error against CPU per frame\n\n"
       << "The test vessel (render/mesh test_scan.hpp) at " << rows.front().triangles << " triangles with a "
       << plan.sourceTexture << " px texture, simplified to each budget, texture downsized with mips, shadowed "
       << "transfer from " << plan.bakeSamples << " directions, drawn at " << plan.width << "x" << plan.height
       << " under a clear sky (sun 135°/40°, its shadow map every frame) with the sky and transfer to the row's "
       << "band, one sample per pixel. Reference: the unsimplified source, band " << kReferenceBand
       << ", the full texture; every row drawn with its exposure. Error: 8-bit sRGB RMS against it; CPU: render + "
          "glFinish on the render thread, "
       << "LP_NUM_THREADS=0, median of " << plan.frames << " frames. Size `" << o.size << "`: " << rows.size()
       << " rows in " << std::lround(seconds) << " s.\n\n"
       << "| setting | default | Pareto | error (8-bit RMS) | CPU ms/frame | vertices |\n|---|---|---|---|---|---|\n";
    char line[300];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "| %s | %s | %s | %.3f | %.2f | %zu |\n", r.name.c_str(),
                    r.isDefault ? "yes" : "", r.pareto ? "yes" : "", r.error, r.cpuMs, r.vertices);
      md << line;
    }
  }
  std::printf("wrote %s/scan_budget.{csv,md} (%zu rows, %.1f s)\n", o.outDir.string().c_str(), rows.size(), seconds);
  return 0;
}

}  // namespace facelight::renderdemo
