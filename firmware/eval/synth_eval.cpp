#include "synth_eval.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "facelight/datasets/face_model_builder.hpp"
#include "facelight/datasets/progress.hpp"
#include "facelight/datasets/yaleb.hpp"
#include "facelight/face/pose.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "facelight/light/thesis_estimator.hpp"
#include "facelight/synth/face_render.hpp"
#include "yaleb_eval.hpp"

namespace facelight::eval {
namespace {

enum class Scenario { Sun, SunSky, Overcast, TwoLights, HeadRotation, HeadTurnView };
constexpr Scenario kScenarios[] = {Scenario::Sun,       Scenario::SunSky,       Scenario::Overcast,
                                   Scenario::TwoLights, Scenario::HeadRotation, Scenario::HeadTurnView};
// The scenarios with a sky (their ambient SH error is reported) and with a turned head.
bool hasSky(Scenario s) {
  return s == Scenario::Overcast || s == Scenario::SunSky || s == Scenario::HeadRotation || s == Scenario::HeadTurnView;
}
bool turnsHead(Scenario s) { return s == Scenario::HeadRotation || s == Scenario::HeadTurnView; }
const char* scenarioName(Scenario s) {
  switch (s) {
    case Scenario::Sun: return "sun";
    case Scenario::SunSky: return "sun-sky";
    case Scenario::Overcast: return "overcast";
    case Scenario::TwoLights: return "two-lights";
    case Scenario::HeadRotation: return "head-rotation";
    case Scenario::HeadTurnView: return "head-turn-view";
  }
  return "?";
}

double nowMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// ---- the random lighting of one frame --------------------------------------------------------------------------

// SplitMix64 (Steele, Lea & Flood 2014): independent seeds per (run seed, scenario, frame), so a frame's light does
// not depend on which other frames or estimators run.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

using Rng = std::mt19937_64;
double uniform(Rng& r, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(r); }

const Vec3 kTowardsCamera(0, 0, -1);

// Uniform over the spherical cap within maxAngle of `axis` (area-uniform: cos θ uniform on [cos maxAngle, 1]).
Vec3 uniformCap(Rng& r, const Vec3& axis, double maxAngle) {
  const double ct = 1 - uniform(r, 0, 1) * (1 - std::cos(maxAngle)), st = std::sqrt(std::max(0.0, 1 - ct * ct));
  const double phi = uniform(r, 0, 2 * kPi);
  const Vec3 a = std::abs(axis.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  const Vec3 t1 = axis.cross(a).normalized(), t2 = axis.cross(t1);
  return (ct * axis + st * (std::cos(phi) * t1 + std::sin(phi) * t2)).normalized();
}

// "Up" in the camera frame for a hand-held unit: image up (−y), tilted by up to 30° about a random horizontal axis.
Vec3 randomUp(Rng& r) {
  const double a = uniform(r, 0, 2 * kPi);
  const Vec3 axis(std::cos(a), 0, std::sin(a));
  return (Eigen::AngleAxisd(degToRad(uniform(r, 0, 30)), axis) * Vec3(0, -1, 0)).normalized();
}

// Irradiance of the ambient's band 0 on any normal: A_0 · L_00 · Y_00 (the mean ambient irradiance over normals).
double ambientDc(const Sh9& L) { return kPi * L[0] * 0.28209479177387814; }
Sh9 scaled(Sh9 L, double k) {
  for (double& v : L) v *= k;
  return L;
}

// A clear-sky-like sky: brightening towards the horizon and a circumsolar glow over a uniform ground (in the spirit of
// the Perez et al. 1993 all-weather model's gradation and circumsolar terms; not a calibrated sky), projected on SH
// bands 0..2, scaled so its mean irradiance is `dc`.
Sh9 clearSky(const Vec3& up, const Vec3& sun, double groundAlbedo, double dc) {
  const bool sunUp = sun.dot(up) > 0;
  const Sh9 L = synth::projectRadiance([&](const Vec3& w) {
    const double c = w.dot(up);
    if (c < 0) return groundAlbedo;
    return 1.0 + 0.6 * (1 - c) + (sunUp ? 2.0 * std::pow(std::max(0.0, w.dot(sun)), 8) : 0.0);
  });
  return scaled(L, dc / ambientDc(L));
}

// The CIE standard overcast sky, L(θ) = L_z (1 + 2 cos θ)/3 (Moon & Spencer 1942), over a Lambertian ground of albedo
// ρ_g lit by it: L_ground = ρ_g E_h / π with E_h = 7π/9 L_z, projected on SH bands 0..2, scaled to mean irradiance dc.
Sh9 overcastSky(const Vec3& up, double groundAlbedo, double dc) {
  const Sh9 L = synth::projectRadiance([&](const Vec3& w) {
    const double c = w.dot(up);
    return c >= 0 ? (1 + 2 * c) / 3 : groundAlbedo * 7.0 / 9.0;
  });
  return scaled(L, dc / ambientDc(L));
}

struct Frame {
  Scenario scenario{};
  std::size_t index = 0, subject = 0;
  synth::Lighting lighting;  ///< camera frame; lights strongest first
  Quat R_cam_head = Quat::Identity();
  bool overcast = false;
  Vec3 primary{0, 0, -1};  ///< the light the primary error is measured against (camera frame)
  double level = 0;        ///< 99th-percentile level of the face the exposure aims at
};

Frame sampleFrame(Scenario sc, std::size_t i, std::uint64_t seed, std::size_t subjects) {
  Frame f;
  f.scenario = sc;
  f.index = i;
  f.subject = i % subjects;
  // head-turn-view draws the frames of head-rotation: the two differ only in who registers the turned face.
  const Scenario drawn = sc == Scenario::HeadTurnView ? Scenario::HeadRotation : sc;
  Rng r(mix(mix(seed) ^ mix(static_cast<std::uint64_t>(drawn) * 1000003ULL + i)));
  const double cap = degToRad(100);
  auto sun = [&](double intensity) { return DirectionalLight{uniformCap(r, kTowardsCamera, cap), intensity, 0, 1}; };
  switch (sc) {
    case Scenario::Sun: f.lighting.lights = {sun(1.0)}; break;
    case Scenario::SunSky:
    case Scenario::HeadRotation:
    case Scenario::HeadTurnView: {
      f.lighting.lights = {sun(1.0)};
      f.lighting.ambient =
          clearSky(randomUp(r), f.lighting.lights[0].direction, uniform(r, 0.1, 0.3), uniform(r, 0.1, 0.5));
      if (turnsHead(sc)) {
        const double yaw = degToRad(uniform(r, -30, 30)), pitch = degToRad(uniform(r, -30, 30)),
                     roll = degToRad(uniform(r, -20, 20));
        f.R_cam_head = Quat(Eigen::AngleAxisd(roll, Vec3::UnitZ()) * Eigen::AngleAxisd(yaw, Vec3::UnitY()) *
                            Eigen::AngleAxisd(pitch, Vec3::UnitX()));
      }
      break;
    }
    case Scenario::Overcast: {
      f.overcast = true;
      f.lighting.ambient = overcastSky(randomUp(r), uniform(r, 0.1, 0.3), 1.0);
      if (i % 2 == 1) f.lighting.lights = {sun(uniform(r, 0.02, 0.10))};  // a sun at ≤ 10 % of the ambient
      break;
    }
    case Scenario::TwoLights: {
      const DirectionalLight first = sun(1.0);
      for (int tries = 0; tries < 1000; ++tries) {
        const double sep = degToRad(uniform(r, 40, 140));
        const Vec3 a = std::abs(first.direction.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
        const Vec3 t1 = first.direction.cross(a).normalized(), t2 = first.direction.cross(t1);
        const double phi = uniform(r, 0, 2 * kPi);
        const Vec3 d =
            (std::cos(sep) * first.direction + std::sin(sep) * (std::cos(phi) * t1 + std::sin(phi) * t2)).normalized();
        if (angleBetween(d, kTowardsCamera) > cap) continue;  // the face must see it too
        f.lighting.lights = {first, DirectionalLight{d, uniform(r, 0.3, 1.0), 0, 1}};
        break;
      }
      if (f.lighting.lights.empty()) f.lighting.lights = {first};
      break;
    }
  }
  f.level = uniform(r, 190, 265);  // the brightest 1 % of the face just below or into saturation
  f.primary = f.lighting.lights.empty() || f.overcast ? synth::lightVector(f.lighting).normalized()
                                                      : f.lighting.lights.front().direction;
  return f;
}

// ---- the estimators ---------------------------------------------------------------------------------------------

struct SynthEstimator {
  std::string name;
  std::vector<Scenario> scenarios;
  std::function<std::unique_ptr<light::LightEstimator>(const light::FaceModel&)> make;
  /// head-turn-view: register the view by the in-plane similarity (the pose only rotates the normals) instead of
  /// the turned head's weak-perspective view — the live path before the 3-D registration, kept to measure it.
  bool flatRegistration = false;
  [[nodiscard]] bool runsOn(Scenario s) const {
    return std::find(scenarios.begin(), scenarios.end(), s) != scenarios.end();
  }
};

std::vector<SynthEstimator> estimators(const light::ShadingSettings& base) {
  const std::vector<Scenario> all(std::begin(kScenarios), std::end(kScenarios));
  light::ShadingSettings two = base;
  two.maxLights = 2;
  light::ShadingSettings sh2 = base;
  sh2.ambientOrder = 2;
  const light::ShadingSettings lambert = light::lambertianRenderSettings(base);  // the renderer's own profile
  return {
      {"shading", all,
       [base](const light::FaceModel& m) { return std::make_unique<light::ShadingEstimator>(m, base, nowMs); }},
      {"shading-l2",
       {Scenario::Sun, Scenario::TwoLights},
       [two](const light::FaceModel& m) { return std::make_unique<light::ShadingEstimator>(m, two, nowMs); }},
      {"shading-sh2",
       {Scenario::SunSky, Scenario::Overcast, Scenario::HeadRotation, Scenario::HeadTurnView},
       [sh2](const light::FaceModel& m) { return std::make_unique<light::ShadingEstimator>(m, sh2, nowMs); }},
      {"shading-lambert",
       {Scenario::Sun, Scenario::SunSky, Scenario::Overcast, Scenario::HeadRotation},
       [lambert](const light::FaceModel& m) { return std::make_unique<light::ShadingEstimator>(m, lambert, nowMs); }},
      {"shading-flat",
       {Scenario::HeadTurnView},
       [base](const light::FaceModel& m) { return std::make_unique<light::ShadingEstimator>(m, base, nowMs); },
       true},
      {"thesis", all,
       [](const light::FaceModel& m) {
         return std::make_unique<light::ThesisEstimator>(m, light::ThesisSettings{}, nowMs);
       }},
      {"frontal", all, [](const light::FaceModel&) { return std::make_unique<light::FrontalGuess>(); }},
  };
}

// ---- per-frame measures ------------------------------------------------------------------------------------------

struct Extra {
  std::size_t count = 0;                  ///< lights returned
  double errStrong = NAN, errWeak = NAN;  ///< matched errors (two-lights), degrees; NaN: unmatched
  bool overcastFlag = false, overcastTruth = false;
  double shRelError = NAN;  ///< scale-free relative L2 error of the ambient SH
  double shDirError = NAN;  ///< angle between the true and estimated ambient band-1 vectors, degrees
};

// Best one-to-one assignment of estimated to true lights minimising the summed angle — exhaustive over the at most
// 4!/(4−2)! assignments, the optimum the Hungarian method (Kuhn 1955) finds. Returns per truth the estimate index or
// −1.
std::vector<int> assign(const std::vector<DirectionalLight>& truth, const std::vector<DirectionalLight>& est) {
  const std::size_t nt = truth.size(), ne = est.size();
  std::vector<int> best(nt, -1), cur(nt, -1);
  double bestCost = std::numeric_limits<double>::infinity();
  std::vector<bool> used(ne, false);
  // Each truth takes an unused estimate or none (none costs 180°, so matches are preferred).
  std::function<void(std::size_t, double)> rec = [&](std::size_t t, double cost) {
    if (cost >= bestCost) return;
    if (t == nt) {
      bestCost = cost, best = cur;
      return;
    }
    for (std::size_t e = 0; e < ne; ++e) {
      if (used[e]) continue;
      used[e] = true;
      cur[t] = static_cast<int>(e);
      rec(t + 1, cost + radToDeg(angleBetween(truth[t].direction, est[e].direction)));
      used[e] = false;
    }
    cur[t] = -1;
    rec(t + 1, cost + 180.0);
  };
  rec(0, 0.0);
  return best;
}

Vec3 band1(const Sh9& L) { return Vec3(-L[3], -L[1], L[2]); }

void ambientErrors(const Sh9& truth, const Sh9& est, Extra& x) {
  double te = 0, ee = 0, tt = 0;
  for (std::size_t j = 0; j < 9; ++j) te += truth[j] * est[j], ee += est[j] * est[j], tt += truth[j] * truth[j];
  if (tt <= 0) return;
  const double a = ee > 0 ? std::max(0.0, te / ee) : 0.0;  // the best positive scale: the albedo/exposure is unknown
  double r = 0;
  for (std::size_t j = 0; j < 9; ++j) r += std::pow(a * est[j] - truth[j], 2);
  x.shRelError = std::sqrt(r / tt);
  const Vec3 bt = band1(truth), be = band1(est);
  if (bt.norm() > 1e-12 && be.norm() > 1e-12) x.shDirError = radToDeg(angleBetween(bt, be));
}

struct Run {
  std::string estimator;
  Scenario scenario{};
  ConfigResult result;
  std::vector<Extra> extra;
};

struct Quantiles {
  std::size_t n = 0;
  double median = NAN, p90 = NAN;
};
Quantiles quantiles(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double d) { return !std::isfinite(d); }), v.end());
  Quantiles q;
  q.n = v.size();
  if (v.empty()) return q;
  std::sort(v.begin(), v.end());
  auto at = [&](double p) {
    const double pos = p * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const auto hi = std::min(v.size() - 1, lo + 1);
    return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  q.median = at(0.5);
  q.p90 = at(0.9);
  return q;
}

struct TwoLightStats {
  std::size_t n = 0, countTwo = 0, found = 0;
  Quantiles strong, weak;
};
constexpr double kFoundWithin_deg = 25;
TwoLightStats twoLightStats(const Run& r) {
  TwoLightStats s;
  std::vector<double> strong, weak;
  for (const auto& x : r.extra) {
    ++s.n;
    s.countTwo += x.count == 2;
    s.found += x.count >= 2 && std::isfinite(x.errWeak) && x.errWeak < kFoundWithin_deg;
    strong.push_back(std::isfinite(x.errStrong) ? x.errStrong : 180.0);
    weak.push_back(x.errWeak);
  }
  s.strong = quantiles(strong);
  s.weak = quantiles(weak);
  return s;
}

struct FlagStats {
  std::size_t tp = 0, fp = 0, fn = 0, tn = 0;
  [[nodiscard]] double precision() const {
    return tp + fp ? static_cast<double>(tp) / static_cast<double>(tp + fp) : NAN;
  }
  [[nodiscard]] double recall() const { return tp + fn ? static_cast<double>(tp) / static_cast<double>(tp + fn) : NAN; }
};

bool writeText(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  return static_cast<bool>(f);
}

// Median error against ms per frame, one dot per estimator × scenario (log time axis).
bool writeErrorVsTime(const std::vector<Run>& runs, const std::filesystem::path& png) {
  struct P {
    double ms, err;
    std::string est, sc;
  };
  std::vector<P> pts;
  for (const auto& r : runs) {
    const Summary s = summarise(r.result.images);
    if (s.n > 0) pts.push_back({std::max(1e-3, s.msPerFrame), s.median, r.estimator, scenarioName(r.scenario)});
  }
  if (pts.empty()) return false;
  const int W = 1000, H = 640, L = 80, R = 30, T = 40, B = 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double xmin = 1e9, xmax = -1e9, ymax = 0;
  for (const auto& p : pts) xmin = std::min(xmin, p.ms), xmax = std::max(xmax, p.ms), ymax = std::max(ymax, p.err);
  xmin = std::log10(xmin) - 0.2;
  xmax = std::log10(xmax) + 0.2;
  ymax = std::max(5.0, ymax * 1.1);
  auto X = [&](double ms) { return L + static_cast<int>((std::log10(ms) - xmin) / (xmax - xmin) * (W - L - R)); };
  auto Y = [&](double e) { return H - B - static_cast<int>(e / ymax * (H - T - B)); };
  cv::rectangle(img, {L, T}, {W - R, H - B}, cv::Scalar(0, 0, 0), 1);
  for (double d = std::ceil(xmin); d <= xmax; d += 1) {
    cv::line(img, {X(std::pow(10.0, d)), T}, {X(std::pow(10.0, d)), H - B}, cv::Scalar(225, 225, 225), 1);
    cv::putText(img, fmt("%g ms", std::pow(10.0, d)), {X(std::pow(10.0, d)) - 20, H - B + 20}, cv::FONT_HERSHEY_SIMPLEX,
                0.45, {0, 0, 0});
  }
  for (double e = 0; e <= ymax; e += ymax > 60 ? 20 : 10) {
    cv::line(img, {L, Y(e)}, {W - R, Y(e)}, cv::Scalar(225, 225, 225), 1);
    cv::putText(img, fmt("%.0f", e), {L - 35, Y(e) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0});
  }
  cv::putText(img, "median primary-light error (deg) vs ms per frame (log) - synthetic faces, leave-subjects-out",
              {L, T - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0});
  const std::map<std::string, cv::Scalar> colour = {{"shading", {200, 80, 0}},
                                                    {"shading-l2", {200, 0, 200}},
                                                    {"shading-sh2", {0, 150, 0}},
                                                    {"thesis", {0, 0, 200}},
                                                    {"frontal", {120, 120, 120}}};
  for (const auto& p : pts) {
    const auto it = colour.find(p.est);
    const cv::Scalar c = it == colour.end() ? cv::Scalar(0, 0, 0) : it->second;
    cv::circle(img, {X(p.ms), Y(p.err)}, 5, c, cv::FILLED);
    cv::putText(img, p.sc, {X(p.ms) + 7, Y(p.err) - 4}, cv::FONT_HERSHEY_SIMPLEX, 0.35, c);
  }
  int ly = T + 20;
  for (const auto& [n, c] : colour) {
    cv::circle(img, {W - R - 130, ly - 4}, 5, c, cv::FILLED);
    cv::putText(img, n, {W - R - 120, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.5, c);
    ly += 20;
  }
  return cv::imwrite(png.string(), img);
}

std::string na(double v, const char* f = "%.2f") { return std::isfinite(v) ? fmt(f, v) : "–"; }

}  // namespace

CLI::App* addSynthCommand(CLI::App& app, SynthOptions& o) {
  auto* s = app.add_subcommand("synth",
                               "light estimators on rendered faces (sun anywhere, sky, overcast, two lights, rotated "
                               "heads), leave-subjects-out");
  s->add_option("--data", o.data, "Yale-B-style dataset folder (faces to render and to model)")->required();
  s->add_option("--report", o.report, "folder for report.md, synth.csv, per_frame.csv, error_vs_time.png");
  s->add_option("--json", o.json, "write the summary as JSON");
  s->add_option("--count", o.count, "frames per scenario")->check(CLI::PositiveNumber);
  s->add_option("--seed", o.seed, "random seed of the lighting, rotation and noise");
  s->add_option("--folds", o.folds, "leave-subjects-out folds (0: one per subject)");
  s->add_option("--set", o.knobs, "shading knob key=value (as facelight-eval yaleb --set); repeatable");
  return s;
}

// The observations of a turned head's camera view, from perfect landmarks: every (second) valid model pixel's crop
// point, with the model's depth, against where the subject's true surface at that crop point appears in the view.
// `turned`: the weak-perspective fit with the true rotation (what the dlib + PnP path computes from its 68 points);
// `flat`: the in-plane similarity fit, the true rotation kept for the normals.
struct ViewRegistration {
  FaceObservation turned, flat;
};
Result<ViewRegistration> registerView(const light::FaceModel& model, const synth::TrueFace& face, const Quat& R) {
  const synth::ViewTransform vt = synth::viewTransform(face, R);
  face::LandmarkTemplate points;
  std::vector<Vec2> image;
  for (int y = 0; y < model.height; y += 2)
    for (int x = 0; x < model.width; x += 2) {
      const std::size_t i = model.index(x, y);
      if (!model.valid[i] || !std::isfinite(model.depth[i])) continue;
      const double cx = light::fromScaledPixel(x, model.scale), cy = light::fromScaledPixel(y, model.scale);
      const int tx = std::clamp(static_cast<int>(std::lround(cx)), 0, face.width - 1);
      const int ty = std::clamp(static_cast<int>(std::lround(cy)), 0, face.height - 1);
      if (!face.valid[face.index(tx, ty)]) continue;
      points.points.emplace_back(cx, cy, model.depth[i] / model.scale);
      image.push_back(vt.apply(Vec3(cx, cy, face.depth[face.index(tx, ty)])).head<2>());
    }
  const std::vector<double> w(image.size(), 1.0);
  auto turned = face::fitWeakPerspective(points, image, R, w);
  if (!turned) return turned.error();
  auto flat = face::fitWeightedSimilarity(face::templateXY(points), image, w);
  if (!flat) return flat.error();
  ViewRegistration out;
  out.turned = light::alignedCropObservation();
  out.turned.R_cam_head = R;
  out.turned.poseFromLandmarks = true;
  out.turned.viewScale = turned->scale;
  out.turned.viewOffset = turned->offset;
  out.flat = light::alignedCropObservation();
  out.flat.R_cam_head = R;
  out.flat.scale = flat->scale;
  out.flat.roll = flat->roll;
  out.flat.offset = flat->offset;
  return out;
}

int runSynth(const SynthOptions& o) {
  auto ds = datasets::scanYaleDataset(o.data);
  if (!ds) {
    std::fprintf(stderr, "facelight-eval synth: %s\n", ds.error().message.c_str());
    return 1;
  }
  const std::size_t ns = ds->subjects.size();
  if (ns < 2) {
    std::fprintf(stderr, "facelight-eval synth: leave-subjects-out needs at least two subjects\n");
    return 1;
  }
  // The slow part, once: every subject's photometric stereo (the rendered faces and the folds' models both use it).
  const datasets::FaceModelBuildSettings build;
  std::vector<light::SubjectSurface> surfaces;
  std::vector<synth::TrueFace> faces;
  {
    datasets::ProgressBar bar("photometric stereo", ns);
    for (std::size_t s = 0; s < ns; ++s) {
      auto surf = datasets::subjectSurface(ds->subjects[s], build.stereo);
      if (!surf) {
        std::fprintf(stderr, "facelight-eval synth: %s\n", surf.error().message.c_str());
        return 1;
      }
      faces.push_back(synth::trueFaceFromSurface(*surf));
      surfaces.push_back(std::move(*surf));
      bar.update(s + 1);
    }
  }
  const std::size_t k = o.folds <= 0 ? ns : std::min<std::size_t>(static_cast<std::size_t>(o.folds), ns);
  auto foldOf = [&](std::size_t s) { return s % k; };
  std::map<std::size_t, std::unique_ptr<light::FaceModel>> models;
  auto modelFor = [&](std::size_t fold) -> const light::FaceModel& {
    auto& slot = models[fold];
    if (!slot) {
      std::vector<light::SubjectSurface> train;
      std::vector<std::string> names;
      for (std::size_t s = 0; s < ns; ++s)
        if (foldOf(s) != fold) train.push_back(surfaces[s]), names.push_back(ds->subjects[s].name);
      // No landmarks here: the model is averaged unregistered (the renders are of the same unregistered surfaces).
      auto built = datasets::meanFaceModel(train, names, ds->root.filename().string(), build);
      slot = std::make_unique<light::FaceModel>(std::move(*built));
    }
    return *slot;
  };
  // How much of each model's face the rendered subject did not measure (filled, dark albedo): the part of the face
  // where the image cannot agree with any model.
  double filledShare = 0;
  const auto ests = estimators(o.shading);
  std::map<std::pair<std::size_t, std::size_t>, std::unique_ptr<light::LightEstimator>> instances;
  std::vector<Run> runs;
  for (Scenario sc : kScenarios)
    for (const auto& e : ests)
      if (e.runsOn(sc)) {
        Run r;
        r.estimator = e.name;
        r.scenario = sc;
        r.result.config.name = e.name + "/" + scenarioName(sc);
        r.result.config.knobs = "default";
        runs.push_back(std::move(r));
      }
  const std::size_t count = static_cast<std::size_t>(o.count);
  const std::size_t nScen = std::size(kScenarios);
  std::printf("synth: %zu subjects, %zu leave-subjects-out folds, %zu frames per scenario, seed %llu\n", ns, k, count,
              static_cast<unsigned long long>(o.seed));
  datasets::ProgressBar bar("synth", count * nScen);
  std::size_t done = 0;
  std::string perFrame =
      "scenario,frame,subject,estimator,true_x,true_y,true_z,est_x,est_y,est_z,error_deg,failed,lights,overcast_flag,"
      "err_strong_deg,err_weak_deg,sh_rel_error,ms\n";
  // Subjects in the outer loop so each fold's model and estimators are built once.
  std::vector<std::vector<Frame>> framesOf(ns);
  for (Scenario sc : kScenarios)
    for (std::size_t i = 0; i < count; ++i) {
      Frame f = sampleFrame(sc, i, o.seed, ns);
      framesOf[f.subject].push_back(std::move(f));
    }
  std::size_t modelPixels = 0, filledPixels = 0;
  for (std::size_t s = 0; s < ns; ++s) {
    if (framesOf[s].empty()) continue;
    const light::FaceModel& model = modelFor(foldOf(s));
    const synth::TrueFace& face = faces[s];
    for (int y = 0; y < model.height; ++y)
      for (int x = 0; x < model.width; ++x) {
        if (!model.valid[model.index(x, y)]) continue;
        const int cx = std::clamp(static_cast<int>(light::fromScaledPixel(x, model.scale)), 0, face.width - 1);
        const int cy = std::clamp(static_cast<int>(light::fromScaledPixel(y, model.scale)), 0, face.height - 1);
        ++modelPixels;
        filledPixels += face.valid[face.index(cx, cy)] == 0;
      }
    for (const Frame& f : framesOf[s]) {
      const auto linear = synth::shadeLinear(face, f.lighting, f.R_cam_head, true);
      synth::RenderSettings rs;
      rs.R_cam_head = f.R_cam_head;
      rs.exposure = synth::exposureFor(face, linear, 0.99, f.level);
      rs.readNoise = 1.0;
      rs.shotGain = 0.04;  // σ ≈ 2.8 levels at 200
      rs.seed = mix(o.seed ^ mix(static_cast<std::uint64_t>(f.scenario) * 7919ULL + f.index + 17));
      rs.frontalise = f.scenario != Scenario::HeadTurnView;
      const auto img = synth::renderFromLinear(face, linear, rs);
      const ImageView frame{img.data(), face.width, face.height, static_cast<std::size_t>(face.width),
                            PixelFormat::Gray8};
      FaceObservation obs = light::alignedCropObservation();
      obs.R_cam_head = f.R_cam_head;
      FaceObservation flatObs = obs;
      if (f.scenario == Scenario::HeadTurnView) {
        auto reg = registerView(model, face, f.R_cam_head);
        if (!reg) {
          std::fprintf(stderr, "facelight-eval synth: %s\n", reg.error().message.c_str());
          return 1;
        }
        obs = reg->turned;
        flatObs = reg->flat;
      }
      std::vector<DirectionalLight> truthLights = f.lighting.lights;
      std::sort(truthLights.begin(), truthLights.end(),
                [](const DirectionalLight& a, const DirectionalLight& b) { return a.intensity > b.intensity; });
      for (std::size_t e = 0; e < ests.size(); ++e) {
        if (!ests[e].runsOn(f.scenario)) continue;
        auto& inst = instances[{foldOf(s), e}];
        if (!inst) inst = ests[e].make(model);
        Run& run = *std::find_if(runs.begin(), runs.end(),
                                 [&](const Run& r) { return r.estimator == ests[e].name && r.scenario == f.scenario; });
        ImageResult r;
        r.subject = ds->subjects[s].name;
        r.file = std::string(scenarioName(f.scenario)) + "#" + std::to_string(f.index);
        r.truth = f.primary;
        r.trueOffAxis_deg = radToDeg(angleBetween(f.primary, kTowardsCamera));
        const double t0 = nowMs();
        const LightEstimate est = inst->estimate(frame, ests[e].flatRegistration ? flatObs : obs);
        r.ms = nowMs() - t0;
        for (const auto& t : est.timings) r.stageMs[t.stage] += t.ms;
        Extra x;
        x.overcastTruth = f.overcast;
        x.overcastFlag = est.valid && est.overcast;
        x.count = est.valid ? est.lights.size() : 0;
        if (!est.valid || est.lights.empty()) {
          r.failed = true;
          r.failure = est.valid ? "no light (overcast)" : est.failure;
        } else {
          r.estimate = est.lights.front().direction;
          r.error_deg = radToDeg(angleBetween(r.estimate, f.primary));
        }
        if (f.scenario == Scenario::TwoLights && est.valid) {
          const auto m = assign(truthLights, est.lights);
          auto err = [&](std::size_t t) {
            return t < m.size() && m[t] >= 0
                       ? radToDeg(angleBetween(truthLights[t].direction,
                                               est.lights[static_cast<std::size_t>(m[t])].direction))
                       : NAN;
          };
          x.errStrong = err(0);
          x.errWeak = err(1);
        }
        if (est.valid && hasSky(f.scenario)) ambientErrors(f.lighting.ambient, est.ambient.channel[0], x);
        perFrame += std::string(scenarioName(f.scenario)) + "," + std::to_string(f.index) + "," + r.subject + "," +
                    ests[e].name + "," + fmt("%.4f", r.truth.x()) + "," + fmt("%.4f", r.truth.y()) + "," +
                    fmt("%.4f", r.truth.z()) + "," + fmt("%.4f", r.estimate.x()) + "," + fmt("%.4f", r.estimate.y()) +
                    "," + fmt("%.4f", r.estimate.z()) + "," + fmt("%.3f", r.error_deg) + "," + (r.failed ? "1" : "0") +
                    "," + std::to_string(x.count) + "," + (x.overcastFlag ? "1" : "0") + "," + na(x.errStrong, "%.3f") +
                    "," + na(x.errWeak, "%.3f") + "," + na(x.shRelError, "%.4f") + "," + fmt("%.4f", r.ms) + "\n";
        run.result.images.push_back(std::move(r));
        run.extra.push_back(x);
      }
      bar.update(++done);
    }
  }
  bar.finish();
  filledShare = modelPixels ? static_cast<double>(filledPixels) / static_cast<double>(modelPixels) : 0.0;

  // ---- tables --------------------------------------------------------------------------------------------------
  std::string md =
      "### Primary-light angular error by scenario (degrees; a failure counts as 180°)\n\n"
      "| scenario | estimator | n | failures | median | mean | p90 | ms/frame |\n|---|---|---|---|---|---|---|---|\n";
  std::string csv = "scenario,estimator,n,failures,median_deg,mean_deg,p90_deg,ms_per_frame\n";
  for (const auto& r : runs) {
    const Summary s = summarise(r.result.images);
    md += std::string("| ") + scenarioName(r.scenario) + " | " + r.estimator + " | " + std::to_string(s.n) + " | " +
          std::to_string(s.failures) + " | " + fmt("%.2f", s.median) + " | " + fmt("%.2f", s.mean) + " | " +
          fmt("%.2f", s.p90) + " | " + fmt("%.3f", s.msPerFrame) + " |\n";
    csv += std::string(scenarioName(r.scenario)) + "," + r.estimator + "," + std::to_string(s.n) + "," +
           std::to_string(s.failures) + "," + fmt("%.4f", s.median) + "," + fmt("%.4f", s.mean) + "," +
           fmt("%.4f", s.p90) + "," + fmt("%.5f", s.msPerFrame) + "\n";
  }
  md +=
      "\n### Two lights (best one-to-one assignment of estimated to true lights)\n\n"
      "`found`: two or more lights returned and the weaker true light matched within " +
      fmt("%.0f", kFoundWithin_deg) +
      "°. `strong`: error of the light matched to the stronger true light (unmatched: 180°); `weak`: over the frames "
      "where the weaker one is matched. On `sun`, `count = 2` is a false second light.\n\n"
      "| scenario | estimator | n | count = 2 | found | strong median / p90 | weak median / p90 (n) |\n"
      "|---|---|---|---|---|---|---|\n";
  nlohmann::json j;
  j["estimators"] = nlohmann::json::array();
  std::map<std::string, FlagStats> flags;
  std::map<std::string, bool> ranOvercast;
  for (const auto& r : runs) {
    if (r.scenario == Scenario::HeadTurnView) continue;  // head-rotation's frames again: counted once
    for (const auto& x : r.extra) {
      auto& fs = flags[r.estimator];
      if (x.overcastTruth)
        (x.overcastFlag ? fs.tp : fs.fn)++;
      else
        (x.overcastFlag ? fs.fp : fs.tn)++;
    }
    if (r.scenario == Scenario::Overcast) ranOvercast[r.estimator] = true;
  }
  for (const auto& r : runs) {
    const Summary s = summarise(r.result.images);
    nlohmann::json e = {{"name", r.result.config.name},
                        {"estimator", r.estimator},
                        {"scenario", scenarioName(r.scenario)},
                        {"n", s.n},
                        {"failures", s.failures},
                        {"median_deg", s.median},
                        {"mean_deg", s.mean},
                        {"p90_deg", s.p90},
                        {"ms_per_frame", s.msPerFrame}};
    if (r.scenario == Scenario::TwoLights || (r.scenario == Scenario::Sun && r.estimator != "frontal")) {
      const TwoLightStats t = twoLightStats(r);
      const double n = static_cast<double>(std::max<std::size_t>(1, t.n));
      if (r.scenario == Scenario::TwoLights) {
        md += std::string("| ") + scenarioName(r.scenario) + " | " + r.estimator + " | " + std::to_string(t.n) + " | " +
              fmt("%.0f %%", 100 * t.countTwo / n) + " | " + fmt("%.0f %%", 100 * t.found / n) + " | " +
              na(t.strong.median) + " / " + na(t.strong.p90) + " | " + na(t.weak.median) + " / " + na(t.weak.p90) +
              " (" + std::to_string(t.weak.n) + ") |\n";
        e["count_accuracy"] = t.countTwo / n;
        e["second_found"] = t.found / n;
        e["strong_median_deg"] = t.strong.median;
        if (std::isfinite(t.weak.median)) e["weak_median_deg"] = t.weak.median;
      } else {
        md += std::string("| ") + scenarioName(r.scenario) + " | " + r.estimator + " | " + std::to_string(t.n) + " | " +
              fmt("%.0f %%", 100 * t.countTwo / n) + " | – | – | – |\n";
        e["false_second_rate"] = t.countTwo / n;
      }
    }
    if (hasSky(r.scenario)) {
      std::vector<double> rel, dir;
      for (const auto& x : r.extra) rel.push_back(x.shRelError), dir.push_back(x.shDirError);
      const auto qr = quantiles(rel);
      if (std::isfinite(qr.median)) e["sh_rel_error_median"] = qr.median;
    }
    if (ranOvercast[r.estimator]) {
      e["overcast_precision"] = std::isfinite(flags[r.estimator].precision()) ? flags[r.estimator].precision() : 0.0;
      e["overcast_recall"] = std::isfinite(flags[r.estimator].recall()) ? flags[r.estimator].recall() : 0.0;
    }
    j["estimators"].push_back(e);
  }
  md +=
      "\n### Overcast flag (positives: the `overcast` frames; negatives: every other scenario the estimator ran on, "
      "head-turn-view left out: it repeats head-rotation's frames)"
      "\n\n| estimator | TP | FP | FN | TN | precision | recall |\n|---|---|---|---|---|---|---|\n";
  for (const auto& [name, fs] : flags) {
    if (!ranOvercast[name]) continue;
    md += "| " + name + " | " + std::to_string(fs.tp) + " | " + std::to_string(fs.fp) + " | " + std::to_string(fs.fn) +
          " | " + std::to_string(fs.tn) + " | " + na(fs.precision()) + " | " + na(fs.recall()) + " |\n";
  }
  md +=
      "\n### Ambient SH error\n\n`rel`: ‖a·L̂ − L‖ / ‖L‖ over the 9 coefficients with the best scale a ≥ 0 (the "
      "face's absolute albedo and the exposure are unknown to the estimator); 1.0 means nothing of the ambient's "
      "shape is recovered. `band-1 dir`: angle between the true and estimated linear (band-1) terms, the ambient's "
      "brightest direction (`–` where the estimator fits no band 1).\n\n"
      "| scenario | estimator | n | rel median / p90 | band-1 dir median / p90 (deg) |\n|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    if (!hasSky(r.scenario)) continue;
    if (r.estimator == "frontal") continue;
    std::vector<double> rel, dir;
    for (const auto& x : r.extra) rel.push_back(x.shRelError), dir.push_back(x.shDirError);
    const auto qr = quantiles(rel), qd = quantiles(dir);
    md += std::string("| ") + scenarioName(r.scenario) + " | " + r.estimator + " | " + std::to_string(qr.n) + " | " +
          na(qr.median, "%.3f") + " / " + na(qr.p90, "%.3f") + " | " + na(qd.median, "%.1f") + " / " +
          na(qd.p90, "%.1f") + " |\n";
  }
  md += "\n### Median / p90 primary error by angle between the light and the camera axis\n\n| scenario | estimator |";
  for (const auto& [lo, hi] : kOffAxisBins)
    md += " " + fmt("%.0f", lo) + (hi > 180 ? "°+" : "–" + fmt("%.0f", hi) + "°") + " |";
  md += "\n|---|---|";
  for (std::size_t i = 0; i < kOffAxisBins.size(); ++i) md += "---|";
  md += "\n";
  for (const auto& r : runs) {
    if (r.estimator == "frontal") continue;
    md += std::string("| ") + scenarioName(r.scenario) + " | " + r.estimator + " |";
    for (const auto& [lo, hi] : kOffAxisBins) {
      const Summary s = summarise(r.result.images, lo, hi);
      md += " " + (s.n ? fmt("%.1f", s.median) + " / " + fmt("%.1f", s.p90) : std::string("–")) +
            " (n=" + std::to_string(s.n) + ") |";
    }
    md += "\n";
  }
  j["overcast_flag"] = nlohmann::json::object();
  for (const auto& [name, fs] : flags)
    if (ranOvercast[name]) j["overcast_flag"][name] = {{"tp", fs.tp}, {"fp", fs.fp}, {"fn", fs.fn}, {"tn", fs.tn}};
  j["count_per_scenario"] = count;
  j["seed"] = o.seed;
  j["filled_model_pixels"] = filledShare;
  std::printf("\n%s\n", md.c_str());
  std::printf("%.1f %% of the models' valid pixels fall where the rendered subject was not measured (filled, dark)\n",
              100 * filledShare);

