// facelight-bake report: transfer error of SH order 1..8 (bands 0..order−1), with and without windowing, against a
// brute-force Monte-Carlo reference WITH visibility, next to bake time and frame time.
//
// Reference (no SH anywhere): L_ref(p) = (ρ/π) (4π/N) Σ_s V_p(s) max(n·s, 0) L_sky(s), N = --reference-samples
// directions (independent seed), L_sky the Preetham clear sky of render/sky (sun disk excluded: the sun is the
// separate directional light with its shadow map, exact at every order). PRT: L(p) = ρ Σ_i T_i(p) L_i with the
// sky projected to the same order. Error: RMS over vertices of the luminance difference / mean reference luminance.
#include "report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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
  // Brute-force reference: visibility rays, the sky function itself.
  std::fprintf(stderr, "reference: %zu vertices x %d directions ...\n", m->vertexCount(), o.referenceSamples);
  auto caster = prt::makeRayCaster(*m);
  if (!caster) {
    std::fprintf(stderr, "facelight-bake report: %s\n", caster.error().message.c_str());
    return 1;
  }
  const prt::SphereSamples refDirs(o.referenceSamples, 0, 0x5eed);
  std::vector<Vec3> skyAt(refDirs.size());
  for (std::size_t s = 0; s < refDirs.size(); ++s) skyAt[s] = skyModel->radiance(refDirs.direction(s).cast<double>());
  const float offset = 1e-4f * mesh::bounds(*m).radius();
  std::vector<double> ref(m->vertexCount());
  const auto tRef = Clock::now();
  for (std::size_t v = 0; v < m->vertexCount(); ++v) {
    Vec3 acc = Vec3::Zero();
    const Vec3f& n = m->normals[v];
    for (std::size_t s = 0; s < refDirs.size(); ++s) {
      const float c = n.dot(refDirs.direction(s));
      if (c <= 0) continue;
      if ((*caster)->occluded(prt::Ray{m->positions[v] + offset * n, refDirs.direction(s)})) continue;
      acc += c * skyAt[s];
    }
    ref[v] = lum(m->albedo.cast<double>().cwiseProduct(acc) * (4.0 / static_cast<double>(refDirs.size())));
  }
  const double refSeconds = since(tRef);
  double refMean = 0;
  for (double r : ref) refMean += r;
  refMean /= static_cast<double>(ref.size());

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
    auto err = [&](const sh::CoeffsRgb& L) {
      double se = 0;
      for (std::size_t v = 0; v < m->vertexCount(); ++v) {
        const double d = lum(prt::shade(*t, v, L.channel, m->albedo)) - ref[v];
        se += d * d;
      }
      return std::sqrt(se / static_cast<double>(m->vertexCount())) / refMean;
    };
    row.errPlain = err(light.skyRadiance);
    row.errWindowed = err(windowed);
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
       << "Reference: brute-force Monte Carlo with visibility, " << refDirs.size() << " directions per vertex ("
       << refSeconds << " s for " << m->vertexCount() << " vertices); Preetham clear sky T = 3, sun at azimuth 135°, "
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
