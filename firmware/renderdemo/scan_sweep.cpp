// facelight-renderdemo --scan-sweep: a scanned find at several budgets, error against run time, against a
// brute-force path-traced reference of the same scan under the same sky.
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
// Reference: the source mesh itself (not simplified) path-traced on the CPU, independent of render/gl
// (path_reference.hpp: per pixel of the same camera a primary ray, the source's full texture bilinear in linear light
// averaged over 4x4 rays across the pixel, a sun shadow ray, the sky integral by cosine-weighted rays — 512, smoke
// 256 — under the Preetham sky itself, sky::Sky::radiance with its ground below the horizon: the function the
// renderer's SH is projected from, as the bake report's reference, so that the rows' band truncation is error too;
// direct light only, as the Shadowed transfer baked; the ground plane traced with the shadow catcher's formula).
// Every picture is tone mapped with one exposure, the Reinhard log-average of the renderer's own best picture of the
// source (band 6, the full texture: gl::estimateToneMapping), so that a row's error is its picture's alone; that
// picture is also kept as the old self-reference (rms_vs_gl_band6). Error: RMS over pixels and R, G, B of the 8-bit
// sRGB picture minus the reference's (0-255). The light's share: the band-6 picture and the reference once more
// with a uniform texture. Per budget, the sky stored per vertex against traced per pixel: two more CPU pictures of
// the simplified mesh, the sky term traced per pixel and traced at the vertices and interpolated (the cpu_sky_*
// columns). CPU: the render thread's CPU clock around Renderer::render + glFinish with LP_NUM_THREADS=0 (llvmpipe
// rasterises on this thread), median of the timed frames after an untimed one; the reference's, the trace's CPU
// over its threads. pareto: no other row (the reference left out) has both a lower or equal error and CPU, one lower.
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
#include "facelight/render/sky.hpp"
#include "facelight/render/test_scan.hpp"
#include "facelight/render/texture.hpp"
#include "facelight/render/transfer.hpp"
#include "path_reference.hpp"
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
  int referenceSamples = 512;  ///< the path-traced reference's sky rays per pixel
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
    p.referenceSamples = 256;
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
  double vsGlBand6 = 0;  ///< RMS against the renderer's own band-6 picture of the source (the old reference)
  /// The budget's CPU pictures (path_reference.hpp) on the simplified mesh: the sky traced per pixel, the sky per
  /// vertex (interpolated), each against the reference, and per vertex against per pixel; < 0: not measured.
  double skyPerPixel = -1, skyPerVertex = -1, skyVertexVsPixel = -1;
};

/// The budget's per-pixel and per-vertex sky pictures (path_reference.hpp), on the budget's simplified mesh.
struct SkyStorage {
  double perPixel = 0, perVertex = 0, vertexVsPixel = 0, cpuS = 0;
};

tonemap::ReinhardUniforms uniformsOf(const gl::ToneMapping& t) {
  tonemap::ReinhardUniforms u;
  u.scale = static_cast<float>(t.key / std::max(t.logAverage, 1e-12));  // as the renderer sets uTmScale
  u.invWhite2 = static_cast<float>(1.0 / (t.white * t.white));
  u.encodeSrgb = true;
  return u;
}

/// A 4×4 texture of `t`'s mean colour (the mean in linear light, sRGB encoded).
mesh::TextureImage uniformTexture(const mesh::TextureImage& t) {
  Vec3 sum = Vec3::Zero();
  for (std::size_t i = 0; i + 2 < t.rgb.size(); i += 3)
    sum += Vec3(mesh::srgb8ToLinear(t.rgb[i]), mesh::srgb8ToLinear(t.rgb[i + 1]), mesh::srgb8ToLinear(t.rgb[i + 2]));
  const Vec3 mean = sum / std::max<double>(1.0, static_cast<double>(t.rgb.size() / 3));
  mesh::TextureImage out;
  out.width = out.height = 4;
  for (int i = 0; i < 16; ++i)
    for (int c = 0; c < 3; ++c)
      out.rgb.push_back(
          static_cast<std::uint8_t>(std::lround(255.0 * mesh::linearToSrgb(static_cast<float>(mean[c])))));
  return out;
}

