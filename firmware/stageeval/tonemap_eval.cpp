// facelight-stageeval tonemap: the Reinhard 2002 global operator (render/tonemap) against a double-precision
// reference of the full operator, over the knobs of its statistics.
//
//   L̄w = exp( (1/N) Σ log(δ + Lw) )     eq. 1 (exp of the mean log: numerics.md §4, the paper's typo)
//   L  = (a / L̄w) Lw,  Ld = L (1 + L / L²white) / (1 + L)       eqs. 2 and 4 (L_white = ∞: eq. 3)
//   C_d = min(C_w · Ld / Lw, 1)                                    colour by the luminance ratio
//
// Knobs: measure()'s stride k (L̄w and the auto white point from every k-th pixel of every k-th row, ~N/k²
// samples), the white point (auto = the largest scaled luminance, or ∞ = eq. 3, what the renderer uses), and the
// log sum's precision (the library's double Kahan sum, or a naive float sum written here to show what double buys:
// numerics.md §4 measured 1.2e-4 relative on L̄w over 8.3 Mpx). The error of a setting is against the reference
// of the *same* operator (same white-point rule) computed in double over every pixel, so it is the error the knob
// costs, not a difference between operators.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facelight/render/tonemap.hpp"
#include "stageeval.hpp"

namespace facelight::stageeval {
namespace {

namespace fs = std::filesystem;
namespace tmo = facelight::tonemap;

constexpr double kKey = 0.18;    // a, the renderer's and ReinhardParams' default
constexpr double kDelta = 1e-4;  // δ, ditto

struct Resolution {
  int width, height;
  int reps;  // timed repetitions per frame and setting (the median counts)
};

Resolution resolutionFor(Size s) { return s == Size::Smoke ? Resolution{160, 90, 3} : Resolution{1280, 720, 11}; }

struct Frame {
  std::string name;
  cv::Mat rgb;  // CV_32FC3, continuous, linear RGB
  [[nodiscard]] tmo::HdrImageView view() const {
    return {rgb.ptr<float>(), rgb.cols, rgb.rows, 3 * static_cast<std::size_t>(rgb.cols)};
  }
};

/// The lat-long probes, resampled to the evaluation size. A missing folder or unreadable file is skipped, saying so.
std::vector<Frame> loadProbes(const fs::path& dir, const Resolution& r) {
  std::vector<Frame> frames;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    std::fprintf(stderr, "tonemap: no probe folder %s: the probes are skipped, the synthetic frame alone is used\n",
                 dir.string().c_str());
    return frames;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".hdr") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    const cv::Mat bgr = cv::imread(f.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_COLOR);
    if (bgr.empty() || bgr.type() != CV_32FC3) {
      std::fprintf(stderr, "tonemap: %s is not a float RGB Radiance .hdr, skipped\n", f.string().c_str());
      continue;
    }
    Frame fr{f.stem().string(), {}};
    cv::Mat rgb, sized;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    const bool shrink = r.width < rgb.cols;
    cv::resize(rgb, sized, cv::Size(r.width, r.height), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
    fr.rgb = cv::max(sized, 0.0f);  // linear interpolation cannot ring, but keep the reference's domain explicit
    std::fprintf(stderr, "tonemap: probe %s %dx%d -> %dx%d\n", fr.name.c_str(), bgr.cols, bgr.rows, r.width, r.height);
    frames.push_back(std::move(fr));
  }
  return frames;
}

/// A 1e6:1 site frame: sky 10..100 (bluish gradient), ground stones 0.05..2 (8-px value noise and ±20 % grain), a
/// trench band at 1e-3..1e-2, and a sun disc at 1e3 (radius 0.5 % of the width, at least 1.5 px). Fixed seed.
Frame syntheticFrame(const Resolution& r) {
  std::mt19937 rng(2002);
  std::uniform_real_distribution<double> u(0, 1);
  const int cell = 8, gw = r.width / cell + 2, gh = r.height / cell + 2;
  std::vector<double> grid(static_cast<std::size_t>(gw * gh));
  for (double& g : grid) g = u(rng);
  auto noise = [&](int x, int y) {  // bilinear value noise in [0, 1]
    const double fx = static_cast<double>(x) / cell, fy = static_cast<double>(y) / cell;
    const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
    const double tx = fx - ix, ty = fy - iy;
    auto g = [&](int i, int j) { return grid[static_cast<std::size_t>(j * gw + i)]; };
    return (1 - ty) * ((1 - tx) * g(ix, iy) + tx * g(ix + 1, iy)) +
           ty * ((1 - tx) * g(ix, iy + 1) + tx * g(ix + 1, iy + 1));
  };
  const double horizon = 0.4 * r.height, sunX = 0.7 * r.width, sunY = 0.15 * r.height;
  const double sunR = std::max(1.5, 0.005 * r.width);
  Frame f{"synthetic-1e6", cv::Mat(r.height, r.width, CV_32FC3)};
  for (int y = 0; y < r.height; ++y) {
    for (int x = 0; x < r.width; ++x) {
      double e;  // log10 luminance
      Vec3 tint;
      if (std::hypot(x - sunX, y - sunY) <= sunR) {  // the sun
        e = 3;
        tint = Vec3(1, 1, 1);
      } else if (y < horizon) {  // sky, 100 at the top to 10 at the horizon
        e = 2 - y / horizon;
        tint = Vec3(0.75, 0.9, 1.25);
      } else if (y >= 0.7 * r.height && y < 0.82 * r.height) {  // the trench's shadow
        e = -3 + noise(x, y);
        tint = Vec3(1, 0.95, 0.85);
      } else {  // stones, with a per-pixel grain
        e = -1.3 + 1.6 * noise(x, y) + std::log10(0.8 + 0.4 * u(rng));
        tint = Vec3(1.05, 1, 0.9);
      }
      const Vec3 c = std::pow(10.0, e) / tmo::luminance(tint) * tint;
      auto& px = f.rgb.at<cv::Vec3f>(y, x);
      px = cv::Vec3f(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()));
    }
  }
  return f;
}

