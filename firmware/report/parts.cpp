#include "parts.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

extern char** environ;

namespace facelight::report {
namespace fs = std::filesystem;
namespace {

bool smoke(const Context& c) { return c.size == Size::Smoke; }
std::string pick(const Context& c, const char* smokeValue, const char* reportValue) {
  return smoke(c) ? smokeValue : reportValue;
}
std::string yaleb(const Context& c) { return (c.shared / "data/yaleb-dev").string(); }

// ---- reading a part's CSV by its column names --------------------------------------------------------------------

// The rows of one CSV, fields looked up by column name; a missing column is the error "no longer parses".
class Table {
 public:
  static Result<Table> read(const fs::path& file) {
    auto csv = readCsv(file);
    if (!csv) return csv.error();
    Table t;
    t.file_ = file.filename().string();
    t.csv_ = std::move(*csv);
    return t;
  }
  [[nodiscard]] std::size_t size() const { return csv_.rows.size(); }
  [[nodiscard]] Result<std::string> text(std::size_t row, std::string_view column) const {
    auto c = csv_.column(column);
    if (!c) return makeError(file_ + ": " + c.error().message);
    return csv_.rows[row][*c];
  }
  [[nodiscard]] Result<double> number(std::size_t row, std::string_view column) const {
    auto t = text(row, column);
    if (!t) return t.error();
    return parseNumber(*t, file_ + " row " + std::to_string(row + 2) + " column " + std::string(column));
  }
  /// Every named column present (checked up front, so a renamed column is reported even on an empty table).
  [[nodiscard]] Status require(std::initializer_list<std::string_view> columns) const {
    for (auto c : columns)
      if (auto i = csv_.column(c); !i) return makeError(file_ + ": " + i.error().message);
    return {};
  }

