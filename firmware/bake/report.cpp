// facelight-bake report: transfer error of SH order 1..8 (bands 0..order−1), with and without windowing, against a
// brute-force Monte-Carlo reference WITH visibility, next to bake time and frame time.
//
// Reference (no SH anywhere): L_ref(p) = (ρ/π) (4π/N) Σ_s V_p(s) max(n·s, 0) L_sky(s), N = --reference-samples
// directions (independent seed), L_sky the Preetham clear sky of render/sky (sun disk excluded: the sun is the
// separate directional light with its shadow map, exact at every order). PRT: L(p) = ρ Σ_i T_i(p) L_i with the
// sky projected to the same order. Error: RMS over vertices of the luminance difference / mean reference luminance.
//
// The bands × samples sweep (prt_bake_sweep.csv, .md): the same error for every band L × directions S of a list,
// against its own reference of --sweep-reference-samples directions (default 65536: 4× the sweep's most), next to
// the bake's CPU time (the process's CPU clock around prt::bakeTransfer, which runs on the calling thread: one
// core's time; taken before any EGL context exists, so no driver thread adds to it; median of --sweep-repeats).
#include "report.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "facelight/render/output.hpp"
#include "facelight/render/renderer.hpp"
#include "facelight/render/scene_presets.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/sky_lighting.hpp"
#include "facelight/render/transfer.hpp"