// ---- the reference: the full operator in double over every pixel ----

struct Reference {
  double logAverage = 0;  // eq. 1 over all N pixels, Kahan-compensated double
  double maxLuminance = 0;
};

Reference referenceOf(const Frame& f) {
  Reference ref;
  double sum = 0, comp = 0;
  const float* p = f.rgb.ptr<float>();
  const std::size_t n = f.rgb.total();
  for (std::size_t i = 0; i < n; ++i, p += 3) {
    const double lw = tmo::luminance(Vec3(p[0], p[1], p[2]));
    ref.maxLuminance = std::max(ref.maxLuminance, lw);
    const double term = std::log(kDelta + lw) - comp;
    const double t = sum + term;
    comp = (t - sum) - term;
    sum = t;
  }
  ref.logAverage = std::exp(sum / static_cast<double>(n));
  return ref;
}

/// Eqs. 2 and 4 and the luminance ratio in double, for a finite non-negative pixel (what applyPixel computes).
Vec3 referencePixel(const Vec3& c, double scale, double invWhite2) {
  const double lw = tmo::luminance(c);
  if (!(lw > 0)) return Vec3::Zero();
  const double l = scale * lw;
  const double ld = std::clamp(l * (1 + l * invWhite2) / (1 + l), 0.0, 1.0);
  return (c * (ld / lw)).cwiseMin(1.0);
}

// ---- the sweep ----

struct Setting {
  int stride = 1;
  bool autoWhite = false;
  bool floatSum = false;
  [[nodiscard]] std::string label() const {
    return "stride=" + std::to_string(stride) + " white=" + (autoWhite ? "auto" : "inf") +
           " accum=" + (floatSum ? "float" : "double");
  }
  /// What the shipped renderer does (render/gl estimateToneMapping: ToneMapping::white = 1e30, i.e. eq. 3; its
  /// log-average is a double sum; it samples the object, not a frame, so the frame's own stride is 1).
  [[nodiscard]] bool isDefault() const { return stride == 1 && !autoWhite && !floatSum; }
};

std::vector<Setting> sweep() {
  std::vector<Setting> s;
  for (bool autoWhite : {false, true})
    for (int k : {1, 2, 4, 8, 16}) s.push_back({k, autoWhite, false});
  for (int k : {1, 4, 16}) s.push_back({k, false, true});
  return s;
}