 private:
  std::string file_;
  Csv csv_;
};

#define FL_TRY(var, expr)               \
  auto var##_r = (expr);                \
  if (!var##_r) return var##_r.error(); \
  auto var = std::move(*var##_r)

#define FL_CHECK(status) \
  if (Status s_ = (status); !s_) return s_.error()

// The format the project's newer sweeps write (facelight-stageeval, facelight-bake report's bands x samples,
// facelight-renderdemo --sweep): leading columns setting,is_default,error,error_unit,cpu_ms.
Result<StageTable> commonFormat(const fs::path& file, StageTable t) {
  FL_TRY(csv, Table::read(file));
  FL_CHECK(csv.require({"setting", "is_default", "error", "error_unit", "cpu_ms"}));
  for (std::size_t r = 0; r < csv.size(); ++r) {
    FL_TRY(setting, csv.text(r, "setting"));
    FL_TRY(isDefault, csv.number(r, "is_default"));
    FL_TRY(error, csv.number(r, "error"));
    FL_TRY(ms, csv.number(r, "cpu_ms"));
    FL_TRY(unit, csv.text(r, "error_unit"));
    if (t.errorLabel.empty()) t.errorLabel = unit;
    t.points.push_back({setting, error, ms, isDefault != 0});
  }
  return t;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  const auto b = s.find_last_not_of(" \t");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

// A Yale B subset in `dir` for the smoke size: `subjects` subject folders (symlinks) and every k-th MANIFEST row.
Status yalebSubset(const Context& c, const fs::path& dir, int subjects, int every) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::ifstream in(fs::path(yaleb(c)) / "MANIFEST.csv");
  if (!in) return makeError(yaleb(c) + "/MANIFEST.csv cannot be read");
  std::ofstream out(dir / "MANIFEST.csv");
  std::string line;
  std::getline(in, line);
  out << line << '\n';
  std::map<std::string, int> seen;
  while (std::getline(in, line)) {
    const std::string subject = line.substr(0, line.find(','));
    if (seen.count(subject) == 0 && static_cast<int>(seen.size()) == subjects) continue;
    if (seen[subject]++ % every == 0) out << line << '\n';
  }
  for (const auto& [s, n] : seen) {
    (void)n;
    fs::remove(dir / s, ec);
    fs::create_directory_symlink(fs::path(yaleb(c)) / s, dir / s, ec);
    if (ec) return makeError((dir / s).string() + ": " + ec.message());
  }
  return {};
}

StageTable stage(std::string id, std::string title, std::string knobs, std::string errorLabel, std::string timeLabel,
                 std::string note = "") {
  StageTable t;
  t.id = std::move(id), t.title = std::move(title), t.knobs = std::move(knobs);
  t.errorLabel = std::move(errorLabel), t.timeLabel = std::move(timeLabel), t.note = std::move(note);
  return t;
}

// ---- the parts -------------------------------------------------------------------------------------------------

// The daemon's detector: dlib HOG, gamma 0.5 + CLAHE 2, SVM threshold -1 (firmware/daemon front_path.hpp).
const char* kDaemonDetector = "dlib/gamma0.5+clahe2+thr-1";

Part faceDetection() {
  Part p;
  p.id = "face-detection";
  p.title = "Face detection and landmarks";
  p.needs = "data/yaleb-dev";
  p.size = "Yale B dev crops (every 4th image of 18 subjects, 64 flashes each) centred in 640x480 grey";
  p.commands = [](const Context& c, const fs::path& dir) {
    std::vector<std::string> a = {c.program("facelight-faceeval").string(),
                                  "yaleb",
                                  "--data",
                                  yaleb(c),
                                  "--every",
                                  pick(c, "16", "4"),
                                  "--report",
                                  dir.string(),
                                  "--combo"};
    for (const char* combo : {"haar/none", "haar/gamma0.5+clahe2", "dlib/none", "dlib/x0.5", "dlib/clahe2+x0.5",
                              "dlib/gamma0.5", "dlib/clahe2", "dlib/gamma0.5+clahe2", "dlib/gamma0.5+clahe2+thr-0.5",
                              kDaemonDetector, "dlib/clahe2+thr-0.5", "dlib/gamma0.5+clahe2+refine"})
      a.emplace_back(combo);
    return std::vector<Command>{{a, {}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "face_detection.csv"));
    FL_CHECK(csv.require({"combination", "rate %", "CPU ms/frame median", "landmark spread px"}));
    StageTable det = stage("face_detection", "Face detection: detector x pre-processing",
                           "detector (dlib HOG, OpenCV Haar), gamma, CLAHE, SVM threshold, half-size input",
                           "missed faces, %", "CPU ms per frame (detection + landmarks)",
                           "Misses, false faces and unreadable files all count as missed.");
    StageTable lm = stage("landmarks", "Landmarks: consistency of the 68 points",
                          "the detector and pre-processing the landmarks start from", "landmark spread, crop px",
                          "CPU ms per frame (detection + landmarks)",
                          "Spread: per subject, RMS distance of each inner landmark from its mean over the subject's "
                          "images (the head does not move in Yale B; there is no hand-marked truth), median over "
                          "subjects. The point error against truth under motion is the front path's table.");
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(name, csv.text(r, "combination"));
      if (name.rfind("chain", 0) == 0) continue;  // chains re-run the listed combinations
      FL_TRY(rate, csv.number(r, "rate %"));
      FL_TRY(ms, csv.number(r, "CPU ms/frame median"));
      const bool isDefault = name == kDaemonDetector;
      det.points.push_back({name, 100.0 - rate, ms, isDefault});
      FL_TRY(spread, csv.text(r, "landmark spread px"));
      if (name.rfind("dlib", 0) == 0 && trimmed(spread) != "-") {
        FL_TRY(v, parseNumber(spread, "face_detection.csv landmark spread"));
        lm.points.push_back({name, v, ms, isDefault});
      }
    }
    return PartOutput{{det, lm}, {}, {}};
  };
  return p;
}

Part frontTracking() {
  Part p;
  p.id = "front-path";
  p.title = "The front path: detect every N, track between";
  p.needs = "data/yaleb-dev";
  p.size = "Yale B dev crops (every 16th image) moved through a 640x480 frame along a head-motion path";
  p.commands = [](const Context& c, const fs::path& dir) {
    std::vector<std::string> a = {c.program("facelight-faceeval").string(),
                                  "track",
                                  "--data",
                                  yaleb(c),
                                  "--every",
                                  pick(c, "64", "16"),
                                  "--report",
                                  dir.string(),
                                  "--detect-every"};
    for (const char* n : {"1", "3", "10", "30"})
      if (!smoke(c) || std::string(n) == "1" || std::string(n) == "10") a.emplace_back(n);
    return std::vector<Command>{{a, {}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "face_tracking.csv"));
    FL_CHECK(csv.require({"front path", "light err median ° (head pose)", "landmark err median px",
                          "CPU ms/frame: face", "+ light estimate"}));
    StageTable light = stage("front_path", "Front path: light error against detection cadence",
                             "full detection every N frames; between them the landmarks re-fitted (refit) or "
                             "followed by optical flow (flow)",
                             "light error median, deg", "CPU ms per frame (face + light estimate)");
    StageTable lm = stage("landmarks_tracked", "Landmarks under motion: point error against cadence",
                          "as the front path", "landmark error median, px", "CPU ms per frame (face)",
                          "Against the landmarks found on the unmoved crop, carried along the known motion.");
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(name, csv.text(r, "front path"));
      FL_TRY(err, csv.number(r, "light err median ° (head pose)"));
      FL_TRY(lerr, csv.number(r, "landmark err median px"));
      FL_TRY(faceMs, csv.number(r, "CPU ms/frame: face"));
      FL_TRY(allMs, csv.number(r, "+ light estimate"));
      const bool isDefault = name == "refit N=10";  // face::TrackerOptions' defaults, facelightd --detect-every 10
      light.points.push_back({name, err, allMs, isDefault});
      lm.points.push_back({name, lerr, faceMs, isDefault});
    }
    return PartOutput{{light, lm}, {}, {}};
  };
  return p;
}

Part lightEstimator() {
  Part p;
  p.id = "light";
  p.title = "The light estimator: the knob sweep";
  p.needs = "data/yaleb-dev";
  p.size = "Yale B dev (18 subjects x 63 flashes, aligned crops), one leave-subjects-out fold per subject";
  p.commands = [](const Context& c, const fs::path& dir) {
    std::string data = yaleb(c);
    if (smoke(c)) data = (dir / "data").string();
    return std::vector<Command>{
        {{c.program("facelight-eval").string(), "yaleb", "--data", data, "--report", dir.string(), "--threads", "2"},
         {}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "sweep.csv"));
    FL_CHECK(csv.require({"estimator", "knobs", "median_deg", "p90_deg", "ms_per_frame"}));
    StageTable t =
        stage("light_estimator", "Light estimator: shading fit and the thesis' estimator, one knob at a time",
              "shading fit: image scale, pixel stride, ambient SH order, coarse directions, cast shadows, "
              "IRLS, terminator offset, search, shape modes; thesis: bilateral filter, FCM iterations, "
              "stride, scale; frontal: the guess 'light from the camera'",
              "median angular error, deg", "CPU ms per frame",
              "Each subject read by a face model that never saw it (leave-subjects-out).");
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(est, csv.text(r, "estimator"));
      FL_TRY(knobs, csv.text(r, "knobs"));
      FL_TRY(med, csv.number(r, "median_deg"));
      FL_TRY(ms, csv.number(r, "ms_per_frame"));
      t.points.push_back(
          {knobs == "default" ? est : est + " " + knobs, med, ms, est == "shading" && knobs == "default"});
    }
    return PartOutput{{t}, {}, {}};
  };
  return p;
}

Part ahrs() {
  Part p;
  p.id = "ahrs";
  p.title = "AHRS: sample rate and gain";
  p.size = "the synthetic field walk (slow pan, fast turns, walk, a magnet, pitch 90, still), 120 s per setting";
  p.commands = [](const Context& c, const fs::path& dir) {
    std::vector<std::string> a = {c.program("facelight-imueval").string(), "--out", dir.string()};
    if (smoke(c)) a.insert(a.end(), {"--rates", "100,200", "--gains", "0.5,1.5"});
    return std::vector<Command>{{a, {}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "imueval_summary.csv"));
    FL_CHECK(csv.require(
        {"variant", "rate_Hz", "gain", "ns_per_update", "us_cpu_per_s", "heading_rms_deg", "tilt_rms_deg"}));
    StageTable heading = stage("ahrs_heading", "AHRS: heading error against CPU per second of motion",
                               "variant (full; no-reject: without the accelerometer/magnetometer disturbance "
                               "rejection; imu-only: no magnetometer), sample rate, gain",
                               "heading RMS, deg", "CPU ms per second of samples",
                               "The unit samples at 225 Hz (board/devkit.toml); the default row is the nearest swept "
                               "rate, 200 Hz, at the shipped gain 0.5.");
    StageTable tilt = heading;
    tilt.id = "ahrs_tilt";
    tilt.title = "AHRS: tilt error against CPU per second of motion";
    tilt.errorLabel = "tilt RMS, deg";
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(variant, csv.text(r, "variant"));
      FL_TRY(rate, csv.number(r, "rate_Hz"));
      FL_TRY(gain, csv.number(r, "gain"));
      FL_TRY(usPerS, csv.number(r, "us_cpu_per_s"));
      FL_TRY(h, csv.number(r, "heading_rms_deg"));
      FL_TRY(tl, csv.number(r, "tilt_rms_deg"));
      char name[96];
      std::snprintf(name, sizeof name, "%s %g Hz k=%g", variant.c_str(), rate, gain);
      const bool isDefault = variant == "full" && rate == 200 && gain == 0.5;
      heading.points.push_back({name, h, usPerS / 1000.0, isDefault});
      tilt.points.push_back({name, tl, usPerS / 1000.0, isDefault});
    }
    return PartOutput{{heading, tilt}, {}, {}};
  };
  return p;
}