namespace facelight::bake {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
double lum(const Vec3& c) { return 0.2126 * c.x() + 0.7152 * c.y() + 0.0722 * c.z(); }

struct Row {
  int order = 0;
  double errPlain = 0, errWindowed = 0;
  double bakeSeconds = 0;
  double frameMs = 0;
};

void plot(const std::vector<Row>& rows, const std::string& path, const std::string& title) {
  const int W = 900, H = 420, L = 70, R = 70, T = 40, B = 50;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double maxErr = 1e-9, maxMs = 1e-9;
  for (const auto& r : rows) {
    maxErr = std::max({maxErr, r.errPlain, r.errWindowed});
    maxMs = std::max({maxMs, r.bakeSeconds * 1e3, r.frameMs});
  }
  auto x = [&](int order) { return L + (W - L - R) * (order - 1) / 7; };
  auto yErr = [&](double e) { return T + static_cast<int>((H - T - B) * (1.0 - e / maxErr)); };
  auto yMs = [&](double ms) { return T + static_cast<int>((H - T - B) * (1.0 - ms / maxMs)); };
  cv::rectangle(img, {L, T}, {W - R, H - B}, cv::Scalar(0, 0, 0));
  for (int o = 1; o <= 8; ++o)
    cv::putText(img, std::to_string(o), {x(o) - 4, H - B + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
  cv::putText(img, "SH order", {W / 2 - 30, H - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
  char buf[64];
  std::snprintf(buf, sizeof buf, "err %.3f", maxErr);
  cv::putText(img, buf, {5, T + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(200, 0, 0));
  std::snprintf(buf, sizeof buf, "%.0f ms", maxMs);
  cv::putText(img, buf, {W - R + 5, T + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 120, 0));
  cv::putText(img, title, {L, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
  struct Series {
    const char* name;
    cv::Scalar colour;
    std::function<int(const Row&)> y;
  };
  const Series series[] = {
      {"error (no window)", cv::Scalar(200, 0, 0), [&](const Row& r) { return yErr(r.errPlain); }},
      {"error (windowed)", cv::Scalar(230, 140, 0), [&](const Row& r) { return yErr(r.errWindowed); }},
      {"bake ms", cv::Scalar(0, 120, 0), [&](const Row& r) { return yMs(r.bakeSeconds * 1e3); }},
      {"frame ms", cv::Scalar(0, 0, 200), [&](const Row& r) { return yMs(r.frameMs); }},
  };
  int legend = 0;
  for (const auto& s : series) {
    for (std::size_t i = 0; i + 1 < rows.size(); ++i)
      cv::line(img, {x(rows[i].order), s.y(rows[i])}, {x(rows[i + 1].order), s.y(rows[i + 1])}, s.colour, 2);
    for (const auto& r : rows) cv::circle(img, {x(r.order), s.y(r)}, 3, s.colour, -1);
    cv::putText(img, s.name, {W - R - 160, T + 20 + 16 * legend++}, cv::FONT_HERSHEY_SIMPLEX, 0.45, s.colour);
  }
  cv::imwrite(path, img);
}

// The brute-force reference: per vertex, the luminance of (ρ/π)(4π/N) Σ V max(n·s, 0) L_sky(s).
struct Reference {
  std::vector<double> lum;
  double mean = 0;
  double seconds = 0;
  std::size_t directions = 0;
};

Reference bruteForceReference(const mesh::Mesh& m, const prt::RayCaster& caster, const sky::Sky& skyModel,
                              int samples) {
  std::fprintf(stderr, "reference: %zu vertices x %d directions ...\n", m.vertexCount(), samples);
  const prt::SphereSamples refDirs(samples, 0, 0x5eed);
  std::vector<Vec3> skyAt(refDirs.size());
  for (std::size_t s = 0; s < refDirs.size(); ++s) skyAt[s] = skyModel.radiance(refDirs.direction(s).cast<double>());
  const float offset = 1e-4f * mesh::bounds(m).radius();
  Reference ref;
  ref.directions = refDirs.size();
  ref.lum.resize(m.vertexCount());
  const auto tRef = Clock::now();
  for (std::size_t v = 0; v < m.vertexCount(); ++v) {
    Vec3 acc = Vec3::Zero();
    const Vec3f& n = m.normals[v];
    for (std::size_t s = 0; s < refDirs.size(); ++s) {
      const float c = n.dot(refDirs.direction(s));
      if (c <= 0) continue;
      if (caster.occluded(prt::Ray{m.positions[v] + offset * n, refDirs.direction(s)})) continue;
      acc += c * skyAt[s];
    }
    ref.lum[v] = lum(m.albedo.cast<double>().cwiseProduct(acc) * (4.0 / static_cast<double>(refDirs.size())));
  }
  ref.seconds = since(tRef);
  for (double r : ref.lum) ref.mean += r;
  ref.mean /= static_cast<double>(ref.lum.size());
  return ref;
}

/// RMS over vertices of the PRT luminance minus the reference's, over the mean reference luminance.
double relRmsError(const mesh::Mesh& m, const prt::TransferSet& t, const sh::CoeffsRgb& L, const Reference& ref) {
  double se = 0;
  for (std::size_t v = 0; v < m.vertexCount(); ++v) {
    const double d = lum(prt::shade(t, v, L.channel, m.albedo)) - ref.lum[v];
    se += d * d;
  }
  return std::sqrt(se / static_cast<double>(m.vertexCount())) / ref.mean;
}

double cpuSeconds(clockid_t clock) {
  timespec ts{};
  ::clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct SweepRow {
  int band = 0;
  int samples = 0;     ///< asked for
  int directions = 0;  ///< used (rounded down to a square)
  bool isDefault = false;
  double error = 0;
  double cpuSeconds = 0, threadCpuSeconds = 0, wallSeconds = 0;
};

/// The bands × samples sweep: prt_bake_sweep.csv and .md in o.outDir.
int runBakeSweep(const ReportOptions& o, const mesh::Mesh& m, const prt::RayCaster& caster, const sky::Sky& skyModel) {
  std::vector<int> bands = o.sweepBands, samples = o.sweepSamples;
  for (int b : bands)
    if (b < 0 || b > prt::kMaxTransferBand) {
      std::fprintf(stderr, "facelight-bake report: --sweep-bands %d outside 0..%d\n", b, prt::kMaxTransferBand);
      return 2;
    }
  for (int n : samples)
    if (n < 4) {
      std::fprintf(stderr, "facelight-bake report: --sweep-samples %d: at least 4\n", n);
      return 2;
    }
  if (o.sweepReferenceSamples < 4 || o.sweepRepeats < 1) {
    std::fprintf(stderr, "facelight-bake report: --sweep-reference-samples >= 4 and --sweep-repeats >= 1\n");
    return 2;
  }
  std::sort(bands.begin(), bands.end());
  bands.erase(std::unique(bands.begin(), bands.end()), bands.end());
  std::sort(samples.begin(), samples.end());
  samples.erase(std::unique(samples.begin(), samples.end()), samples.end());
  std::vector<std::pair<int, int>> settings;
  for (int b : bands)
    for (int n : samples) settings.emplace_back(b, n);
  const std::pair<int, int> daemonBake{kDaemonBakeBand, kDaemonBakeSamples};
  const bool addedDefault = std::find(settings.begin(), settings.end(), daemonBake) == settings.end();
  if (addedDefault) {
    settings.push_back(daemonBake);
    std::sort(settings.begin(), settings.end());
  }
  const Reference ref = bruteForceReference(m, caster, skyModel, o.sweepReferenceSamples);
  std::vector<SweepRow> rows;
  const auto tSweep = Clock::now();
  for (const auto& [band, n] : settings) {
    SweepRow row;
    row.band = band;
    row.samples = n;
    row.isDefault = std::pair{band, n} == daemonBake;
    prt::BakeSettings bs;
    bs.kind = prt::TransferKind::Shadowed;
    bs.maxBand = band;
    bs.samples = n;
    std::vector<double> cpu, thread, wall;
    std::optional<prt::TransferSet> transfer;
    for (int rep = 0; rep < o.sweepRepeats; ++rep) {
      const double c0 = cpuSeconds(CLOCK_PROCESS_CPUTIME_ID), t0 = cpuSeconds(CLOCK_THREAD_CPUTIME_ID);
      const auto w0 = Clock::now();
      auto t = prt::bakeTransfer(m, bs);
      wall.push_back(since(w0));
      thread.push_back(cpuSeconds(CLOCK_THREAD_CPUTIME_ID) - t0);
      cpu.push_back(cpuSeconds(CLOCK_PROCESS_CPUTIME_ID) - c0);
      if (!t) {
        std::fprintf(stderr, "facelight-bake report: %s\n", t.error().message.c_str());
        return 1;
      }
      transfer = std::move(*t);
    }
    row.directions = static_cast<int>(transfer->samples);
    row.cpuSeconds = median(cpu);
    row.threadCpuSeconds = median(thread);
    row.wallSeconds = median(wall);
    const sky::SkyLighting light = sky::projectSky(skyModel, sky::fullPlan(skyModel, band));
    row.error = relRmsError(m, *transfer, light.skyRadiance, ref);
    std::fprintf(stderr, "L=%d samples=%d: error %.5f, bake CPU %.1f ms\n", band, n, row.error, row.cpuSeconds * 1e3);
    rows.push_back(row);
  }
  const double sweepSeconds = since(tSweep);
  auto seconds = [](double s) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f s", s);
    return std::string(b);
  };
  std::filesystem::create_directories(o.outDir);
  {
    std::ofstream csv(o.outDir / "prt_bake_sweep.csv");
    csv << "setting,is_default,error,error_unit,cpu_ms,bands,samples,directions,coefficients,bake_cpu_s,"
           "bake_thread_cpu_s,bake_wall_s,vertices,reference_directions\n";
    char line[400];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "L=%d samples=%d,%d,%.6g,rel RMS,%.4f,%d,%d,%d,%d,%.6f,%.6f,%.6f,%zu,%zu\n",
                    r.band, r.samples, r.isDefault ? 1 : 0, r.error, r.cpuSeconds * 1e3, r.band, r.samples,
                    r.directions, (r.band + 1) * (r.band + 1), r.cpuSeconds, r.threadCpuSeconds, r.wallSeconds,
                    m.vertexCount(), ref.directions);
      csv << line;
    }
  }
  {
    std::ofstream md(o.outDir / "prt_bake_sweep.md");
    md << "# Transfer bake: error against CPU time, bands x samples (model `" << o.model << "`)\n\n"
       << "```sh\n"
       << (o.commandLine.empty() ? std::string("facelight-bake report") : o.commandLine) << "\n```\n\n"
       << "Size: bands {";
    for (std::size_t i = 0; i < bands.size(); ++i) md << (i ? ", " : "") << bands[i];
    md << "} x samples {";
    for (std::size_t i = 0; i < samples.size(); ++i) md << (i ? ", " : "") << samples[i];
    md << "}" << (addedDefault ? " plus the daemon's bake" : "") << " = " << rows.size() << " bakes, each timed "
       << o.sweepRepeats << " times (median); " << m.vertexCount() << " vertices; the sweep took "
       << seconds(sweepSeconds) << " here, its reference " << seconds(ref.seconds) << ".\n\n"
       << "Error (`rel RMS`): RMS over the vertices of the PRT luminance (shadowed transfer at L, the Preetham sky "
       << "projected to bands 0..L) minus the brute-force reference's (visibility rays and the sky function, "
       << ref.directions << " directions per vertex, no SH), over the mean reference luminance: the SH truncation "
       << "and the bake's sampling together. CPU: the process's CPU time of one `prt::bakeTransfer` of the whole "
       << "model on one thread (facelight-bake --threads 1; no EGL context exists yet, so nothing else runs).\n\n"
       << "is_default: L=" << kDaemonBakeBand << " samples=" << kDaemonBakeSamples
       << ", what facelightd bakes its find with at start (daemon::BackPathSettings::bakeBand / bakeSamples; the "
       << "default find column_drum is a procedural model). The shipped assets/models/*.flprt and facelight-bake's "
       << "defaults are L=3 samples=4096.\n\n"
       << "| setting | default | error (rel RMS) | bake CPU ms | directions |\n|---|---|---|---|---|\n";
    char line[200];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "| L=%d samples=%d | %s | %.5f | %.2f | %d |\n", r.band, r.samples,
                    r.isDefault ? "yes" : "", r.error, r.cpuSeconds * 1e3, r.directions);
      md << line;
    }
  }
  std::printf("wrote %s/prt_bake_sweep.{md,csv}\n", o.outDir.string().c_str());
  return 0;
}

}  // namespace

int runReport(const ReportOptions& o) {
  auto m = gl::siteModel(o.model);
  if (!m) {
    std::fprintf(stderr, "facelight-bake report: %s\n", m.error().message.c_str());
    return 1;
  }
  sky::SkyParams sp;
  sp.sunDirection = enuFromAzimuthZenith(degToRad(135), degToRad(50));
  auto skyModel = sky::Sky::create(sp);
  if (!skyModel) {
    std::fprintf(stderr, "facelight-bake report: %s\n", skyModel.error().message.c_str());
    return 1;
  }
  auto caster = prt::makeRayCaster(*m);
  if (!caster) {
    std::fprintf(stderr, "facelight-bake report: %s\n", caster.error().message.c_str());
    return 1;
  }
  // The sweep first: its bakes are timed on the process's CPU clock before any EGL context (and its threads) exists.
  if (int rc = runBakeSweep(o, *m, **caster, *skyModel); rc != 0) return rc;
  if (o.sweepOnly) return 0;
  // Brute-force reference: visibility rays, the sky function itself.
  const Reference ref = bruteForceReference(*m, **caster, *skyModel, o.referenceSamples);

  auto out = output::SurfacelessOutput::create({1280, 720, std::nullopt, false});
  if (!out) {
    std::fprintf(stderr, "facelight-bake report: %s\n", out.error().message.c_str());
    return 1;
  }
  (void)(*out)->beginFrame();
  std::vector<Row> rows;
  for (int order = 1; order <= 8; ++order) {
    const int band = order - 1;
    Row row;
    row.order = order;
    prt::BakeSettings bs;
    bs.kind = prt::TransferKind::Shadowed;
    bs.maxBand = band;
    bs.samples = o.bakeSamples;
    const auto t0 = Clock::now();
    auto t = prt::bakeTransfer(*m, bs);
    row.bakeSeconds = since(t0);
    if (!t) {
      std::fprintf(stderr, "facelight-bake report: %s\n", t.error().message.c_str());
      return 1;
    }
    sky::LightingPlan plan = sky::fullPlan(*skyModel, band);
    const sky::SkyLighting light = sky::projectSky(*skyModel, plan);
    sh::CoeffsRgb windowed = light.skyRadiance;
    (void)sh::windowNonNegative(windowed, sh::Window::Lanczos, /*irradiance=*/true);
    row.errPlain = relRmsError(*m, *t, light.skyRadiance, ref);
    row.errWindowed = relRmsError(*m, *t, windowed, ref);
    // Frame time: 1280×720, this order's transfer and lighting, median of `frames`.
    auto r = gl::Renderer::create(1280, 720);
    if (!r) {
      std::fprintf(stderr, "facelight-bake report: %s\n", r.error().message.c_str());
      return 1;
    }
    if (band <= gl::kMaxRenderBand) {
      auto id = (*r)->addObject(prt::PrtAsset{*m, *t});
      (void)id;
      gl::SceneLight sl;
      sl.sky = light.skyRadiance;
      sl.sunDirection = light.sunDirection;
      sl.sunIrradiance = light.sunIlluminance;
      (void)(*r)->setLight(sl);
      (*r)->setCamera(gl::lookAt(Vec3(0, -6, 1.8), Vec3(0, 0, 1.1), 1280, 720, 1.0));
      std::vector<double> ms;
      for (int f = 0; f < o.frames; ++f) {
        const auto tf = Clock::now();
        (void)(*r)->render((*out)->drawFramebuffer());
        (void)(*out)->present();
        ms.push_back(since(tf) * 1e3);
      }
      std::nth_element(ms.begin(), ms.begin() + static_cast<std::ptrdiff_t>(ms.size() / 2), ms.end());
      row.frameMs = ms[ms.size() / 2];
    }
    std::fprintf(stderr, "order %d: error %.4f (windowed %.4f), bake %.3f s, frame %.2f ms\n", order, row.errPlain,
                 row.errWindowed, row.bakeSeconds, row.frameMs);
    rows.push_back(row);
  }
  std::filesystem::create_directories(o.outDir);
  {
    std::ofstream csv(o.outDir / "prt_order_report.csv");
    csv << "order,coefficients,rel_rms_error,rel_rms_error_windowed,bake_s,frame_ms\n";
    for (const auto& r : rows)
      csv << r.order << ',' << r.order * r.order << ',' << r.errPlain << ',' << r.errWindowed << ',' << r.bakeSeconds
          << ',' << r.frameMs << '\n';
  }
  {
    std::ofstream md(o.outDir / "prt_order_report.md");
    md << "# Transfer error vs SH order (model `" << o.model << "`)\n\n"
       << "Reference: brute-force Monte Carlo with visibility, " << ref.directions << " directions per vertex ("
       << ref.seconds << " s for " << m->vertexCount() << " vertices); Preetham clear sky T = 3, sun at azimuth 135°, "
       << "elevation 40° (the sun disk is the separate directional light and not part of this error). PRT bake: "
       << "shadowed, " << o.bakeSamples << " directions, one thread. Error: RMS over vertices of the luminance "
       << "difference divided by the mean reference luminance. Windowed: Lanczos window, narrowest width that keeps "
       << "the sky irradiance non-negative (sh::windowNonNegative). Frame: 1280x720 on " << (*out)->renderer()
       << ", median of " << o.frames << " frames.\n\n"
       << "| order | coefficients | error | error (windowed) | bake s | frame ms |\n|---|---|---|---|---|---|\n";
    char line[200];
    for (const auto& r : rows) {
      std::snprintf(line, sizeof line, "| %d | %d | %.4f | %.4f | %.3f | %.2f |\n", r.order, r.order * r.order,
                    r.errPlain, r.errWindowed, r.bakeSeconds, r.frameMs);
      md << line;
    }
    md << "\n![error and time vs order](prt_order_report.png)\n";
  }
  plot(rows, (o.outDir / "prt_order_report.png").string(), "transfer error vs SH order, " + o.model);
  std::printf("wrote %s/prt_order_report.{md,csv,png}\n", o.outDir.string().c_str());
  return 0;
}

}  // namespace facelight::bake