/// measure() with the log sum naive in float (this tool's variant, not the library's): eq. 1 as a float port
/// would write it. The largest luminance is still double, so only the accumulation differs.
tmo::FrameStats measureFloatSum(const tmo::HdrImageView& img, int stride) {
  tmo::FrameStats st;
  float sum = 0;
  for (int y = 0; y < img.height; y += stride) {
    const float* row = img.data + static_cast<std::size_t>(y) * img.strideFloats;
    for (int x = 0; x < img.width; x += stride) {
      const float* p = row + 3 * static_cast<std::size_t>(x);
      const double lw = tmo::luminance(Vec3(p[0], p[1], p[2]).cwiseMax(0.0));
      st.maxLuminance = std::max(st.maxLuminance, lw);
      sum += std::log(static_cast<float>(kDelta + lw));
      ++st.finitePixels;
    }
  }
  st.logAverage = std::exp(static_cast<double>(sum / static_cast<float>(st.finitePixels)));
  return st;
}

struct FrameResult {
  double sumSq = 0, maxAbs = 0;  // over every channel of every pixel, display units
  std::size_t values = 0;
  double logAverageRelErr = 0;
  double cpuMs = 0, measureMs = 0;  // medians over the repetitions
  std::size_t samples = 0;          // pixels in the statistics
};

/// One setting on one frame: the timed stage (statistics + uniforms + apply, thread CPU time, median of `reps`),
/// then its output against the reference.
Result<FrameResult> evaluate(const Frame& f, const Reference& ref, const Setting& s, int reps,
                             std::vector<float>& out) {
  tmo::ReinhardParams params;
  params.key = kKey;
  params.delta = kDelta;
  params.whitePoint = s.autoWhite ? 0.0 : std::numeric_limits<double>::infinity();
  const tmo::HdrImageView view = f.view();
  std::vector<double> total, stats;
  tmo::FrameStats st;
  for (int rep = 0; rep < reps; ++rep) {
    const double t0 = threadCpuNs();
    if (s.floatSum) {
      st = measureFloatSum(view, s.stride);
    } else {
      auto m = tmo::measure(view, kDelta, s.stride);
      if (!m) return m.error();
      st = *m;
    }
    const double t1 = threadCpuNs();
    auto u = tmo::uniformsFor(st, params);
    if (!u) return u.error();
    if (Status a = tmo::apply(view, *u, out); !a) return a.error();
    const double t2 = threadCpuNs();
    stats.push_back((t1 - t0) * 1e-6);
    total.push_back((t2 - t0) * 1e-6);
  }
  FrameResult r;
  r.cpuMs = median(total);
  r.measureMs = median(stats);
  r.samples = st.finitePixels;
  r.logAverageRelErr = std::abs(st.logAverage / ref.logAverage - 1);
  const double scale = kKey / ref.logAverage;
  const double white = scale * ref.maxLuminance;
  const double invWhite2 = s.autoWhite && white > 0 ? 1 / (white * white) : 0.0;
  const float* p = f.rgb.ptr<float>();
  for (std::size_t i = 0; i < f.rgb.total(); ++i) {
    const Vec3 want = referencePixel(Vec3(p[3 * i], p[3 * i + 1], p[3 * i + 2]), scale, invWhite2);
    for (int c = 0; c < 3; ++c) {
      const double d = static_cast<double>(out[3 * i + static_cast<std::size_t>(c)]) - want[c];
      r.sumSq += d * d;
      r.maxAbs = std::max(r.maxAbs, std::abs(d));
    }
  }
  r.values = 3 * f.rgb.total();
  return r;
}

Row summarise(const Setting& s, const std::vector<Frame>& frames, const std::vector<FrameResult>& res) {
  Row row;
  row.setting = s.label();
  row.isDefault = s.isDefault();
  row.errorUnit = "display_rms";
  double sumSq = 0, maxAbs = 0, maxRel = 0, cpu = 0, meas = 0;
  std::size_t values = 0;
  for (const FrameResult& r : res) {
    sumSq += r.sumSq;
    values += r.values;
    maxAbs = std::max(maxAbs, r.maxAbs);
    maxRel = std::max(maxRel, r.logAverageRelErr);
    cpu += r.cpuMs / static_cast<double>(res.size());
    meas += r.measureMs / static_cast<double>(res.size());
  }
  row.error = std::sqrt(sumSq / static_cast<double>(values));
  row.cpuMs = cpu;
  row.extra = {{"error_max", num(maxAbs, 6)},
               {"logavg_relerr_max", num(maxRel, 6)},
               {"measure_ms", num(meas, 6)},
               {"samples_per_frame", std::to_string(res.front().samples)}};
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const FrameResult& r = res[i];
    row.extra.emplace_back("rms_" + frames[i].name, num(std::sqrt(r.sumSq / static_cast<double>(r.values)), 6));
    row.extra.emplace_back("max_" + frames[i].name, num(r.maxAbs, 6));
    row.extra.emplace_back("logavg_relerr_" + frames[i].name, num(r.logAverageRelErr, 6));
  }
  return row;
}

