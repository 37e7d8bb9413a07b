// facelight-shreport: the lighting side of "error against run time" (issue 3). For each HDR probe and SH band
// L = 1..maxBand, with windowing off and on, it measures
//   - radiance reconstruction error (solid-angle-weighted RMS over the map, relative to the map's mean) and the
//     most negative reconstructed radiance (relative to the mean),
//   - irradiance error against the brute-force reference Σ_texels L(ω) max(n·ω, 0) dΩ over a Fibonacci set of
//     normals (RMS and max, relative to the mean irradiance), and the most negative irradiance,
//   - the time to evaluate E(n) for one normal and to project the map,
// and for the sky plans (render/sky planLighting) the irradiance error saved against the time saved.
// Writes <out>/sh_report.md, sh_error.csv, sky_plans.csv and sh_error.png.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "facelight/render/sh.hpp"
#include "facelight/render/sh_filter.hpp"
#include "facelight/render/sh_projection.hpp"
#include "facelight/render/sky.hpp"
#include "facelight/render/sky_lighting.hpp"

namespace fl = facelight;
namespace sh = facelight::sh;
namespace sky = facelight::sky;
using fl::Vec3;

namespace {

using Clock = std::chrono::steady_clock;

struct Probe {
  std::string name;
  cv::Mat rgb;  // CV_32FC3, linear RGB
};

std::vector<Vec3> fibonacciNormals(int n) {
  std::vector<Vec3> v;
  const double golden = fl::kPi * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - (2 * i + 1.0) / n, s = std::sqrt(std::max(0.0, 1 - z * z));
    v.emplace_back(s * std::cos(golden * i), s * std::sin(golden * i), z);
  }
  return v;
}

double lum(const Vec3& c) { return sky::luminanceOf(c); }

// Luminance-weighted single channel view of RGB coefficients.
sh::Coeffs luminanceCoeffs(const sh::CoeffsRgb& c) {
  sh::Coeffs y(c.channel[0].size());
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = lum(Vec3(c.channel[0][i], c.channel[1][i], c.channel[2][i]));
  return y;
}

// ns per call of f: the fastest of 5 runs of ~5 ms each (the CPU is shared: the minimum is the least disturbed).
template <class F>
double timeNs(F&& f) {
  volatile double sink = 0;
  long reps = 1;
  for (;;) {
    const auto t0 = Clock::now();
    for (long i = 0; i < reps; ++i) sink = sink + f(i);
    if (std::chrono::duration<double, std::nano>(Clock::now() - t0).count() > 5e6 || reps > (1L << 24)) break;
    reps *= 2;
  }
  double best = 1e300;
  for (int run = 0; run < 5; ++run) {
    const auto t0 = Clock::now();
    for (long i = 0; i < reps; ++i) sink = sink + f(i);
    best =
        std::min(best, std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / static_cast<double>(reps));
  }
  return best;
}

struct Row {
  std::string env;
  int band = 0;
  bool windowed = false;
  double windowWidth = 0;
  double radianceRms = 0, radianceMinRel = 0;
  double irrRms = 0, irrMax = 0, irrMinRel = 0;
  double evalNs = 0, projectMs = 0;
};

struct PlanRow {
  std::string sky, plan;
  int coeffs = 0;
  bool sun = false;
  double irrRms = 0, irrMax = 0, irrMinRel = 0, evalNs = 0;
};