Part sun() {
  Part p;
  p.id = "sun";
  p.title = "The sun: NREL SPA against the fast series";
  p.size = "a year at 10-minute steps at 8 latitudes (sun above the horizon)";
  p.commands = [](const Context& c, const fs::path& dir) {
    return std::vector<Command>{
        {{c.program("facelight-sun").string(), "accuracy", "--step-min", pick(c, "1440", "10"), "--out", dir.string()},
         {}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "accuracy.csv"));
    FL_CHECK(csv.require({"latitude_deg", "max_deg", "spa_ns", "fast_ns"}));
    if (csv.size() == 0) return makeError("accuracy.csv: no latitude rows");
    double maxErr = 0, spaNs = 0, fastNs = 0;
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(e, csv.number(r, "max_deg"));
      FL_TRY(s, csv.number(r, "spa_ns"));
      FL_TRY(f, csv.number(r, "fast_ns"));
      maxErr = std::max(maxErr, e), spaNs = std::max(spaNs, s), fastNs = std::max(fastNs, f);
    }
    StageTable t = stage("sun", "Sun position: SPA against the fast series", "algorithm",
                         "largest angular error over the year, deg", "CPU ms per position",
                         "SPA is the reference here (its stated uncertainty is ±0.0003°; NREL's test vector is "
                         "matched in tests/geo); the daemon uses the fast series (front_path.cpp).");
    t.points.push_back({"NREL SPA", 0.0, spaNs * 1e-6, false});
    t.points.push_back({"fast (Meeus low accuracy)", maxErr, fastNs * 1e-6, true});
    return PartOutput{{t}, {}, {}};
  };
  return p;
}