void writePng(const std::filesystem::path& p, const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::imwrite(p.string(), bgr);
}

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

  // The renderer's own best picture of the source (band 6, full texture): the exposure every picture is drawn
  // with, and the old self-reference (the rms_vs_gl_band6 column).
  cv::Mat glBand6;
  gl::ToneMapping tone;
  prt::TransferSet sourceTransfer;
  {
    Row best;
    double bakeS = 0;
    auto t = bake(scan.mesh, kReferenceBand, bakeS);
    if (!t) return fail(t.error().message);
    sourceTransfer = std::move(*t);
    prt::PrtAsset asset{scan.mesh, sourceTransfer, textureOf(plan.sourceTexture)};
    auto picture = draw(asset, kReferenceBand, scene, plan.frames, best, tone, true);
    if (!picture) return fail(picture.error().message);
    glBand6 = *picture;
    std::fprintf(stderr, "%-40s cpu %7.2f ms/frame (bake %.1f s)\n", "gl: the source at band 6", best.cpuMs, bakeS);
  }
  // The reference: the source path-traced under the sky function itself (path_reference.hpp).
  const gl::Camera camera = gl::demoCamera(scene);
  const tonemap::ReinhardUniforms toneU = uniformsOf(tone);
  PathLight pathLight;
  {
    gl::SkyLightOptions so;
    so.sunDirection = enuFromAzimuthZenith(degToRad(scene.sunAzimuth_deg), degToRad(90.0 - scene.sunElevation_deg));
    so.turbidity = 3.0;
    so.skyBand = 0;  // the sun as the renderer receives it (the band changes only the SH)
    auto light = gl::skyLight(so);
    if (!light) return fail(light.error().message);
    sky::SkyParams sp2;
    sp2.sunDirection = so.sunDirection;
    sp2.turbidity = so.turbidity;
    auto skyModel = sky::Sky::create(sp2);
    if (!skyModel) return fail(skyModel.error().message);
    pathLight.sunDirection = light->sunDirection;
    pathLight.sunIrradiance = light->sunEnabled ? light->sunIrradiance : Vec3::Zero();
    pathLight.skyRadiance = [model = *skyModel](const Vec3& d) { return model.radiance(d); };
  }
  PathReferenceOptions po;
  po.skySamples = plan.referenceSamples;
  auto tracerOf = [&](const mesh::Mesh& m, const mesh::TextureImage& texture, const std::string& label) {
    PathReferenceOptions x = po;
    x.label = label;
    return PathReference::create(m, texture, pathLight, x);
  };
  struct Traced {
    cv::Mat picture;
    double cpuS = 0;
  };
  auto tracePicture = [&](const PathReference& tracer, std::span<const Vec3f> vertexSky = {}) -> Result<Traced> {
    auto img = tracer.image(camera, vertexSky);
    if (!img) return img.error();
    return Traced{toPicture(*img, toneU, scene.backgroundColour), img->cpuSeconds};
  };
  std::vector<Row> rows;
  cv::Mat reference;
  {
    Row ref;
    ref.name = "reference";
    ref.isReference = true;
    ref.triangles = scan.mesh.triangleCount();
    ref.vertices = scan.mesh.vertexCount();
    ref.band = -1;  // no SH: the sky function itself
    ref.texture = plan.sourceTexture;
    auto tracer = tracerOf(scan.mesh, scan.texture, "path reference");
    if (!tracer) return fail(tracer.error().message);
    auto traced = tracePicture(**tracer);
    if (!traced) return fail(traced.error().message);
    reference = traced->picture;
    ref.cpuMs = ref.cpuMsMax = 1000.0 * traced->cpuS;
    ref.vsGlBand6 = comparePictures(reference, glBand6).rms;
    writePng(o.outDir / "scan_reference.png", reference);
    writePng(o.outDir / "scan_gl_band6.png", glBand6);
    std::fprintf(stderr, "%-40s error %7.3f  cpu %7.0f ms (the trace; vs gl band 6 %.3f)\n", ref.name.c_str(), 0.0,
                 ref.cpuMs, ref.vsGlBand6);
    rows.push_back(ref);
  }
  // The light's share of the renderer's error: its band-6 picture of the source and the reference again, both with a
  // uniform texture (the source's mean colour): what differs is the light alone (SH sky, per-vertex transfer, the
  // shadow map's filter); the rest of the band-6 picture's error is the texture's filtering (mips, one sample).
  double lightOnly = 0;
  {
    const mesh::TextureImage flat = uniformTexture(scan.texture);
    prt::PrtAsset asset{scan.mesh, sourceTransfer, mesh::buildMips(flat, true)};
    Row scratch;
    auto picture = draw(asset, kReferenceBand, scene, 0, scratch, tone, false);
    if (!picture) return fail(picture.error().message);
    auto tracer = tracerOf(scan.mesh, flat, "path reference, uniform texture");
    if (!tracer) return fail(tracer.error().message);
    auto traced = tracePicture(**tracer);
    if (!traced) return fail(traced.error().message);
    lightOnly = comparePictures(*picture, traced->picture).rms;
    std::fprintf(stderr, "uniform texture: gl band 6 vs the reference %.3f\n", lightOnly);
  }
  // The budget's sky stored per vertex against traced per pixel, on its simplified mesh (the source's texture).
  auto skyStorage = [&](const mesh::Mesh& m) -> Result<SkyStorage> {
    auto tracer =
        tracerOf(m, scan.texture, "per-pixel / per-vertex sky, " + std::to_string(m.triangleCount()) + " triangles");
    if (!tracer) return tracer.error();
    auto perPixel = tracePicture(**tracer);
    if (!perPixel) return perPixel.error();
    const std::vector<Vec3f> ev = (*tracer)->vertexSkyIrradiance();
    auto perVertex = tracePicture(**tracer, ev);
    if (!perVertex) return perVertex.error();
    SkyStorage out;
    out.perPixel = comparePictures(perPixel->picture, reference).rms;
    out.perVertex = comparePictures(perVertex->picture, reference).rms;
    out.vertexVsPixel = comparePictures(perVertex->picture, perPixel->picture).rms;
    out.cpuS = perPixel->cpuS + perVertex->cpuS;
    return out;
  };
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
    auto storage = skyStorage(m);
    if (!storage) return fail(storage.error().message);
    std::fprintf(stderr,
                 "%zu triangles: cpu sky per pixel %.3f, per vertex %.3f, vertex vs pixel %.3f (pictures %.1f s CPU)\n",
                 m.triangleCount(), storage->perPixel, storage->perVertex, storage->vertexVsPixel, storage->cpuS);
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
        row.vsGlBand6 = comparePictures(*picture, glBand6).rms;
        row.skyPerPixel = storage->perPixel;
        row.skyPerVertex = storage->perVertex;
        row.skyVertexVsPixel = storage->vertexVsPixel;
        std::fprintf(stderr, "%-40s error %7.3f  cpu %7.2f ms/frame  (vs gl band 6 %.3f)\n", row.name.c_str(),
                     row.error, row.cpuMs, row.vsGlBand6);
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
  auto measured = [](double v) { return v < 0 ? std::string() : std::to_string(v); };
  {
    std::ofstream csv(o.outDir / "scan_budget.csv");
    csv << "setting,is_default,error,error_unit,cpu_ms,triangles,vertices,bands,texture,is_reference,pareto,"
           "cpu_ms_max,bake_s,bake_samples,frames,width,height,rms_vs_gl_band6,cpu_sky_per_pixel_rms,"
           "cpu_sky_per_vertex_rms,cpu_sky_vertex_vs_pixel_rms,reference_sky_samples\n";
    char line[400];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "%s,%d,%.4f,8-bit sRGB RMS,%.3f,%zu,%zu,%d,%d,%d,%d,%.3f,%.2f,%d,%d,%d,%d,%.4f,",
                    r.name.c_str(), r.isDefault ? 1 : 0, r.error, r.cpuMs, r.triangles, r.vertices, r.band, r.texture,
                    r.isReference ? 1 : 0, r.pareto ? 1 : 0, r.cpuMsMax, r.bakeS, plan.bakeSamples, plan.frames,
                    plan.width, plan.height, r.vsGlBand6);
      csv << line << measured(r.skyPerPixel) << ',' << measured(r.skyPerVertex) << ',' << measured(r.skyVertexVsPixel)
          << ',' << plan.referenceSamples << '\n';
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
       << "band, one sample per pixel. Reference: the unsimplified source path-traced on the CPU "
       << "(firmware/renderdemo/path_reference.hpp: a primary ray per pixel, the texture bilinear, a sun shadow ray, "
       << plan.referenceSamples << " cosine-weighted sky rays under the Preetham sky itself, no SH; the shadow "
       << "catcher's formula on the ground), tone mapped with the exposure every row is drawn with (the renderer's "
       << "band-6 picture of the source: `vs GL band 6`, the old self-reference). Error: 8-bit sRGB RMS against "
       << "it; CPU: render + glFinish on the render thread, LP_NUM_THREADS=0, median of " << plan.frames
       << " frames (the reference's: the trace's CPU, all threads). Size `" << o.size << "`: " << rows.size()
       << " rows in " << std::lround(seconds) << " s.\n\n"
       << "| setting | default | Pareto | error (8-bit RMS) | vs GL band 6 | CPU ms/frame | vertices |\n"
       << "|---|---|---|---|---|---|---|\n";
    char line[300];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "| %s | %s | %s | %.3f | %.3f | %.2f | %zu |\n", r.name.c_str(),
                    r.isDefault ? "yes" : "", r.pareto ? "yes" : "", r.error, r.vsGlBand6, r.cpuMs, r.vertices);
      md << line;
    }
    std::snprintf(line, sizeof line,
                  "%.3f levels from the reference; with a uniform texture (the source's mean colour) "
                  "in both, %.3f",
                  rows.front().vsGlBand6, lightOnly);
    md << "\nThe renderer's best picture (the source at band 6 with its full texture) is " << line
       << ": that is its light's error (SH sky, per-vertex transfer, the shadow map's filter), the rest is its "
       << "texture's filtering (trilinear mips at one sample per pixel against the reference's texture averaged over "
       << "the pixel, " << po.albedoSubsamples << "x" << po.albedoSubsamples << " rays).\n";
    md << "\n## Per-vertex against per-texel transfer\n\n"
       << "Per budget, two more CPU pictures of the simplified mesh (the source's texture, the sun's shadow traced "
       << "per pixel): the sky term traced per pixel (what a per-texel transfer at the screen's rate would give) "
       << "and the sky term traced at the vertices and interpolated (what per-vertex transfer stores; no SH in "
       << "either). `vertex vs pixel` is what per-vertex storage costs in the picture; the GL error is the row's "
       << "at band " << kDefaultBand << " and the largest texture.\n\n"
       << "| triangles | vertices | GL error | sky per pixel | sky per vertex | vertex vs pixel |\n"
       << "|---|---|---|---|---|---|\n";
    for (const auto& r : rows) {
      if (r.isReference || r.band != kDefaultBand || r.texture != plan.textures.back()) continue;
      std::snprintf(line, sizeof line, "| %zu | %zu | %.3f | %.3f | %.3f | %.3f |\n", r.triangles, r.vertices, r.error,
                    r.skyPerPixel, r.skyPerVertex, r.skyVertexVsPixel);
      md << line;
    }
  }
  std::printf("wrote %s/scan_budget.{csv,md} (%zu rows, %.1f s)\n", o.outDir.string().c_str(), rows.size(), seconds);
  return 0;
}

}  // namespace facelight::renderdemo
