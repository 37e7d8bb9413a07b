// facelight-renderdemo --sweep: one fixed scene — the daemon's default find (column_drum, procedural, baked at
// start), a clear sun at azimuth 135° and elevation 40° (Preetham, turbidity 3), a flat background colour — drawn at
// each setting the back path's renderer exposes, one knob at a time from the daemon's defaults, and compared with
// the best setting's picture.
//
// Error: RMS over pixels and R, G, B of the 8-bit sRGB picture minus the reference picture (0–255 units), the
// reference resampled to the setting's size with pixel-area averaging (cv::INTER_AREA) where the sizes differ.
// Time: the render thread's CPU clock (CLOCK_THREAD_CPUTIME_ID) around Renderer::render + glFinish, median over the
// frames, with LP_NUM_THREADS=0 set before EGL is initialised, so llvmpipe rasterises on this thread (its CPU is in
// the clock). The read-back is outside the timing.
//
// What the daemon sets (firmware/daemon/src/back_path.cpp, BackPathSettings, facelightd.cpp): RendererOptions at
// their defaults (shadow map 2048, transfer shading, shadow catcher on, shadow-map reuse decided per frame by the
// scene policy), the sky through gl::skyLight with skyBand −1 (render/sky's plan: sun → bands 0..2 of sky plus the
// directional sun with its shadow pass), a procedural find's transfer baked at create() at band 3 with 256
// directions, the output at the back camera's frame size (640x360 in the simulated sessions), one sample per pixel
// (RendererOptions::samples = 1). The rows samples=2 and samples=4 draw the main pass multisampled (a renderbuffer
// framebuffer resolved by glBlitFramebuffer into the output's), their cost includes the resolve.
#include "sweep.hpp"

#include <GLES3/gl3.h>
#include <time.h>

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
#include <optional>
#include <vector>

#include "facelight/render/output.hpp"
#include "facelight/render/renderer.hpp"
#include "facelight/render/scene_presets.hpp"
#include "facelight/render/transfer.hpp"