std::vector<Row> probeRows(const Probe& p, int maxBand, const std::vector<Vec3>& normals) {
  const int w = p.rgb.cols, h = p.rgb.rows;
  std::span<const float> pix(p.rgb.ptr<float>(), static_cast<std::size_t>(3 * w * h));
  // Brute-force irradiance (luminance) at every normal, and the map's mean luminance.
  std::vector<double> dOmega(static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y)
    dOmega[y] = (2 * fl::kPi / w) * (std::cos(fl::kPi * y / h) - std::cos(fl::kPi * (y + 1) / h));
  std::vector<Vec3> dirs;
  std::vector<double> texLum, texW;
  double meanL = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float* q = p.rgb.ptr<float>(y, x);
      dirs.push_back(sh::latLongDirection(x, y, w, h));
      texLum.push_back(lum(Vec3(q[0], q[1], q[2])));
      texW.push_back(dOmega[y]);
      meanL += texLum.back() * dOmega[y];
    }
  }
  meanL /= 4 * fl::kPi;
  std::vector<double> eRef(normals.size(), 0.0);
  double meanE = 0;
  for (std::size_t k = 0; k < normals.size(); ++k) {
    for (std::size_t t = 0; t < dirs.size(); ++t)
      eRef[k] += texLum[t] * texW[t] * std::max(0.0, normals[k].dot(dirs[t]));
    meanE += eRef[k] / normals.size();
  }
  std::vector<Row> rows;
  for (int band = 1; band <= maxBand; ++band) {
    const auto t0 = Clock::now();
    auto proj = sh::projectLatLong(pix, w, h, 3 * w, band);
    const double projectMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (!proj) {
      std::fprintf(stderr, "%s: %s\n", p.name.c_str(), proj.error().message.c_str());
      continue;
    }
    for (bool windowed : {false, true}) {
      Row r;
      r.env = p.name;
      r.band = band;
      r.windowed = windowed;
      r.projectMs = projectMs;
      sh::Coeffs rad = luminanceCoeffs(proj->coeffs);
      sh::Coeffs irr = rad;
      if (windowed) {
        // Radiance and irradiance get their own non-negative widths (sinc^4, Filament's family).
        auto wr = sh::nonNegativeWindowWidth(rad, sh::Window::Sinc4, false);
        auto wi = sh::nonNegativeWindowWidth(irr, sh::Window::Sinc4, true);
        if (wr) sh::applyBandWeights(rad, sh::windowWeights(sh::Window::Sinc4, band, *wr));
        if (wi) sh::applyBandWeights(irr, sh::windowWeights(sh::Window::Sinc4, band, *wi));
        r.windowWidth = wi ? *wi : 0;
      }
      sh::convolveIrradiance(irr);
      // Radiance reconstruction error over the map.
      double se = 0, minL = 1e300;
      std::vector<double> y(static_cast<std::size_t>(fl::shCount(band)));
      for (std::size_t t = 0; t < dirs.size(); ++t) {
        sh::evalBasis(dirs[t], band, y);
        double v = 0;
        for (std::size_t i = 0; i < y.size(); ++i) v += rad[i] * y[i];
        se += (v - texLum[t]) * (v - texLum[t]) * texW[t];
        minL = std::min(minL, v);
      }
      r.radianceRms = std::sqrt(se / (4 * fl::kPi)) / meanL;
      r.radianceMinRel = std::min(0.0, minL) / meanL;
      double seE = 0, maxE = 0;
      for (std::size_t k = 0; k < normals.size(); ++k) {
        const double e = sh::evalSum(irr, normals[k]);
        seE += (e - eRef[k]) * (e - eRef[k]);
        maxE = std::max(maxE, std::abs(e - eRef[k]));
      }
      r.irrRms = std::sqrt(seE / normals.size()) / meanE;
      r.irrMax = maxE / meanE;
      r.irrMinRel = std::min(0.0, sh::minimumOnSphere(irr).value) / meanE;
      r.evalNs =
          timeNs([&](long i) { return sh::evalSum(irr, normals[static_cast<std::size_t>(i) % normals.size()]); });
      rows.push_back(r);
    }
  }
  return rows;
}

// Brute-force irradiance (luminance) from a sky plus its sun (exact directional term).
double skyReference(const sky::Sky& s, const Vec3& n) {
  std::vector<double> x, w;
  sh::gaussLegendreNodes(64, x, w);
  double e = 0;
  for (int hemi = 0; hemi < 2; ++hemi) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double z = hemi == 0 ? 0.5 * (x[i] + 1) : 0.5 * (x[i] - 1), r = std::sqrt(1 - z * z);
      for (int j = 0; j < 128; ++j) {
        const double phi = 2 * fl::kPi * (j + 0.5) / 128;
        const Vec3 d(r * std::cos(phi), r * std::sin(phi), z);
        e += lum(s.radiance(d)) * 0.5 * w[i] * 2 * fl::kPi / 128 * std::max(0.0, n.dot(d));
      }
    }
  }
  return e + std::max(0.0, n.dot(s.sunDirection())) * lum(s.sunIlluminance());
}

