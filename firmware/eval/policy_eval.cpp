#include "policy_eval.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

namespace facelight::eval {
namespace {

struct Row {
  std::string stream, motion, weather;
  bool faceInView = false, sunVisible = false, markerFound = false;
  double worldErr = NAN, cpu = NAN;
};
using Key = std::pair<std::string, std::uint32_t>;  // stream, sequence

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

double number(const std::string& s) {
  if (s.empty()) return NAN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end != nullptr && *end == '\0' ? v : NAN;
}

/// per_frame.csv (session_eval.cpp's columns, by name).
bool readRows(const std::filesystem::path& p, std::map<Key, Row>& rows, std::string& err) {
  std::ifstream in(p);
  if (!in) {
    err = p.string() + ": cannot read";
    return false;
  }
  std::string line;
  if (!std::getline(in, line)) {
    err = p.string() + ": empty";
    return false;
  }
  const auto head = splitCsv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  for (const char* c : {"stream", "sequence", "motion", "weather", "face_in_view", "sun_visible", "world_err_deg",
                        "cpu_ms", "marker_found"})
    if (!col.count(c)) {
      err = p.string() + ": no column " + c;
      return false;
    }
  std::size_t n = 1;
  while (std::getline(in, line)) {
    ++n;
    const auto f = splitCsv(line);
    if (f.size() != head.size()) {
      err = p.string() + ":" + std::to_string(n) + ": " + std::to_string(f.size()) + " fields, the header has " +
            std::to_string(head.size());
      return false;
    }
    Row r;
    r.stream = f[col["stream"]];
    r.motion = f[col["motion"]];
    r.weather = f[col["weather"]];
    r.faceInView = f[col["face_in_view"]] == "1";
    r.sunVisible = f[col["sun_visible"]] == "1";
    r.markerFound = f[col["marker_found"]] == "1";
    r.worldErr = number(f[col["world_err_deg"]]);
    r.cpu = number(f[col["cpu_ms"]]);
    const double seq = number(f[col["sequence"]]);
    if (!(seq >= 0)) {
      err = p.string() + ":" + std::to_string(n) + ": bad sequence";
      return false;
    }
    rows[{r.stream, static_cast<std::uint32_t>(seq)}] = r;
  }
  return true;
}

/// The log's left_out per (stream, sequence), and the presented back frames' sequences in order (the drawn PNGs').
bool readLog(const std::filesystem::path& p, std::map<Key, std::vector<std::string>>& leftOut,
             std::vector<std::uint32_t>& presented, std::map<std::uint32_t, double>& backCpu, std::string& err) {
  std::ifstream in(p);
  if (!in) {
    err = p.string() + ": cannot read";
    return false;
  }
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object()) {
      err = p.string() + ":" + std::to_string(n) + ": not a JSON object";
      return false;
    }
    const std::string kind = j.value("kind", "front");
    if (kind != "front" && kind != "back") continue;
    if (!j.contains("sequence") || !j["sequence"].is_number_unsigned()) continue;
    const auto seq = j["sequence"].get<std::uint32_t>();
    if (kind == "back" && j.value("presented", false)) presented.push_back(seq);
    if (kind == "back" && j.contains("cpu_ms") && j["cpu_ms"].is_number()) backCpu[seq] = j["cpu_ms"].get<double>();
    if (j.contains("left_out") && j["left_out"].is_array())
      for (const auto& s : j["left_out"])
        if (s.is_string()) leftOut[{kind, seq}].push_back(s.get<std::string>());
  }
  return true;
}

struct Run {
  std::map<Key, Row> rows;
  std::map<Key, std::vector<std::string>> leftOut;
  std::vector<std::uint32_t> presented;
  std::map<std::uint32_t, double> backCpu;  ///< the log's cpu_ms per back sequence
  std::filesystem::path drawn;
};

bool readRun(const std::filesystem::path& dir, Run& r, std::string& err) {
  r.drawn = dir / "drawn";
  return readRows(dir / "report" / "per_frame.csv", r.rows, err) &&
         readLog(dir / "log.jsonl", r.leftOut, r.presented, r.backCpu, err);
}

double mean(const std::vector<double>& v) {
  double s = 0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x;
      ++n;
    }
  return n ? s / static_cast<double>(n) : NAN;
}

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double h = 0.5 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h)), hi = static_cast<std::size_t>(std::ceil(h));
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

struct Kind {
  std::string name;
  std::function<bool(const Row& on)> in;
};