Part tags() {
  Part p;
  p.id = "tags";
  p.title = "Tag detection: decimation, edge refinement, image size";
  p.size = "synthetic tag36h11 views with known pose, 40 per image size (0.5-4 m, 0-70°, noise, blur)";
  p.commands = [](const Context& c, const fs::path& dir) {
    return std::vector<Command>{{{c.program("facelight-tageval").string(), "--out", dir.string(), "--frames",
                                  pick(c, "4", "40"), "--threads", "1"},
                                 {}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "tageval.csv"));
    FL_CHECK(csv.require(
        {"width", "height", "decimate", "refine_edges", "detection_rate", "median_rot_err_deg", "cpu_ms_per_frame"}));
    StageTable miss = stage("tag_misses", "Tag detection: missed tags",
                            "image size, quad decimation, edge refinement (one detector thread)", "missed tags, %",
                            "CPU ms per frame",
                            "Default: the simulated back camera's 640x360 is nearest the 640x480 rows; decimate 2 "
                            "with edge refinement (tracking::TagDetectorOptions).");
    StageTable pose = miss;
    pose.id = "tag_pose";
    pose.title = "Tag pose: rotation error of the tags found";
    pose.errorLabel = "median rotation error, deg";
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(w, csv.number(r, "width"));
      FL_TRY(h, csv.number(r, "height"));
      FL_TRY(dec, csv.number(r, "decimate"));
      FL_TRY(refine, csv.number(r, "refine_edges"));
      FL_TRY(rate, csv.number(r, "detection_rate"));
      FL_TRY(rot, csv.number(r, "median_rot_err_deg"));
      FL_TRY(ms, csv.number(r, "cpu_ms_per_frame"));
      char name[64];
      std::snprintf(name, sizeof name, "%gx%g d=%g%s", w, h, dec, refine != 0 ? " refine" : "");
      const bool isDefault = w == 640 && h == 480 && dec == 2 && refine != 0;
      miss.points.push_back({name, 100.0 * (1.0 - rate), ms, isDefault});
      if (std::isfinite(rot)) pose.points.push_back({name, rot, ms, isDefault});
    }
    return PartOutput{{miss, pose}, {}, {}};
  };
  return p;
}