  if (!o.json.empty() && !writeText(o.json, j.dump(2) + "\n")) {
    std::fprintf(stderr, "facelight-eval synth: cannot write %s\n", o.json.c_str());
    return 1;
  }
  if (!o.report.empty()) {
    const std::filesystem::path dir(o.report);
    std::filesystem::create_directories(dir);
    std::string head = "# Light estimation on synthetic faces (`facelight-eval synth`)\n\n";
    head +=
        "Data: " + o.data + " (" + std::to_string(ns) + " subjects), " + std::to_string(count) +
        " frames per scenario, seed " + std::to_string(o.seed) + ", " + std::to_string(k) +
        " leave-subjects-out folds: each frame renders one subject's own photometric-stereo surface (normals, "
        "albedo, depth integrated from its normals) and every estimator sees it with the mean face built without "
        "that subject's fold. " +
        fmt("%.1f", 100 * filledShare) +
        " % of the models' face pixels fall where the rendered subject was not measured (filled with neighbouring "
        "normals and a dark albedo).\n\n"
        "Image: I = ρ·(Σ s_k max(n·l_k, 0) V_k + Σ A_l L_j Y_j(n)) (facelight/synth/face_render.hpp), V by "
        "ray-marching the "
        "subject's depth, then exposure (the face's 99th percentile at 190–265 levels: some frames saturate), "
        "noise σ² = 1 + 0.04·I (8-bit levels), linear output (γ = 1, as Yale B), rounding, clipping. Directions are "
        "continuous (never the 64 Yale flashes).\n\n"
        "Scenarios: `sun` uniform over the cap within 100° of the camera axis; `sun-sky` + a clear-sky-like SH sky "
        "(mean ambient irradiance 0.1–0.5 of the sun's), its up 0–30° from image up; `overcast` a CIE overcast "
        "sky, every second frame with a sun at 2–10 % of its mean irradiance — the primary error is measured "
        "against the light vector (Gershun: ∫L(ω)ω dω, sun included); `two-lights` sun + a second light 40–140° "
        "away at 0.3–1.0 of it, both within 100° of the axis — primary error against the stronger; "
        "`head-rotation` `sun-sky` with yaw, pitch ±30°, roll ±20°; `head-turn-view` the same frames, but the "
        "estimators get the camera's view itself and register it from the pose (below).\n\n"
        "Estimators: `shading` (defaults), `shading-l2` (maxLights = 2), `shading-sh2` (ambientOrder = 2), "
        "`shading-lambert` (terminatorOffset = 0, lateralRelief = 1: the renderer's own Lambertian profile of the "
        "model; the defaults τ = 0.1 and k = 0.95 are "
        "what real faces measure, see shading_estimator.hpp), `shading-flat` (head-turn-view only: the view registered "
        "by the in-plane similarity, the pose rotating only "
        "the normals — the live path before the 3-D registration), `thesis` (defaults: up to 3 FCM lights), "
        "`frontal` (the fixed guess).\n\n"
        "**What the head-rotation test covers and what not.** The face is rotated about its centroid and projected "
        "orthographically (z-buffered rasterisation of its depth map), the camera view gets the sensor noise, then "
        "the crop the estimators read is resampled from the view at every crop pixel's rotated position — a "
        "perfect 3-D frontalisation with the subject's true depth — and the true R_cam_head is passed in the "
        "FaceObservation. It tests the estimators' use of the pose (normals rotated into the camera frame for the "
        "camera-frame sky, lights returned in the camera frame), cast shadows and self-occlusion (what the nose "
        "hides shows the nose) and the resampling. It does not test detection, landmark or pose error, perspective, "
        "hair/ears/background entering a real crop, or any warp the pipeline itself would have to do: in the "
        "shading and cast-shadow terms a rotation is exactly equivalent to rotating the light, so only the ambient, "
        "the occlusion and the resampling differ from `sun-sky`.\n\n"
        "**head-turn-view** closes part of that gap: the estimator reads the camera's view (background 0) through "
        "FaceObservation's weak-perspective mapping, image = s·(R·(x, y, z))_xy + t with z the *model's* depth "
        "(face.hpp), s and t fitted to where the true surface's points appear (perfect landmarks, every second model "
        "pixel; the dlib path fits the same to its 68 points), and leaves out the model pixels the turned head hides "
        "from the camera. The mean face's depth is not the subject's, so registration error is real here; landmark "
        "noise and pose error are still not.\n\n";
    const bool ok = writeText(dir / "report.md", head + md) && writeText(dir / "synth.csv", csv) &&
                    writeText(dir / "per_frame.csv", perFrame) && writeErrorVsTime(runs, dir / "error_vs_time.png");
    if (!ok) {
      std::fprintf(stderr, "facelight-eval synth: cannot write the report in %s\n", o.report.c_str());
      return 1;
    }
    std::printf("report: %s/{report.md,synth.csv,per_frame.csv,error_vs_time.png}\n", o.report.c_str());
  }
  return 0;
}

}  // namespace facelight::eval