std::vector<PlanRow> planRows(const std::vector<Vec3>& normals) {
  std::vector<PlanRow> rows;
  struct Case {
    std::string name;
    sky::SkyParams params;
  };
  std::vector<Case> cases(2);
  cases[0].name = "clear T=3, sun zenith 40";
  cases[0].params.sunDirection = fl::enuFromAzimuthZenith(fl::degToRad(150), fl::degToRad(40));
  cases[1].name = "overcast, sun zenith 55";
  cases[1].params.sunDirection = fl::enuFromAzimuthZenith(fl::degToRad(150), fl::degToRad(55));
  cases[1].params.condition = sky::SkyCondition::Overcast;
  for (const Case& c : cases) {
    auto s = sky::Sky::create(c.params);
    if (!s) continue;
    std::vector<double> ref;
    double meanE = 0;
    for (const Vec3& n : normals) {
      ref.push_back(skyReference(*s, n));
      meanE += ref.back() / normals.size();
    }
    auto measurePlan = [&](const std::string& name, const sky::SkyLighting& l, bool sunInSh, bool windowSun) {
      PlanRow r;
      r.sky = c.name;
      r.plan = name;
      r.coeffs = fl::shCount(l.plan.skyBand);
      r.sun = l.hasSun;
      sh::Coeffs irr = luminanceCoeffs(l.skyRadiance);
      if (sunInSh && s->sunVisible()) {  // the sun as an exact cap in the SH instead of a directional light
        const auto zh = sh::capZonal(sky::kSunAngularRadius, l.plan.skyBand);
        sh::Coeffs sun(irr.size());
        sh::rotateZonal(zh, s->sunDirection(), sun);
        const double radiance = lum(s->sunIlluminance()) / s->sunSolidAngle();
        for (std::size_t i = 0; i < irr.size(); ++i) irr[i] += radiance * sun[i];
        if (windowSun) {
          auto wi = sh::nonNegativeWindowWidth(irr, sh::Window::Sinc4, true);
          if (wi) sh::applyBandWeights(irr, sh::windowWeights(sh::Window::Sinc4, l.plan.skyBand, *wi));
        }
      }
      sh::convolveIrradiance(irr);
      const Vec3 sunDir = l.sunDirection;
      const double sunE = l.hasSun ? lum(l.sunIlluminance) : 0;
      auto eval = [&](const Vec3& n) { return sh::evalSum(irr, n) + std::max(0.0, n.dot(sunDir)) * sunE; };
      double se = 0, mx = 0, mn = 0;
      for (std::size_t k = 0; k < normals.size(); ++k) {
        const double e = eval(normals[k]);
        se += (e - ref[k]) * (e - ref[k]);
        mx = std::max(mx, std::abs(e - ref[k]));
        mn = std::min(mn, e);
      }
      r.irrRms = std::sqrt(se / normals.size()) / meanE;
      r.irrMax = mx / meanE;
      r.irrMinRel = mn / meanE;
      r.evalNs = timeNs([&](long i) { return eval(normals[static_cast<std::size_t>(i) % normals.size()]); });
      rows.push_back(r);
    };
    const sky::LightingPlan plan = sky::planLighting(*s);
    measurePlan("planned: " + plan.reason, sky::projectSky(*s, plan), false, false);
    for (int band : {1, 2, 4, 8}) {
      sky::LightingPlan p = sky::fullPlan(*s, band);
      measurePlan("directional sun + band " + std::to_string(band) + " sky", sky::projectSky(*s, p), false, false);
    }
    if (s->sunVisible()) {
      for (int band : {2, 4, 8}) {
        sky::LightingPlan p = sky::fullPlan(*s, band);
        p.sun = false;
        measurePlan("sun inside SH, band " + std::to_string(band), sky::projectSky(*s, p), true, false);
        measurePlan("sun inside SH, band " + std::to_string(band) + ", windowed", sky::projectSky(*s, p), true, true);
      }
    }
  }
  return rows;
}