Part shProjection() {
  Part p;
  p.id = "sh";
  p.title = "SH projection and the sky plans";
  p.needs = "data/probes";
  p.size = "the HDR probes in ../shared/data/probes, bands 1-8, 1024 Fibonacci normals";
  p.commands = [](const Context& c, const fs::path& dir) {
    return std::vector<Command>{
        {{c.program("facelight-shreport").string(), "--probes", (c.shared / "data/probes").string(), "-o", dir.string(),
          "--max-band", pick(c, "3", "8"), "--normals", pick(c, "64", "1024")},
         {}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "sh_error.csv"));
    FL_CHECK(csv.require({"env", "band", "windowed", "irradiance_rms_rel", "project_ms"}));
    // Mean over the probes of each (band, windowed).
    std::map<std::pair<int, int>, std::array<double, 3>> acc;  // error sum, ms sum, n
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(band, csv.number(r, "band"));
      FL_TRY(win, csv.number(r, "windowed"));
      FL_TRY(err, csv.number(r, "irradiance_rms_rel"));
      FL_TRY(ms, csv.number(r, "project_ms"));
      auto& a = acc[{static_cast<int>(band), static_cast<int>(win)}];
      a[0] += err, a[1] += ms, a[2] += 1;
    }
    StageTable sh = stage("sh_projection", "SH projection of a light probe: irradiance error against band",
                          "highest band L, sinc^4 windowing", "irradiance RMS error, % of the mean",
                          "CPU ms per projection (lat-long probe)",
                          "Mean over the probes. The default: band 2 (9 coefficients), unwindowed, what the sky "
                          "plans give a clear sky's SH part.");
    for (const auto& [key, a] : acc) {
      const std::string name = "L=" + std::to_string(key.first) + (key.second != 0 ? " windowed" : "");
      sh.points.push_back({name, 100.0 * a[0] / a[2], a[1] / a[2], key.first == 2 && key.second == 0});
    }
    FL_TRY(plans, Table::read(dir / "sky_plans.csv"));
    FL_CHECK(plans.require({"sky", "plan", "irradiance_rms_rel", "eval_ns_per_normal"}));
    std::vector<StageTable> out{sh};
    std::map<std::string, std::size_t> bySky;
    for (std::size_t r = 0; r < plans.size(); ++r) {
      FL_TRY(skyName, plans.text(r, "sky"));
      FL_TRY(plan, plans.text(r, "plan"));
      FL_TRY(err, plans.number(r, "irradiance_rms_rel"));
      FL_TRY(ns, plans.number(r, "eval_ns_per_normal"));
      if (bySky.count(skyName) == 0) {
        bySky[skyName] = out.size();
        StageTable t = stage("sky_plan_" + std::to_string(bySky.size()), "Sky plan: " + skyName,
                             "how the sky reaches the shader: directional sun or sun inside the SH, sky bands, "
                             "windowing",
                             "irradiance RMS error, % of the mean", "CPU ms per shaded normal",
                             "The default is the row the scene's plan chooses (sky::planSky).");
        out.push_back(t);
      }
      const bool planned = plan.rfind("planned:", 0) == 0;
      out[bySky[skyName]].points.push_back({plan, 100.0 * err, ns * 1e-6, planned});
    }
    return PartOutput{out, {}, {}};
  };
  return p;
}