namespace facelight::renderdemo {

double threadCpuMs() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

namespace {

constexpr const char* kModel = "column_drum";  // facelightd --find's default

enum class ShadowPass { EveryFrame, Reused, Off };
const char* toString(ShadowPass p) {
  switch (p) {
    case ShadowPass::EveryFrame: return "every-frame";
    case ShadowPass::Reused: return "reused";
    case ShadowPass::Off: return "off";
  }
  return "?";
}

struct Setting {
  std::string name;
  bool isDefault = false;
  bool isReference = false;
  bool bestSettings = false;  ///< the reference's settings (at any size)
  int skyBand = -1;           ///< −1: render/sky's plan (what the daemon uses)
  int transferBand = 3;
  int bakeSamples = 256;
  int shadowMapSize = 2048;
  ShadowPass shadowPass = ShadowPass::EveryFrame;
  bool shadowCatcher = true;
  gl::ShadingModel shading = gl::ShadingModel::Transfer;
  int width = 640, height = 360;
  int samples = 1;  ///< RendererOptions::samples
};

using Diff = PictureDiff;

struct Row {
  Setting s;
  int skyBandUsed = 0;
  Diff diff;                                    ///< against the reference, resampled to this size: `error`
  Diff diffSameSize;                            ///< against the reference's settings drawn at this size
  std::vector<double> cpuSamples, wallSamples;  ///< per timed frame, over the passes
  double cpuMs = 0, cpuMsMax = 0, wallMs = 0, lightCpuMs = 0;
  std::uint64_t shadowPasses = 0;  ///< drawn, over the passes (each pass's first frame is untimed)
  int samplesUsed = 1;             ///< Renderer::samples(): what the context gave
};

void summarise(Row& row) {
  row.cpuMs = median(row.cpuSamples);
  row.cpuMsMax = row.cpuSamples.empty() ? 0.0 : *std::max_element(row.cpuSamples.begin(), row.cpuSamples.end());
  row.wallMs = median(row.wallSamples);
}

struct Sizes {
  int width = 640, height = 360;          ///< the daemon's output (the session's back frames)
  int refWidth = 1920, refHeight = 1080;  ///< the reference's (the devkit's back camera), 3× the default
  std::vector<std::pair<int, int>> resolutions;
  std::vector<int> bakeSamples;
  int referenceSamples = 16384;
  int frames = 10;  ///< timed frames per setting and pass
  int passes = 2;   ///< over all the settings, forward then backward (a drift of the machine's speed cancels)
};

Sizes sizesFor(const std::string& size) {
  Sizes z;
  if (size == "smoke") {
    z.width = 160;
    z.height = 90;
    z.refWidth = 480;
    z.refHeight = 270;
    z.resolutions = {{80, 45}, {320, 180}, {480, 270}};
    z.bakeSamples = {64, 1024};
    z.referenceSamples = 1024;
    z.frames = 2;
    z.passes = 1;
  } else {
    z.resolutions = {{320, 180}, {1280, 720}, {1920, 1080}};
    z.bakeSamples = {64, 1024, 4096, 16384};
  }
  return z;
}

std::string sizeName(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::vector<Setting> settingsFor(const Sizes& z) {
  std::vector<Setting> out;
  Setting def;
  def.width = z.width;
  def.height = z.height;
  def.name = "daemon default";
  def.isDefault = true;
  Setting ref = def;
  ref.name = "reference";
  ref.isDefault = false;
  ref.isReference = true;
  ref.bestSettings = true;
  ref.skyBand = gl::kMaxRenderBand;
  ref.transferBand = gl::kMaxRenderBand;
  ref.bakeSamples = z.referenceSamples;
  ref.shadowMapSize = 4096;
  ref.width = z.refWidth;
  ref.height = z.refHeight;
  out.push_back(ref);
  out.push_back(def);
  Setting bestAtDefaultSize = ref;
  bestAtDefaultSize.isReference = false;
  bestAtDefaultSize.width = z.width;
  bestAtDefaultSize.height = z.height;
  bestAtDefaultSize.name = "reference settings at " + sizeName(z.width, z.height);
  out.push_back(bestAtDefaultSize);
  for (int band : {0, 1, 3, 4, 6, 8}) {  // 2 is the plan's: the default row
    Setting s = def;
    s.skyBand = band;
    s.transferBand = std::max(3, band);  // the renderer draws min(sky, transfer) bands
    s.name = "sky_bands=" + std::to_string(band) + (band > 3 ? " transfer_bands=" + std::to_string(band) : "");
    out.push_back(s);
  }
  for (int n : z.bakeSamples) {
    Setting s = def;
    s.bakeSamples = n;
    s.name = "bake_samples=" + std::to_string(n);
    out.push_back(s);
  }
  for (int m : {256, 512, 1024, 4096}) {
    Setting s = def;
    s.shadowMapSize = m;
    s.name = "shadow_map=" + std::to_string(m);
    out.push_back(s);
  }
  for (ShadowPass p : {ShadowPass::Reused, ShadowPass::Off}) {
    Setting s = def;
    s.shadowPass = p;
    s.name = std::string("shadow_pass=") + toString(p);
    out.push_back(s);
  }
  {
    Setting s = def;
    s.shadowCatcher = false;
    s.name = "shadow_catcher=off";
    out.push_back(s);
  }
  {
    Setting s = def;
    s.shading = gl::ShadingModel::Lambert;
    s.name = "shading=lambert";
    out.push_back(s);
  }
  for (int n : {2, 4}) {
    Setting s = def;
    s.samples = n;
    s.name = "samples=" + std::to_string(n);
    out.push_back(s);
  }
  for (const auto& [w, h] : z.resolutions) {
    Setting s = def;
    s.width = w;
    s.height = h;
    s.name = "output=" + sizeName(w, h);
    out.push_back(s);
  }
  for (std::size_t i = 2; i < out.size(); ++i) out[i].isDefault = false;  // the copies of the default
  return out;
}

cv::Mat rgbOf(const output::RgbaFrame& f) {
  const cv::Mat rgba(f.height, f.width, CV_8UC4, const_cast<std::uint8_t*>(f.pixels.data()));
  cv::Mat rgb;
  cv::cvtColor(rgba, rgb, cv::COLOR_RGBA2RGB);
  return rgb;
}

Diff compare(const cv::Mat& picture, const cv::Mat& reference) {
  cv::Mat ref = reference;
  if (ref.size() != picture.size()) cv::resize(reference, ref, picture.size(), 0, 0, cv::INTER_AREA);
  double se = 0, sa = 0;
  int maxAbs = 0;
  std::size_t over8 = 0;
  for (int y = 0; y < picture.rows; ++y) {
    const auto* a = picture.ptr<std::uint8_t>(y);
    const auto* b = ref.ptr<std::uint8_t>(y);
    for (int x = 0; x < picture.cols; ++x) {
      int worst = 0;
      for (int c = 0; c < 3; ++c) {
        const int d = std::abs(static_cast<int>(a[3 * x + c]) - static_cast<int>(b[3 * x + c]));
        se += static_cast<double>(d) * d;
        sa += d;
        worst = std::max(worst, d);
      }
      maxAbs = std::max(maxAbs, worst);
      if (worst > 8) ++over8;
    }
  }
  const double n = static_cast<double>(picture.total());
  Diff d;
  d.rms = std::sqrt(se / (3 * n));
  d.meanAbs = sa / (3 * n);
  d.maxAbs = maxAbs;
  d.share8 = static_cast<double>(over8) / n;
  return d;
}

Result<Row> renderSetting(const Setting& s, const prt::PrtAsset& asset, int frames, cv::Mat& picture,
                          std::string& glRenderer) {
  Row row;
  row.s = s;
  auto out = output::SurfacelessOutput::create({s.width, s.height, std::nullopt, false});
  if (!out) return out.error();
  glRenderer = (*out)->renderer();
  if (Status st = (*out)->beginFrame(); !st) return st.error();
  gl::RendererOptions ro;
  ro.shadowMapSize = s.shadowMapSize;
  ro.shading = s.shading;
  ro.shadowCatcher = s.shadowCatcher;
  ro.reuseShadowMap = s.shadowPass == ShadowPass::Reused;
  ro.samples = s.samples;
  auto r = gl::Renderer::create(s.width, s.height, ro);
  if (!r) return r.error();
  row.samplesUsed = (*r)->samples();
  auto id = (*r)->addObject(asset);
  if (!id) return id.error();
  (*r)->setObjectPose(*id, Iso3::Identity());
  gl::DemoScene scene;
  scene.width = s.width;
  scene.height = s.height;
  scene.cameraDistance_m = 3.0;
  scene.cameraTargetHeight_m = 0.3;
  (*r)->setCamera(gl::demoCamera(scene));
  (*r)->setBackgroundColour(scene.backgroundColour);
  // The light as the daemon makes it on a relight (gl::skyLight, estimateToneMapping): timed apart from the frame.
  gl::SkyLightOptions so;
  so.sunDirection = enuFromAzimuthZenith(degToRad(scene.sunAzimuth_deg), degToRad(90.0 - scene.sunElevation_deg));
  so.turbidity = 3.0;
  so.skyBand = s.skyBand;
  std::optional<gl::SceneLight> light;
  gl::ToneMapping tone;
  std::vector<double> lightMs;
  for (int f = 0; f < std::max(1, frames); ++f) {
    const double c0 = threadCpuMs();
    auto l = gl::skyLight(so);
    if (!l) return l.error();
    if (s.shadowPass == ShadowPass::Off) l->sunShadows = false;
    tone = gl::estimateToneMapping(asset, Iso3::Identity(), *l);
    lightMs.push_back(threadCpuMs() - c0);
    light = *l;
  }
  row.lightCpuMs = median(lightMs);
  row.skyBandUsed = s.shading == gl::ShadingModel::Lambert
                        ? 0
                        : std::min({light->sky.band(), asset.transfer.maxBand, gl::kMaxRenderBand});
  if (Status st = (*r)->setLight(*light); !st) return st.error();
  (*r)->setToneMapping(tone);
  // One untimed frame first (shader compilation, uploads), then the timed ones.
  std::vector<double>&cpu = row.cpuSamples, &wall = row.wallSamples;
  for (int f = 0; f <= frames; ++f) {
    if (Status st = (*out)->beginFrame(); !st) return st.error();
    const double c0 = threadCpuMs();
    const auto w0 = std::chrono::steady_clock::now();
    if (Status st = (*r)->render((*out)->drawFramebuffer()); !st) return st.error();
    glFinish();
    const double c1 = threadCpuMs();
    const double w1 = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    if (f > 0) {
      cpu.push_back(c1 - c0);
      wall.push_back(w1);
    }
    if (f == frames) {
      auto drawn = (*out)->readDrawn();
      if (!drawn) return drawn.error();
      picture = rgbOf(*drawn);
    }
    if (Status st = (*out)->present(); !st) return st.error();
  }
  summarise(row);
  row.shadowPasses = (*r)->stats().shadowPasses;
  row.samplesUsed = (*r)->samples();
  return row;
}

}  // namespace

PictureDiff comparePictures(const cv::Mat& picture, const cv::Mat& reference) { return compare(picture, reference); }

int runRenderSweep(const SweepOptions& o) {
  if (o.size != "smoke" && o.size != "report") {
    std::fprintf(stderr, "facelight-renderdemo: --sweep-size '%s': smoke or report\n", o.size.c_str());
    return 2;
  }
  // Before any EGL display exists: llvmpipe reads it when its screen is created.
  ::setenv("LP_NUM_THREADS", "0", 1);
  Sizes z = sizesFor(o.size);
  if (o.frames > 0) z.frames = o.frames;
  const std::vector<Setting> settings = settingsFor(z);
  auto mesh = gl::siteModel(kModel);
  if (!mesh) {
    std::fprintf(stderr, "facelight-renderdemo: %s\n", mesh.error().message.c_str());
    return 1;
  }
  std::map<std::pair<int, int>, prt::PrtAsset> assets;  // (band, samples): baked once
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Row> rows;
  cv::Mat reference;
  std::string glRenderer;
  std::error_code ec;
  std::filesystem::create_directories(o.outDir, ec);
  if (ec) {
    std::fprintf(stderr, "facelight-renderdemo: cannot create '%s': %s\n", o.outDir.string().c_str(),
                 ec.message().c_str());
    return 1;
  }
  auto assetFor = [&](const Setting& s) -> Result<const prt::PrtAsset*> {
    const std::pair<int, int> key{s.transferBand, s.bakeSamples};
    if (!assets.contains(key)) {
      prt::BakeSettings b;
      b.kind = prt::TransferKind::Shadowed;
      b.maxBand = s.transferBand;
      b.samples = s.bakeSamples;
      auto t = prt::bakeTransfer(*mesh, b);
      if (!t) return t.error();
      assets.emplace(key, prt::PrtAsset{*mesh, std::move(*t)});
    }
    return &assets.at(key);
  };
  std::map<std::pair<int, int>, cv::Mat> best;  // the reference's settings' picture per size
  for (std::size_t i = 0; i < settings.size(); ++i) {
    const Setting& s = settings[i];
    auto asset = assetFor(s);
    if (!asset) {
      std::fprintf(stderr, "facelight-renderdemo: %s\n", asset.error().message.c_str());
      return 1;
    }
    cv::Mat picture;
    auto row = renderSetting(s, **asset, z.frames, picture, glRenderer);
    if (!row) {
      std::fprintf(stderr, "facelight-renderdemo: --sweep '%s': %s\n", s.name.c_str(), row.error().message.c_str());
      return 1;
    }
    if (s.isReference) reference = picture.clone();
    const std::pair<int, int> size{s.width, s.height};
    if (s.bestSettings) best.emplace(size, picture.clone());
    if (!best.contains(size)) {  // the reference's settings at this size, drawn once, untimed
      Setting b = settings.front();
      b.width = s.width;
      b.height = s.height;
      cv::Mat bp;
      auto ba = assetFor(b);
      auto br = ba ? renderSetting(b, **ba, 0, bp, glRenderer) : Result<Row>(ba.error());
      if (!br) {
        std::fprintf(stderr, "facelight-renderdemo: --sweep: %s\n", br.error().message.c_str());
        return 1;
      }
      best.emplace(size, bp);
    }
    row->diff = compare(picture, reference);
    row->diffSameSize = compare(picture, best.at(size));
    if (o.writePictures) {
      char name[40];
      std::snprintf(name, sizeof name, "back_render_%02zu.png", i);
      cv::Mat bgr;
      cv::cvtColor(picture, bgr, cv::COLOR_RGB2BGR);
      (void)cv::imwrite((o.outDir / name).string(), bgr);
    }
    std::fprintf(stderr, "%-36s error %7.3f (same size %7.3f)  cpu %7.2f ms/frame\n", s.name.c_str(), row->diff.rms,
                 row->diffSameSize.rms, row->cpuMs);
    rows.push_back(*row);
  }
  for (int pass = 1; pass < z.passes; ++pass) {
    for (std::size_t k = 0; k < settings.size(); ++k) {
      const std::size_t i = pass % 2 == 1 ? settings.size() - 1 - k : k;
      auto asset = assetFor(settings[i]);
      cv::Mat picture;
      auto row =
          asset ? renderSetting(settings[i], **asset, z.frames, picture, glRenderer) : Result<Row>(asset.error());
      if (!row) {
        std::fprintf(stderr, "facelight-renderdemo: --sweep '%s': %s\n", settings[i].name.c_str(),
                     row.error().message.c_str());
        return 1;
      }
      Row& r = rows[i];
      r.cpuSamples.insert(r.cpuSamples.end(), row->cpuSamples.begin(), row->cpuSamples.end());
      r.wallSamples.insert(r.wallSamples.end(), row->wallSamples.begin(), row->wallSamples.end());
      r.shadowPasses += row->shadowPasses;
      summarise(r);
    }
    std::fprintf(stderr, "pass %d of %d done\n", pass + 1, z.passes);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const char* lp = std::getenv("LP_NUM_THREADS");
  {
    std::ofstream csv(o.outDir / "back_render.csv");
    csv << "setting,is_default,error,error_unit,cpu_ms,width,height,sky_bands,transfer_bands,bands_drawn,"
           "bake_samples,shadow_map,shadow_pass,shadow_catcher,shading,is_reference,error_same_size,mean_abs_error,"
           "max_abs_error,share_over_8,share_over_8_same_size,cpu_ms_max,wall_ms,light_cpu_ms,frames,shadow_passes,"
           "samples\n";
    char line[600];
    for (const auto& r : rows) {
      const Setting& s = r.s;
      std::snprintf(line, sizeof line,
                    "%s,%d,%.4f,8-bit sRGB RMS,%.3f,%d,%d,%s,%d,%d,%d,%d,%s,%s,%s,%d,%.4f,%.4f,%d,%.6f,%.6f,%.3f,%.3f,"
                    "%.4f,%d,%llu,%d\n",
                    s.name.c_str(), s.isDefault ? 1 : 0, r.diff.rms, r.cpuMs, s.width, s.height,
                    s.skyBand < 0 ? "plan" : std::to_string(s.skyBand).c_str(), s.transferBand, r.skyBandUsed,
                    s.bakeSamples, s.shadowMapSize, toString(s.shadowPass), s.shadowCatcher ? "on" : "off",
                    s.shading == gl::ShadingModel::Lambert ? "lambert" : "transfer", s.isReference ? 1 : 0,
                    r.diffSameSize.rms, r.diff.meanAbs, r.diff.maxAbs, r.diff.share8, r.diffSameSize.share8, r.cpuMsMax,
                    r.wallMs, r.lightCpuMs, z.frames * z.passes, static_cast<unsigned long long>(r.shadowPasses),
                    r.samplesUsed);
      csv << line;
    }
  }
  {
    std::ofstream md(o.outDir / "back_render.md");
    md << "```sh\n"
       << (o.commandLine.empty() ? "facelight-renderdemo --sweep " + o.outDir.string() : o.commandLine)
       << "\n```\n\n# The back path's render: error against CPU per frame\n\n"
       << "Scene: `" << kModel << "` (facelightd's default find) at the marker's origin, a clear Preetham sky "
       << "(turbidity 3) with the sun at azimuth 135°, elevation 40°, a flat background colour, the camera 3 m away "
       << "looking at 0.3 m. Each row changes one setting from the daemon's default (`is_default`: sky bands from "
       << "render/sky's plan = 0..2 plus the directional sun, transfer band 3 baked with 256 directions, shadow map "
       << "2048, shadow catcher on, transfer shading, " << sizeName(z.width, z.height)
       << (o.size == "smoke" ? " (smoke size; the daemon draws at the back frame's 640x360)" : " = the back frame")
       << "). The timed frames run the shadow pass every frame (a frame whose sun or find moved); "
       << "`shadow_pass=reused` is the scene policy's frame with the sun and the find still (the map kept, exact). "
       << "One sample per pixel but in the samples=N rows (N-x MSAA, resolved by a blit; `samples` in the CSV is "
       << "what the context gave).\n\n"
       << "Reference (`is_reference`): sky and transfer band " << gl::kMaxRenderBand << " baked with "
       << z.referenceSamples << " directions, shadow map 4096, " << sizeName(z.refWidth, z.refHeight) << ". Error: RMS "
       << "over pixels and R, G, B of the 8-bit sRGB picture minus the reference's (0-255), the reference resampled "
       << "to the row's size by pixel-area averaging where they differ (so a smaller picture's error includes its "
       << "edge aliasing against a supersampled one, and a coarser shadow map's wider penumbra can read as less "
          "error). "
       << "error_same_size: against the reference's settings drawn at the row's own size (the setting alone; 0 for "
       << "those settings). CPU: the render thread's CPU clock around Renderer::render + "
       << "glFinish, median of " << z.frames * z.passes << " frames (" << z.passes << " pass(es) over the settings, "
       << "forward then backward, " << z.frames
       << " frames each after one untimed frame), LP_NUM_THREADS=" << (lp != nullptr ? lp : "(unset)")
       << " (llvmpipe rasterises on the render thread), " << glRenderer
       << ". light_cpu_ms: gl::skyLight + estimateToneMapping, what a relight adds on the CPU (not in cpu_ms). "
       << "Size `" << o.size << "`: " << rows.size() << " settings in " << std::lround(seconds) << " s.\n\n"
       << "| setting | default | error (8-bit RMS) | same size | share > 8 levels | CPU ms/frame | light CPU ms | "
          "size | bands drawn |\n|---|---|---|---|---|---|---|---|---|\n";
    char line[300];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "| %s | %s | %.3f | %.3f | %.2f %% | %.2f | %.2f | %s | %d |\n",
                    r.s.name.c_str(), r.s.isDefault ? "yes" : "", r.diff.rms, r.diffSameSize.rms, 100.0 * r.diff.share8,
                    r.cpuMs, r.lightCpuMs, sizeName(r.s.width, r.s.height).c_str(), r.skyBandUsed);
      md << line;
    }
  }
  std::printf("wrote %s/back_render.{csv,md} (%zu settings, %.1f s)\n", o.outDir.string().c_str(), rows.size(),
              seconds);
  return 0;
}

}  // namespace facelight::renderdemo