void plot(const std::vector<Row>& rows, int maxBand, const std::string& path) {
  const int W = 900, H = 560, left = 80, right = 20, top = 40, bottom = 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const double lo = -4, hi = 0;  // log10 relative error
  auto px = [&](double band, double err) {
    const double e = std::clamp(std::log10(std::max(err, 1e-12)), lo, hi);
    return cv::Point(static_cast<int>(left + (band - 1) / std::max(1, maxBand - 1) * (W - left - right)),
                     static_cast<int>(top + (hi - e) / (hi - lo) * (H - top - bottom)));
  };
  for (int d = static_cast<int>(lo); d <= static_cast<int>(hi); ++d) {
    cv::line(img, px(1, std::pow(10, d)), px(maxBand, std::pow(10, d)), cv::Scalar(220, 220, 220));
    cv::putText(img, "1e" + std::to_string(d), px(1, std::pow(10, d)) + cv::Point(-60, 5), cv::FONT_HERSHEY_SIMPLEX,
                0.45, cv::Scalar(0, 0, 0));
  }
  for (int b = 1; b <= maxBand; ++b) {
    cv::putText(img, std::to_string(b), px(b, 1e-4) + cv::Point(-4, 20), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0));
  }
  cv::putText(img, "SH band L (irradiance RMS error / mean, solid: no window, dashed: sinc^4 non-negative window)",
              cv::Point(left, H - 15), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0));
  const cv::Scalar colours[] = {{200, 50, 30},  {30, 140, 30},  {30, 30, 200},
                                {160, 30, 160}, {20, 150, 200}, {90, 90, 90}};
  std::vector<std::string> envs;
  for (const Row& r : rows) {
    if (std::find(envs.begin(), envs.end(), r.env) == envs.end()) envs.push_back(r.env);
  }
  for (std::size_t e = 0; e < envs.size(); ++e) {
    const cv::Scalar col = colours[e % 6];
    for (bool windowed : {false, true}) {
      cv::Point prev(-1, -1);
      for (const Row& r : rows) {
        if (r.env != envs[e] || r.windowed != windowed) continue;
        const cv::Point p = px(r.band, r.irrRms);
        if (prev.x >= 0) {
          if (!windowed) {
            cv::line(img, prev, p, col, 2, cv::LINE_AA);
          } else {
            for (int k = 0; k < 10; k += 2)
              cv::line(img, prev + (p - prev) * k / 10, prev + (p - prev) * (k + 1) / 10, col, 2);
          }
        }
        cv::circle(img, p, 3, col, cv::FILLED);
        prev = p;
      }
    }
    cv::putText(img, envs[e], cv::Point(W - 200, top + 20 + 20 * static_cast<int>(e)), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                col, 2);
  }
  cv::putText(img, "facelight-shreport: irradiance error vs SH band", cv::Point(left, 25), cv::FONT_HERSHEY_SIMPLEX,
              0.6, cv::Scalar(0, 0, 0), 2);
  cv::imwrite(path, img);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-shreport: SH lighting error against run time (Markdown + CSV + PNG)"};
  std::string probes = std::string(FACELIGHT_SHARED_DIR) + "/data/probes";
  std::string out = "sh-report";
  int maxBand = 8, nNormals = 256;
  app.add_option("--probes", probes, "folder with the lat-long .hdr probes")->check(CLI::ExistingDirectory);
  app.add_option("-o,--out", out, "output folder");
  app.add_option("--max-band", maxBand, "largest SH band L (1..12)")->check(CLI::Range(1, 12));
  app.add_option("--normals", nNormals, "Fibonacci normals for the irradiance error")->check(CLI::Range(16, 4096));
  CLI11_PARSE(app, argc, argv);
  std::filesystem::create_directories(out);
  const auto normals = fibonacciNormals(nNormals);

  std::vector<Probe> list;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(probes)) {
    if (e.path().extension() == ".hdr") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    cv::Mat bgr = cv::imread(f.string(), cv::IMREAD_UNCHANGED);
    if (bgr.empty() || bgr.type() != CV_32FC3) {
      std::fprintf(stderr, "%s: not a float RGB Radiance .hdr (OpenCV imread), skipped\n", f.string().c_str());
      continue;
    }
    Probe p{f.stem().string(), {}};
    cv::cvtColor(bgr, p.rgb, cv::COLOR_BGR2RGB);
    list.push_back(std::move(p));
  }
  if (list.empty()) {
    std::fprintf(stderr, "no probes found in %s\n", probes.c_str());
    return 2;
  }
  std::vector<Row> rows;
  for (const Probe& p : list) {
    std::fprintf(stderr, "probe %s (%dx%d)...\n", p.name.c_str(), p.rgb.cols, p.rgb.rows);
    auto r = probeRows(p, maxBand, normals);
    rows.insert(rows.end(), r.begin(), r.end());
  }
  std::fprintf(stderr, "sky plans...\n");
  const auto plans = planRows(normals);

  std::ofstream csv(out + "/sh_error.csv");
  csv << "env,band,coeffs,windowed,window_width,radiance_rms_rel,radiance_min_rel,irradiance_rms_rel,"
         "irradiance_max_rel,irradiance_min_rel,eval_ns_per_normal,project_ms\n";
  for (const Row& r : rows) {
    csv << r.env << ',' << r.band << ',' << fl::shCount(r.band) << ',' << r.windowed << ',' << r.windowWidth << ','
        << r.radianceRms << ',' << r.radianceMinRel << ',' << r.irrRms << ',' << r.irrMax << ',' << r.irrMinRel << ','
        << r.evalNs << ',' << r.projectMs << '\n';
  }
  std::ofstream pcsv(out + "/sky_plans.csv");
  pcsv << "sky,plan,coeffs,sun_directional,irradiance_rms_rel,irradiance_max_rel,irradiance_min_rel,eval_ns_per_"
          "normal\n";
  for (const PlanRow& r : plans) {
    pcsv << '"' << r.sky << "\",\"" << r.plan << "\"," << r.coeffs << ',' << r.sun << ',' << r.irrRms << ',' << r.irrMax
         << ',' << r.irrMinRel << ',' << r.evalNs << '\n';
  }
  plot(rows, maxBand, out + "/sh_error.png");

  std::ofstream md(out + "/sh_report.md");
  char buf[512];
  md << "# SH lighting: error against run time\n\nGenerated by `facelight-shreport --probes " << probes << " -o " << out
     << " --max-band " << maxBand << " --normals " << nNormals << "`.\n\n"
     << "Errors are of luminance, relative to the environment's mean radiance (radiance) or mean irradiance over "
     << nNormals
     << " Fibonacci normals (irradiance). The reference is brute force over every texel of the map. "
        "`min` is the most negative value (negative light) relative to the mean. Windowed rows use the sinc^4 window "
        "at the widest width that keeps the reconstruction non-negative (`sh::nonNegativeWindowWidth`). Times are "
        "wall-clock on this machine (shared CPU: compare rows with each other, not across runs).\n\n"
     << "![irradiance error vs band](sh_error.png)\n\n"
     << "| env | L | coeffs | window | radiance RMS | radiance min | irradiance RMS | irradiance max | irradiance min "
        "| eval ns/normal | project ms |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    std::snprintf(buf, sizeof buf, "| %s | %d | %d | %s | %.4f | %.4f | %.5f | %.5f | %.5f | %.0f | %.1f |\n",
                  r.env.c_str(), r.band, fl::shCount(r.band), r.windowed ? "sinc4" : "off", r.radianceRms,
                  r.radianceMinRel, r.irrRms, r.irrMax, r.irrMinRel, r.evalNs, r.projectMs);
    md << buf;
  }
  md << "\n## Sky plans: what the scene needs (render/sky `planLighting`)\n\n"
     << "Reference: split Gauss-Legendre (64 x 128 per hemisphere) over the sky and ground plus the exact sun term.\n\n"
     << "| sky | plan | SH coeffs | directional sun | irradiance RMS | irradiance max | irradiance min | eval "
        "ns/normal "
        "|\n|---|---|---|---|---|---|---|---|\n";
  for (const PlanRow& r : plans) {
    std::snprintf(buf, sizeof buf, "| %s | %s | %d | %s | %.5f | %.5f | %.5f | %.0f |\n", r.sky.c_str(), r.plan.c_str(),
                  r.coeffs, r.sun ? "yes" : "no", r.irrRms, r.irrMax, r.irrMinRel, r.evalNs);
    md << buf;
  }
  std::printf("wrote %s/sh_report.md, sh_error.csv, sky_plans.csv, sh_error.png\n", out.c_str());
  return 0;
}