Part transfer() {
  Part p;
  p.id = "transfer";
  p.title = "Transfer: baking (bands x samples) and rendering (bands)";
  p.size = "the arch model (facelight-bake report's defaults)";
  p.commands = [](const Context& c, const fs::path& dir) {
    std::vector<std::string> a = {c.program("facelight-bake").string(), "report", "--out-dir", dir.string()};
    if (smoke(c))
      a.insert(a.end(), {"--reference-samples", "1024", "--bake-samples", "256", "--frames", "2", "--sweep-bands",
                         "1,3", "--sweep-samples", "64,256"});
    return std::vector<Command>{{a, {{"LP_NUM_THREADS=0"}}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(bake, commonFormat(dir / "prt_bake_sweep.csv",
                              stage("transfer_bake", "Transfer baking: bands x samples per vertex",
                                    "highest SH band L, stratified directions per vertex",
                                    "relative RMS transfer error", "CPU ms per bake (whole model, one thread)",
                                    "Against a brute-force bake with many more samples.")));
    FL_TRY(csv, Table::read(dir / "prt_order_report.csv"));
    FL_CHECK(csv.require({"order", "coefficients", "rel_rms_error", "frame_ms"}));
    StageTable render =
        stage("transfer_render", "Transfer rendering: SH order", "SH order (bands + 1) the shader sums over",
              "relative RMS error of the shaded result", "ms per frame (llvmpipe)",
              "The shipped finds are baked at band 3 (order 4, 16 coefficients; assets/models).");
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(order, csv.number(r, "order"));
      FL_TRY(err, csv.number(r, "rel_rms_error"));
      FL_TRY(ms, csv.number(r, "frame_ms"));
      render.points.push_back({"order " + std::to_string(static_cast<int>(order)), err, ms, order == 4});
    }
    return PartOutput{{bake, render}, {}, {}};
  };
  return p;
}

Part stageEval(const char* id, const char* sub, const char* file, StageTable t, const char* size) {
  Part p;
  p.id = id;
  p.title = t.title;
  p.size = size;
  p.commands = [sub](const Context& c, const fs::path& dir) {
    return std::vector<Command>{
        {{c.program("facelight-stageeval").string(), sub, "--out", dir.string(), "--size", pick(c, "smoke", "report")},
         {}}};
  };
  p.read = [file, t](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(table, commonFormat(dir / file, t));
    return PartOutput{{table}, {}, {}};
  };
  return p;
}

/// A facelight-renderdemo sweep: `flag` DIR `sizeFlag` smoke|report writes `csv` in the common format.
Part renderdemoSweep(std::string id, std::string title, std::string size, std::string flag, std::string sizeFlag,
                     std::string csv, StageTable t) {
  Part p;
  p.id = std::move(id);
  p.title = std::move(title);
  p.size = std::move(size);
  p.commands = [flag, sizeFlag](const Context& c, const fs::path& dir) {
    return std::vector<Command>{
        {{c.program("facelight-renderdemo").string(), flag, dir.string(), sizeFlag, pick(c, "smoke", "report")},
         {{"LP_NUM_THREADS=0"}}}};
  };
  p.read = [csv, t](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(table, commonFormat(dir / csv, t));
    return PartOutput{{table}, {}, {}};
  };
  return p;
}

Part backRender() {
  return renderdemoSweep(
      "back-render", "The back path's render as a whole",
      "one scene (column_drum under a clear sun) at the renderer's settings, against the best", "--sweep",
      "--sweep-size", "back_render.csv",
      stage("back_render", "Back path render: the picture against the best setting",
            "the renderer's options the daemon sets (back_render.md)", "RMS picture difference, 8-bit sRGB levels",
            "CPU ms per frame (render thread, llvmpipe on it)"));
}

Part scanBudget() {
  return renderdemoSweep(
      "scan-budget", "A scanned find's budget",
      "the test vessel simplified to triangles x bands x texture, against its unsimplified source "
      "path-traced on the CPU",
      "--scan-sweep", "--scan-sweep-size", "scan_budget.csv",
      stage("scan_budget", "A scanned find: triangles, bands, texture",
            "facelight-bake's --triangles, --bands, --texture (scan_budget.md)",
            "RMS picture difference, 8-bit sRGB levels", "CPU ms per frame (render thread, llvmpipe on it)"));
}

// The whole unit on a simulated field session, per preset; and the scene policy on against off.
std::string session(const fs::path& dir) { return (dir / "session").string(); }
Command makeSession(const Context& c, const fs::path& dir, const std::string& scenario) {
  std::vector<std::string> a = {
      c.program("facelight-sim").string(), "session",   "--out",           session(dir), "--data", yaleb(c), "--cache",
      (dir / "sim-cache").string(),        "--seconds", pick(c, "2", "20")};
  if (!scenario.empty()) a.insert(a.end(), {"--scenario", scenario});
  return {a, {}};
}
std::vector<std::string> buildEnv(const Context& c) {
  return {"FACELIGHT_BUILD=" + c.program("facelightd").parent_path().parent_path().parent_path().string()};
}

Part presets() {
  Part p;
  p.id = "presets";
  p.title = "The whole unit: presets";
  p.needs = "data/yaleb-dev";
  p.size = "a 20-s simulated clear-sun field session (facelight-sim session --seconds 20), replayed once per preset";
  p.commands = [](const Context& c, const fs::path& dir) {
    return std::vector<Command>{makeSession(c, dir, ""),
                                {{"bash", (c.source / "firmware/eval/preset_study.sh").string(), session(dir)}, [&] {
                                   auto e = buildEnv(c);
                                   e.push_back("OUT=" + (dir / "presets").string());
                                   return e;
                                 }()}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "presets/presets.csv"));
    FL_CHECK(csv.require({"setting", "is_default", "world_sun_median_deg", "world_sun_p90_deg", "cpu_ms_per_frame"}));
    StageTable t = stage("presets", "The whole unit: world sun error against CPU per frame, per preset",
                         "the board file's [quality] preset (board/README.md): eco, default, best",
                         "world sun direction error median, deg", "facelightd CPU ms per frame (all threads)");
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(name, csv.text(r, "setting"));
      FL_TRY(d, csv.number(r, "is_default"));
      FL_TRY(e, csv.number(r, "world_sun_median_deg"));
      FL_TRY(ms, csv.number(r, "cpu_ms_per_frame"));
      t.points.push_back({name, e, ms, d != 0});
    }
    return PartOutput{{t}, {}, {}};
  };
  return p;
}