std::string fmt(double v, const char* f = "%.2f") {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

CLI::App* addPolicyCommand(CLI::App& app, PolicyOptions& o) {
  auto* s = app.add_subcommand("scene-policy",
                               "what the scene policy saves and costs per kind of scene, from two replays of a field "
                               "session with facelightd --scene-policy on and off (docs/scene-policy.md)");
  s->add_option("--scenario", o.scenario, "the session's scenario (facelight-sim session --scenario)")->required();
  s->add_option("--on", o.on, "the run with the policy on: report/per_frame.csv, log.jsonl, drawn/")->required();
  s->add_option("--off", o.off, "the run with the policy off (the reference)")->required();
  s->add_option("--csv", o.csv, "write the rows as CSV");
  s->add_flag("--append", o.append, "append to --csv (no header) instead of replacing it");
  s->add_option("--md", o.md, "write the rows as a markdown table");
  s->add_option("--summary", o.summary, "append the daemon's whole CPU per frame, on and off, as a sentence");
  return s;
}

int runPolicy(const PolicyOptions& o) {
  Run on, off;
  std::string err;
  if (!readRun(o.on, on, err) || !readRun(o.off, off, err)) {
    std::fprintf(stderr, "facelight-eval scene-policy: %s\n", err.c_str());
    return 2;
  }
  const std::string sc = o.scenario;
  const std::vector<Kind> kinds = {
      {"whole session", [](const Row&) { return true; }},
      {"clear sun",
       [&](const Row& r) {
         return (sc == "clear" || sc == "passing-cloud" || sc == "shade") && r.weather == "clear" && r.sunVisible;
       }},
      {"low sun", [&](const Row&) { return sc == "low-sun"; }},
      {"lamp at dusk", [&](const Row&) { return sc == "lamp"; }},
      {"night", [&](const Row&) { return sc == "night"; }},
      {"passing cloud", [](const Row& r) { return r.weather == "cloud"; }},
      {"shade", [](const Row& r) { return r.weather == "shade"; }},
      {"no face", [](const Row& r) { return !r.faceInView; }},
      {"no marker", [](const Row& r) { return r.stream == "back" && !r.markerFound; }},
      {"held still", [](const Row& r) { return r.motion == "still"; }},
      {"turning fast", [](const Row& r) { return r.motion == "shake"; }},
  };
  // The drawn difference per back sequence: the k-th PNG of each run is the k-th presented back frame.
  std::map<std::uint32_t, std::pair<double, double>> drawnDiff;  // mean |Δ|, fraction > 8
  const std::size_t pictures = std::min(on.presented.size(), off.presented.size());
  for (std::size_t k = 0; k < pictures; ++k) {
    if (on.presented[k] != off.presented[k]) break;  // the runs diverged: compare no further
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06zu.png", k);
    const cv::Mat a = cv::imread((on.drawn / name).string()), b = cv::imread((off.drawn / name).string());
    if (a.empty() || b.empty() || a.size() != b.size()) continue;
    cv::Mat d;
    cv::absdiff(a, b, d);
    const double m = cv::mean(d.reshape(1))[0];
    const double above = static_cast<double>(cv::countNonZero(d.reshape(1) > 8)) / static_cast<double>(d.total() * 3);
    drawnDiff[on.presented[k]] = {m, above};
    if ((k + 1) % 300 == 0) std::fprintf(stderr, "scene-policy: %zu / %zu drawn frames compared\n", k + 1, pictures);
  }

  std::string csv, md;
  if (!o.append || !std::filesystem::exists(o.csv))
    csv =
        "scenario,kind,front_frames,back_frames,front_cpu_ms_on,front_cpu_ms_off,back_cpu_ms_on,back_cpu_ms_off,"
        "world_err_median_on,world_err_median_off,drawn_mean_abs_diff,drawn_share_above_8,left_out\n";
  md = "| scene | frames front/back | front CPU ms on / off | back CPU ms on / off | world error median on / off | "
       "drawn Δ mean (8-bit) / share > 8 | left out (share of the frames) |\n|---|---|---|---|---|---|---|\n";
  for (const Kind& k : kinds) {
    std::vector<double> cpuOn, cpuOff, backOn, backOff, errOn, errOff, dMean, dAbove;
    std::map<std::string, std::size_t> left;
    std::size_t nf = 0, nb = 0;
    for (const auto& [key, r] : on.rows) {
      const auto it = off.rows.find(key);
      if (it == off.rows.end() || !k.in(r)) continue;
      const Row& f = it->second;
      if (r.stream == "front") {
        ++nf;
        cpuOn.push_back(r.cpu);
        cpuOff.push_back(f.cpu);
        errOn.push_back(r.worldErr);
        errOff.push_back(f.worldErr);
      } else {
        ++nb;
        const std::uint32_t sequence = key.second;  // (a structured binding is not captured before C++20's P1091)
        const auto cpuOf = [&](const Run& run) {
          const auto c = run.backCpu.find(sequence);
          return c == run.backCpu.end() ? NAN : c->second;
        };
        backOn.push_back(cpuOf(on));
        backOff.push_back(cpuOf(off));
        if (const auto d = drawnDiff.find(key.second); d != drawnDiff.end()) {
          dMean.push_back(d->second.first);
          dAbove.push_back(d->second.second);
        }
      }
      if (const auto l = on.leftOut.find(key); l != on.leftOut.end())
        for (const std::string& s : l->second) ++left[s];
    }
    if (nf + nb == 0) continue;
    std::vector<std::pair<std::size_t, std::string>> byCount;
    for (const auto& [s, c] : left) byCount.emplace_back(c, s);
    std::sort(byCount.rbegin(), byCount.rend());
    std::string leftText;
    for (const auto& [c, s] : byCount) {
      const bool back = s.rfind("face detection", 0) != 0;
      const double share = 100.0 * static_cast<double>(c) /
                           static_cast<double>(back ? std::max<std::size_t>(nb, 1) : std::max<std::size_t>(nf, 1));
      leftText += (leftText.empty() ? "" : "; ") + s + " " + fmt(share, "%.0f") + " %";
    }
    csv += sc + "," + k.name + "," + std::to_string(nf) + "," + std::to_string(nb) + "," + fmt(mean(cpuOn)) + "," +
           fmt(mean(cpuOff)) + "," + fmt(mean(backOn)) + "," + fmt(mean(backOff)) + "," + fmt(median(errOn)) + "," +
           fmt(median(errOff)) + "," + fmt(mean(dMean), "%.3f") + "," + fmt(mean(dAbove), "%.4f") + ",\"" + leftText +
           "\"\n";
    md += "| " + sc + ": " + k.name + " | " + std::to_string(nf) + " / " + std::to_string(nb) + " | " +
          fmt(mean(cpuOn)) + " / " + fmt(mean(cpuOff)) + " | " + fmt(mean(backOn)) + " / " + fmt(mean(backOff)) +
          " | " + fmt(median(errOn)) + "° / " + fmt(median(errOff)) + "° | " + fmt(mean(dMean), "%.3f") + " / " +
          fmt(100 * mean(dAbove), "%.2f") + " % | " + (leftText.empty() ? "nothing" : leftText) + " |\n";
  }
  // The daemon's whole CPU (user + system, seconds: the study's `time` of each replay, DIR/cpu.txt), per frame.
  const auto processCpu = [](const std::filesystem::path& dir) {
    std::ifstream in(dir / "cpu.txt");
    double user = NAN, sys = NAN;
    in >> user >> sys;
    return in ? user + sys : NAN;
  };
  const double pOn = processCpu(o.on), pOff = processCpu(o.off);
  std::size_t frames = 0;
  for (const auto& [key, r] : on.rows) frames += r.stream == "front" && off.rows.count(key);
  if (std::isfinite(pOn) && std::isfinite(pOff) && frames > 0) {
    const std::string line = sc + ": facelightd's whole CPU (user + system) per front frame: " +
                             fmt(1e3 * pOn / static_cast<double>(frames)) + " ms with the policy, " +
                             fmt(1e3 * pOff / static_cast<double>(frames)) + " ms without (" +
                             fmt(100 * (1 - pOn / pOff), "%.0f") + " % less)\n";
    std::fputs(line.c_str(), stdout);
    if (!o.summary.empty()) {
      std::ofstream out(o.summary, std::ios::app);
      out << line;
    }
  }
  std::fputs(md.c_str(), stdout);
  if (!o.csv.empty()) {
    std::ofstream out(o.csv, o.append ? std::ios::app : std::ios::trunc);
    out << csv;
    if (!out) {
      std::fprintf(stderr, "facelight-eval scene-policy: cannot write %s\n", o.csv.string().c_str());
      return 1;
    }
  }
  if (!o.md.empty()) {
    std::ofstream out(o.md);
    out << md;
    if (!out) {
      std::fprintf(stderr, "facelight-eval scene-policy: cannot write %s\n", o.md.string().c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace facelight::eval