std::vector<std::string> notesFor(const Resolution& r, const std::vector<Frame>& frames, const fs::path& probes) {
  std::string inputs;
  for (const Frame& f : frames) inputs += (inputs.empty() ? "" : ", ") + f.name;
  return {
      "Inputs (" + std::to_string(frames.size()) + " frames, each " + std::to_string(r.width) + "x" +
          std::to_string(r.height) + "): " + inputs + ". The probes are the lat-long Radiance files in `" +
          probes.string() +
          "` (256x128) resampled to that size (bilinear up, area down); synthetic-1e6 is a 1e6:1 site frame made "
          "here (sky 10..100, stones 0.05..2 with a per-pixel grain, a trench 1e-3..1e-2, a sun disc 1e3 of radius "
          "0.5 % of the width). The probes carry 256x128 pixels of detail: resampled up, a stride of k samples "
          "about every k·256/width-th pixel of the original, so their subsampling errors are optimistic against a "
          "native frame of that size.",
      "Stage: render/tonemap `measure(img, δ, stride)` + `uniformsFor` + `apply` (the float CPU twin of the shader), "
      "a = 0.18, δ = 1e-4, no sRGB encoding. Error: the output against the same operator (same white-point rule) "
      "in double over every pixel — eq. 1 Kahan-summed, eqs. 2 and 4, colour by the luminance ratio, channels "
      "clamped to 1 — in linear display units [0, 1]; `error` is the RMS over every channel of every pixel of every "
      "input, `error_max` the largest, `logavg_relerr_*` |L̄w / L̄w_ref − 1|.",
      "Knobs: `stride=k` samples every k-th pixel of every k-th row for L̄w and the auto white point (a library "
      "option, tests/tonemap); `white=auto` is the largest scaled luminance (sampled), `white=inf` eq. 3; "
      "`accum=float` is a naive float log sum written in this tool (not a library option) to show what the "
      "library's double Kahan sum buys.",
      "Default: `stride=1 white=inf accum=double`, what the shipped renderer uses (render/gl `ToneMapping::white = "
      "1e30`, i.e. eq. 3, set by `estimateToneMapping` from facelightd's back path). Note that the renderer does not "
      "call `measure()`: it takes L̄w in double over at most 4096 of the object's vertices, which on a 1280x720 "
      "frame is the sample count of stride ≈ 15, and δ = 1e-4, a = 0.18 as here.",
      "Time: thread CPU time (CLOCK_THREAD_CPUTIME_ID) of measure + uniformsFor + apply per frame, median of " +
          std::to_string(r.reps) +
          " repetitions, averaged over the inputs (`cpu_ms`); `measure_ms` is the statistics alone. One core, "
          "RelWithDebInfo, a shared machine.",
  };
}

}  // namespace

Result<Table> evaluateTonemap(const TonemapOptions& options) {
  const Resolution res = resolutionFor(options.size);
  std::vector<Frame> frames = loadProbes(options.probes, res);
  frames.push_back(syntheticFrame(res));
  std::vector<Reference> refs;
  for (const Frame& f : frames) refs.push_back(referenceOf(f));
  std::vector<float> out(3 * static_cast<std::size_t>(res.width) * static_cast<std::size_t>(res.height));
  Table table;
  table.title = "Tone mapping (Reinhard 2002 global): error against run time";
  table.notes = notesFor(res, frames, options.probes);
  const std::vector<Setting> settings = sweep();
  for (std::size_t i = 0; i < settings.size(); ++i) {
    std::vector<FrameResult> results;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      auto r = evaluate(frames[k], refs[k], settings[i], res.reps, out);
      if (!r) return makeError(frames[k].name + ", " + settings[i].label() + ": " + r.error().message);
      results.push_back(*r);
    }
    table.rows.push_back(summarise(settings[i], frames, results));
    const Row& row = table.rows.back();
    std::fprintf(stderr, "tonemap: [%zu/%zu] %s: RMS %.3g, max %.3g, %.3f ms/frame\n", i + 1, settings.size(),
                 row.setting.c_str(), row.error, std::stod(row.extra[0].second), row.cpuMs);
  }
  return table;
}

}  // namespace facelight::stageeval