Part scenePolicy() {
  Part p;
  p.id = "scene-policy";
  p.title = "What a scene leaves out: the scene policy on against off";
  p.needs = "data/yaleb-dev";
  p.size = "20-s simulated sessions, clear sun and passing cloud (docs/scene-policy.md has all six scenarios)";
  p.commands = [](const Context& c, const fs::path& dir) {
    std::vector<Command> cmds;
    std::vector<std::string> pairs;
    for (const std::string sc : {"clear", "passing-cloud"}) {
      const fs::path d = dir / sc;
      cmds.push_back(makeSession(c, d, sc == "clear" ? "" : sc));
      pairs.push_back(sc + "=" + session(d));
    }
    std::vector<std::string> a = {"bash", (c.source / "firmware/eval/scene_policy_study.sh").string()};
    a.insert(a.end(), pairs.begin(), pairs.end());
    auto e = buildEnv(c);
    e.push_back("OUT=" + (dir / "study").string());
    cmds.push_back({a, e});
    return cmds;
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "study/rows.csv"));
    FL_CHECK(csv.require({"scenario", "kind", "front_cpu_ms_on", "front_cpu_ms_off", "back_cpu_ms_on",
                          "back_cpu_ms_off", "world_err_median_on", "world_err_median_off", "left_out"}));
    PartOutput out;
    out.markdown =
        "| scenario | kind of scene | front CPU ms on / off | back CPU ms on / off | world error median on / off, "
        "deg | left out |\n|---|---|---|---|---|---|\n";
    std::string summary;
    for (std::size_t r = 0; r < csv.size(); ++r) {
      std::string row = "|";
      for (const char* col : {"scenario", "kind"}) {
        FL_TRY(v, csv.text(r, col));
        row += " " + v + " |";
      }
      // Empty where the kind of scene has no such frames (no front frames without a marker, no error without a
      // face): shown as a dash.
      auto cell = [](const std::string& v) { return v.empty() ? std::string("–") : v; };
      for (auto [on, off] :
           {std::pair{"front_cpu_ms_on", "front_cpu_ms_off"}, std::pair{"back_cpu_ms_on", "back_cpu_ms_off"},
            std::pair{"world_err_median_on", "world_err_median_off"}}) {
        FL_TRY(a, csv.text(r, on));
        FL_TRY(b, csv.text(r, off));
        row += " " + cell(a) + " / " + cell(b) + " |";
      }
      FL_TRY(left, csv.text(r, "left_out"));
      out.markdown += row + " " + left + " |\n";
      FL_TRY(kind, csv.text(r, "kind"));
      if (kind == "whole session") {
        FL_TRY(sc, csv.text(r, "scenario"));
        FL_TRY(bOn, csv.text(r, "back_cpu_ms_on"));
        FL_TRY(bOff, csv.text(r, "back_cpu_ms_off"));
        FL_TRY(eOn, csv.text(r, "world_err_median_on"));
        FL_TRY(eOff, csv.text(r, "world_err_median_off"));
        const std::string line = (summary.empty() ? "" : "; ") + sc + ": back " + cell(bOff) + " -> " + cell(bOn) +
                                 " ms per frame, world error " + cell(eOff) + " -> " + cell(eOn) + " deg";
        summary += line;
      }
    }
    out.summary = "Scene policy on against off: " + summary + ".";
    return out;
  };
  return p;
}

Part stability() {
  Part p;
  p.id = "stability";
  p.title = "Stiff and extreme cases: the stability suite";
  p.size = "every case of tests/stability (docs/stability.md)";
  p.commands = [](const Context& c, const fs::path& dir) {
    const std::string suite = c.program("stability_test").string();
    const std::string rows = (dir / "rows").string();
    return std::vector<Command>{
        {{suite}, {"FACELIGHT_STABILITY_ROWS=" + rows}},
        {{suite, "--collect", rows, (dir / "table.md").string(), (dir / "table.csv").string()}, {}}};
  };
  p.read = [](const Context&, const fs::path& dir) -> Result<PartOutput> {
    FL_TRY(csv, Table::read(dir / "table.csv"));
    FL_CHECK(csv.require({"component", "case", "verdict"}));
    if (csv.size() == 0) return makeError("table.csv: no rows");
    std::map<std::string, int> verdicts;
    std::map<std::string, int> components;
    for (std::size_t r = 0; r < csv.size(); ++r) {
      FL_TRY(v, csv.text(r, "verdict"));
      FL_TRY(comp, csv.text(r, "component"));
      ++verdicts[v], ++components[comp];
    }
    PartOutput out;
    std::string counts;
    for (const auto& [v, n] : verdicts) counts += (counts.empty() ? "" : ", ") + std::to_string(n) + " " + v;
    out.summary = std::to_string(csv.size()) + " stiff and extreme cases over " + std::to_string(components.size()) +
                  " components: " + counts + ".";
    out.markdown = out.summary + "\n\n" + slurp(dir / "table.md");
    return out;
  };
  return p;
}

}  // namespace

const std::vector<Part>& parts() {
  static const std::vector<Part> all = [] {
    std::vector<Part> v;
    v.push_back(faceDetection());
    v.push_back(frontTracking());
    v.push_back(lightEstimator());
    v.push_back(ahrs());
    v.push_back(sun());
    v.push_back(tags());
    v.push_back(stageEval(
        "pose-filter", "pose-filter", "pose_filter.csv",
        stage("pose_filter", "Marker pose filter", "the filter's process noise and gate (pose_filter.md); no filter",
              "rotation RMS against truth, deg", "CPU ms per update"),
        "a synthetic hand-held trajectory at 30 Hz with noise, dropouts and outliers"));
    v.push_back(shProjection());
    v.push_back(transfer());
    v.push_back(stageEval("tonemap", "tonemap", "tonemap.csv",
                          stage("tonemap", "Tone mapping (Reinhard global)",
                                "the statistics' pixel stride, white point, float or double sums (tonemap.md)",
                                "RMS display error against the double reference, 0-1", "CPU ms per frame"),
                          "the HDR probes resampled to 1280x720 and a 1e6:1 synthetic frame"));
    v.push_back(backRender());
    v.push_back(scanBudget());
    v.push_back(presets());
    v.push_back(scenePolicy());
    v.push_back(stability());
    return v;
  }();
  return all;
}

std::string describe(const Command& c, const Context& ctx) {
  auto shown = [&](const std::string& a) {
    const std::string src = ctx.source.string() + "/";
    if (a.rfind(src, 0) == 0) return a.substr(src.size());
    const std::string shared = ctx.shared.string() + "/";
    if (a.rfind(shared, 0) == 0) return "../shared/" + a.substr(shared.size());
    return a;
  };
  std::string s;
  for (const auto& e : c.env) {
    const auto eq = e.find('=');
    s += e.substr(0, eq + 1) + shown(e.substr(eq + 1)) + " ";
  }
  for (std::size_t i = 0; i < c.argv.size(); ++i)
    s += (i == 0 ? "" : " ") + (i == 0 ? fs::path(c.argv[0]).filename().string() : shown(c.argv[i]));
  return s;
}

Result<PartRun> runPart(const Part& part, const Context& ctx, const fs::path& dir) {
  PartRun run;
  if (!part.needs.empty() && !fs::exists(ctx.shared / part.needs)) {
    run.skipped = true;
    run.skipReason = (ctx.shared / part.needs).string() + " is absent";
    return run;
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  if (ec) return makeError(dir.string() + ": " + ec.message());
  if (part.id == "light" && ctx.size == Size::Smoke)
    if (Status s = yalebSubset(ctx, dir / "data", 3, 8); !s) return s.error();
  const fs::path log = dir / "log.txt";
  const auto commands = part.commands(ctx, dir);
  const auto t0 = std::chrono::steady_clock::now();
  std::string described;
  for (const auto& cmd : commands) {
    if (cmd.argv.front() != "bash" && !fs::exists(cmd.argv.front()))
      return makeError(part.id + ": " + cmd.argv.front() + " does not exist (was it built, or renamed?)");
    described += (described.empty() ? "" : " && ") + describe(cmd, ctx);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    std::vector<std::string> env;
    for (char** e = environ; *e != nullptr; ++e) env.emplace_back(*e);
    for (const auto& e : cmd.env) {
      const std::string key = e.substr(0, e.find('=') + 1);
      std::erase_if(env, [&](const std::string& x) { return x.rfind(key, 0) == 0; });
      env.push_back(e);
    }
    std::vector<char*> argv, envp;
    for (const auto& a : cmd.argv) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
    envp.push_back(nullptr);
    { std::ofstream(log, std::ios::app) << "$ " << describe(cmd, ctx) << "\n"; }
    pid_t pid = 0;
    const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return makeError(part.id + ": cannot start " + cmd.argv.front() + ": " + std::strerror(rc));
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::string text = slurp(log), tail;
      std::size_t pos = text.size();
      for (int lines = 0; lines < 12 && pos > 0; ++lines) pos = text.rfind('\n', pos - 1);
      tail = text.substr(pos == std::string::npos ? 0 : pos);
      return makeError(part.id + ": `" + describe(cmd, ctx) + "` " +
                       (WIFEXITED(status) ? "exited with " + std::to_string(WEXITSTATUS(status))
                                          : "was killed by signal " + std::to_string(WTERMSIG(status))) +
                       "; the end of " + log.string() + ":" + tail);
    }
  }
  run.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto out = part.read(ctx, dir);
  if (!out) return makeError(part.id + ": " + out.error().message);
  for (auto& t : out->stages) {
    if (t.command.empty()) t.command = described;
    if (Status s = validate(t); !s) return makeError(part.id + ": " + s.error().message);
  }
  run.output = std::move(*out);
  return run;
}

}  // namespace facelight::report
