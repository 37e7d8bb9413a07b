#include "session_eval.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <set>
#include <sstream>

#include "card_eval.hpp"
#include "facelight/daemon/front_path.hpp"
#include "facelight/daemon/snapshot.hpp"
#include "facelight/datasets/progress.hpp"
#include "facelight/drivers/recording/reader.hpp"
#include "facelight/face/image_convert.hpp"
#include "facelight/photometry/daylight.hpp"

namespace facelight::eval {

using nlohmann::json;

// ---- shared with card_eval.cpp (session_eval.hpp) ----

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

const json* member(const json& j, const char* key) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find(key);
  return it == j.end() || it->is_null() ? nullptr : &*it;
}

bool boolOf(const json& j, const char* key) {
  const json* m = member(j, key);
  return m && m->is_boolean() && m->get<bool>();
}

double numberOf(const json& j, const char* key) {
  const json* m = member(j, key);
  return m && m->is_number() ? m->get<double>() : NAN;
}

bool isImage(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e == ".png" || e == ".ppm" || e == ".pgm" || e == ".jpg" || e == ".jpeg" || e == ".bmp" || e == ".raw";
}

// The number a drawn image's name ends in (frame_000123.png → 123), if any.
std::optional<std::size_t> frameNumber(const std::filesystem::path& p) {
  const std::string stem = p.stem().string();
  std::size_t end = stem.size(), begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  if (begin == end || end - begin > 12) return std::nullopt;
  return static_cast<std::size_t>(std::stoull(stem.substr(begin)));
}

namespace {

using nlohmann::json;

constexpr const char* kTruthHeader = "# facelight-session-truth 1";

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
// A table cell: "–" for not defined.
std::string cell(double v, const char* f = "%.2f") { return std::isfinite(v) ? fmt(f, v) : "–"; }
// A JSON number, null for not defined (NaN is never written).
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

ErrorStats errorStats(const std::vector<double>& v) {
  ErrorStats s;
  s.n = v.size();
  if (v.empty()) return s;
  s.median = quantile(v, 0.5);
  s.p90 = quantile(v, 0.9);
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}
CostStats costStats(const std::vector<double>& v) {
  CostStats s;
  s.n = v.size();
  if (v.empty()) return s;
  s.median = quantile(v, 0.5);
  s.p95 = quantile(v, 0.95);
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return s;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  std::size_t b = 0;
  while (b < s.size() && (s[b] == ' ' || s[b] == '\t')) ++b;
  return s.substr(b);
}
std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  for (char c : line) {
    if (c == ',') {
      out.push_back(trim(field));
      field.clear();
    } else {
      field += c;
    }
  }
  out.push_back(trim(field));
  return out;
}

bool parseInt(const std::string& s, std::int64_t& v) {
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && !s.empty();
}
bool parseDouble(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v);
}

// A JSON array of 3 numbers → a vector; anything else → nullopt.
std::optional<Vec3> vec3(const json& j) {
  if (!j.is_array() || j.size() != 3) return std::nullopt;
  for (const auto& x : j)
    if (!x.is_number()) return std::nullopt;
  const Vec3 v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  if (!v.allFinite() || v.norm() == 0) return std::nullopt;
  return v;
}
// A quaternion as [w, x, y, z] or {"w", "x", "y", "z"}.
std::optional<Quat> quat(const json& j) {
  double w = 0, x = 0, y = 0, z = 0;
  if (j.is_array() && j.size() == 4 && std::all_of(j.begin(), j.end(), [](const json& e) { return e.is_number(); })) {
    w = j[0].get<double>(), x = j[1].get<double>(), y = j[2].get<double>(), z = j[3].get<double>();
  } else if (j.is_object() && j.contains("w") && j["w"].is_number() && j.contains("x") && j["x"].is_number() &&
             j.contains("y") && j["y"].is_number() && j.contains("z") && j["z"].is_number()) {
    w = j["w"].get<double>(), x = j["x"].get<double>(), y = j["y"].get<double>(), z = j["z"].get<double>();
  } else {
    return std::nullopt;
  }
  const Quat q(w, x, y, z);
  if (!q.coeffs().allFinite() || q.norm() == 0) return std::nullopt;
  return q.normalized();
}

double deg(const Vec3& a, const Vec3& b) { return radToDeg(angleBetween(a, b)); }
double wrap180(double d) {
  d = std::fmod(d, 360.0);
  if (d > 180) d -= 360;
  if (d <= -180) d += 360;
  return d;
}
double azimuthDeg(const Vec3& enu) { return radToDeg(std::atan2(enu.x(), enu.y())); }

// ---- truth.csv ------------------------------------------------------------------------------------------------------

Result<std::vector<TruthRow>> parseTruthCsv(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || trim(line) != kTruthHeader)
    return makeError(name + ":1: the first line is not '" + std::string(kTruthHeader) + "'");
  if (!std::getline(in, line)) return makeError(name + ":2: no column names");
  const std::vector<std::string> columns = splitCsv(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i].empty()) return makeError(name + ":2: column " + std::to_string(i + 1) + " has no name");
    if (!col.emplace(columns[i], i).second) return makeError(name + ":2: column '" + columns[i] + "' twice");
  }
  for (const char* c : {"stream", "sequence", "stamp_ns", "t_s", "motion", "face_in_view", "weather", "sun_visible",
                        "qwd_w", "qwd_x", "qwd_y", "qwd_z", "sun_enu_x", "sun_enu_y", "sun_enu_z"})
    if (!col.count(c)) return makeError(name + ":2: no column '" + std::string(c) + "'");
  auto has = [&](const char* c) { return col.count(c) > 0; };
  const bool hasMarker = has("marker_cam_x") && has("marker_cam_y") && has("marker_cam_z");
  const bool hasQmc = has("qmc_w") && has("qmc_x") && has("qmc_y") && has("qmc_z");

  std::vector<TruthRow> rows;
  int lineNo = 2;
  while (std::getline(in, line)) {
    ++lineNo;
    if (trim(line).empty()) continue;
    const std::string at = name + ":" + std::to_string(lineNo) + ": ";
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() != columns.size())
      return makeError(at + std::to_string(f.size()) + " fields, the header names " + std::to_string(columns.size()));
    auto field = [&](const char* c) -> const std::string& { return f[col.at(c)]; };
    std::string bad;  // the first column that does not parse
    auto number = [&](const char* c) {
      double v = 0;
      if (!parseDouble(field(c), v) && bad.empty()) bad = c;
      return v;
    };
    auto integer = [&](const char* c) {
      std::int64_t v = 0;
      if (!parseInt(field(c), v) && bad.empty()) bad = c;
      return v;
    };
    auto flag = [&](const char* c) {
      const std::string& s = field(c);
      if (s != "0" && s != "1" && bad.empty()) bad = c;
      return s == "1";
    };
    // Three (four) optional columns: all empty (not defined) or all numbers.
    auto optional = [&](std::initializer_list<const char*> cs) -> std::optional<std::vector<double>> {
      bool anyEmpty = false, anyFull = false;
      for (const char* c : cs) (field(c).empty() ? anyEmpty : anyFull) = true;
      if (!anyFull) return std::nullopt;
      if (anyEmpty && bad.empty()) bad = *cs.begin();
      std::vector<double> v;
      for (const char* c : cs) v.push_back(number(c));
      return v;
    };
    TruthRow r;
    const std::string& stream = field("stream");
    if (stream != "front" && stream != "back")
      return makeError(at + "stream '" + stream + "' is neither front nor back");
    r.stream = stream == "front" ? Stream::Front : Stream::Back;
    r.sequence = integer("sequence");
    r.stamp_ns = integer("stamp_ns");
    r.t_s = number("t_s");
    r.motion = field("motion");
    r.weather = field("weather");
    r.faceInView = flag("face_in_view");
    r.sunVisible = flag("sun_visible");
    const Quat q(number("qwd_w"), number("qwd_x"), number("qwd_y"), number("qwd_z"));
    r.sun_enu = Vec3(number("sun_enu_x"), number("sun_enu_y"), number("sun_enu_z"));
    if (hasMarker)
      if (auto m = optional({"marker_cam_x", "marker_cam_y", "marker_cam_z"}))
        r.marker_cam = Vec3((*m)[0], (*m)[1], (*m)[2]);
    std::optional<std::vector<double>> qmc;
    if (hasQmc) qmc = optional({"qmc_w", "qmc_x", "qmc_y", "qmc_z"});
    for (auto [c, out] :
         {std::pair{"sun_lux", &r.sun_lux}, std::pair{"sun_clear_lux", &r.sun_clear_lux},
          std::pair{"sky_horizontal_lux", &r.sky_horizontal_lux}, std::pair{"shadow_ratio", &r.shadow_ratio},
          std::pair{"sun_cct_K", &r.sun_cct_K}, std::pair{"ambient_cct_K", &r.ambient_cct_K}})
      if (has(c))
        if (auto v = optional({c}))
          if (((*out = (*v)[0]), !(**out >= 0)) && bad.empty()) bad = c;
    if (!bad.empty()) return makeError(at + "column '" + bad + "': '" + field(bad.c_str()) + "' is not valid");
    if (r.motion.empty()) return makeError(at + "no motion");
    if (r.weather.empty()) return makeError(at + "no weather");
    if (q.norm() < 1e-9) return makeError(at + "q_world_device is zero");
    if (r.sun_enu.norm() < 1e-9) return makeError(at + "sun_enu is zero");
    r.q_world_device = q.normalized();
    r.sun_enu.normalize();
    if (qmc) {
      const Quat m((*qmc)[0], (*qmc)[1], (*qmc)[2], (*qmc)[3]);
      if (m.norm() < 1e-9) return makeError(at + "qmc is zero");
      r.q_marker_cam = m.normalized();
    }
    rows.push_back(std::move(r));
  }
  if (rows.empty()) return makeError(name + ": no frames");
  // The format promises stamp order; the latencies rely on it, so a file that mixes it up is read in order anyway.
  std::stable_sort(rows.begin(), rows.end(),
                   [](const TruthRow& a, const TruthRow& b) { return a.stamp_ns < b.stamp_ns; });
  return rows;
}

// ---- truth.json -----------------------------------------------------------------------------------------------------

Result<std::vector<TimeSegment>> segmentsFrom(const json& a, const std::string& where) {
  std::vector<TimeSegment> out;
  if (!a.is_array()) return makeError(where + " is not an array");
  for (std::size_t i = 0; i < a.size(); ++i) {
    const json& s = a[i];
    const std::string at = where + "[" + std::to_string(i) + "]";
    if (!s.is_object() || !s.contains("name") || !s["name"].is_string() || !s.contains("start_s") ||
        !s["start_s"].is_number() || !s.contains("end_s") || !s["end_s"].is_number())
      return makeError(at + ": wants {\"name\": text, \"start_s\": number, \"end_s\": number}");
    out.push_back({s["name"].get<std::string>(), s["start_s"].get<double>(), s["end_s"].get<double>()});
  }
  return out;
}

Status parseTruthJson(const std::string& text, const std::string& name, SessionTruth& t) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    return makeError(name + ": not JSON: " + e.what());
  }
  if (!j.is_object()) return makeError(name + ": not a JSON object");
  if (j.contains("scenario") && j["scenario"].is_string()) t.scenario = j["scenario"].get<std::string>();
  if (j.contains("utc") && j["utc"].is_string()) t.utc = j["utc"].get<std::string>();
  if (j.contains("site")) t.site = j["site"];
  if (j.contains("cameras")) t.cameras = j["cameras"];
  if (j.contains("grey_cards")) t.greyCards = j["grey_cards"];
  // The segments: {"segments": {"motion": [...], "weather": [...]}}, or "motion"/"weather" (or "*_segments") at the
  // top level.
  for (const char* kind : {"motion", "weather"}) {
    const json* a = nullptr;
    std::string where;
    if (j.contains("segments") && j["segments"].is_object() && j["segments"].contains(kind)) {
      a = &j["segments"][kind];
      where = name + ": segments." + kind;
    } else if (j.contains(std::string(kind) + "_segments")) {
      a = &j[std::string(kind) + "_segments"];
      where = name + ": " + kind + "_segments";
    } else if (j.contains(kind) && j[kind].is_array()) {
      a = &j[kind];
      where = name + ": " + kind;
    }
    if (!a) continue;
    auto s = segmentsFrom(*a, where);
    if (!s) return s.error();
    (std::string(kind) == "motion" ? t.motion : t.weather) = std::move(*s);
  }
  if (j.contains("events")) {
    const json& a = j["events"];
    if (!a.is_array()) return makeError(name + ": events is not an array");
    for (std::size_t i = 0; i < a.size(); ++i) {
      const json& e = a[i];
      if (!e.is_object() || !e.contains("event") || !e["event"].is_string() || !e.contains("t_s") ||
          !e["t_s"].is_number())
        return makeError(name + ": events[" + std::to_string(i) + "]: wants {\"event\": text, \"t_s\": number}");
      t.events.push_back({e["event"].get<std::string>(), e["t_s"].get<double>()});
    }
    std::stable_sort(t.events.begin(), t.events.end(), [](const auto& a1, const auto& b1) { return a1.t_s < b1.t_s; });
  }
  if (j.contains("mounts") && j["mounts"].is_object() && j["mounts"].contains("front") &&
      j["mounts"]["front"].is_object() && j["mounts"]["front"].contains("R")) {
    const json& r = j["mounts"]["front"]["R"];
    std::vector<double> v;
    auto take = [&](const json& x) {
      if (x.is_number())
        v.push_back(x.get<double>());
      else
        v.push_back(NAN);
    };
    if (r.is_array())
      for (const auto& row : r) {
        if (row.is_array())
          for (const auto& x : row) take(x);
        else
          take(row);
      }
    if (v.size() != 9 || !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }))
      return makeError(name + ": mounts.front.R is not a 3x3 array of numbers (row-major)");
    Mat3 R;
    for (int i = 0; i < 9; ++i) R(i / 3, i % 3) = v[static_cast<std::size_t>(i)];
    if (!(R * R.transpose()).isApprox(Mat3::Identity(), 1e-6) || R.determinant() < 0)
      return makeError(name + ": mounts.front.R is not a rotation");
    t.R_device_front = R;
  }
  return {};
}

Result<std::string> readText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return makeError(p.string() + ": cannot be read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---- the measurements -----------------------------------------------------------------------------------------------

std::string unitState(const json& j) {
  const json* u = member(j, "unit_sun");
  const json* s = u ? member(*u, "state") : nullptr;
  return s && s->is_string() ? s->get<std::string>() : "none";
}
// The sun the unit reports in the device frame, when it says "sun".
std::optional<Vec3> reportedDevice(const json& j) {
  const json* u = member(j, "unit_sun");
  if (!u || unitState(j) != "sun") return std::nullopt;
  const json* d = member(*u, "device");
  return d ? vec3(*d) : std::nullopt;
}
bool lightDrawn(const json& back) { return boolOf(back, "sun_lit") && !boolOf(back, "light_missing"); }

void measureFront(FrameResult& f, const SessionTruth& t) {
  const json& j = f.log->j;
  const TruthRow& r = *f.truth;
  const Mat3 R_world_device = r.q_world_device.toRotationMatrix();
  f.face = boolOf(j, "face");
  f.state = unitState(j);
  if (const json* u = member(j, "unit_sun"); u)
    if (const json* s = member(*u, "source"); s && s->is_string()) f.source = s->get<std::string>();
  if (auto d = reportedDevice(j)) {
    const Vec3 w = (R_world_device * d->normalized()).normalized();
    f.world_deg = deg(w, r.sun_enu);
    f.azimuth_deg = wrap180(azimuthDeg(w) - azimuthDeg(r.sun_enu));
    f.elevation_deg = radToDeg(elevationFromEnu(w) - elevationFromEnu(r.sun_enu));
  }
  if (f.state == "sun")
    if (const json* u = member(j, "unit_sun"); u)
      if (const json* e = member(*u, "enu"))
        if (auto v = vec3(*e)) f.daemonEnu_deg = deg(*v, r.sun_enu);
  // The strongest light the face path found, through the front mount and the true orientation.
  if (const json* lights = member(j, "lights"); lights && lights->is_array()) {
    double best = -INFINITY;
    std::optional<Vec3> strongest;
    for (const auto& l : *lights) {
      const json* c = member(l, "camera");
      const auto v = c ? vec3(*c) : std::nullopt;
      const double intensity = numberOf(l, "intensity");
      const double key = std::isfinite(intensity) ? intensity : -1e300;
      if (v && key > best) best = key, strongest = v;
    }
    if (strongest) f.faceOnly_deg = deg(R_world_device * t.R_device_front * strongest->normalized(), r.sun_enu);
  }
  if (const json* c = member(j, "sun_lux_clipped"); c && c->is_boolean()) f.sunLuxClipped = c->get<bool>();
  if (const json* lux = member(j, "sun_lux"); lux && lux->is_number()) {
    f.sunLux = lux->get<double>();
    if (r.sun_lux && *r.sun_lux > 0 && f.sunLux > 0 && !f.sunLuxClipped)
      f.sunLuxErr_stops = std::log2(f.sunLux / *r.sun_lux);
  }
  f.sunLuxUnknown = member(j, "absolute_light_unknown") != nullptr;
  {
    auto kelvin = [&](const char* key) {
      const json* v = member(j, key);
      return v && v->is_number() && v->get<double>() > 0 ? v->get<double>() : NAN;
    };
    const double sun = kelvin("cct_K"), ambient = kelvin("ambient_cct_K"), sigma = kelvin("cct_K_sigma");
    if (std::isfinite(sun) && r.sun_cct_K && *r.sun_cct_K > 0) f.sunCctErr_mired = 1e6 / sun - 1e6 / *r.sun_cct_K;
    if (std::isfinite(ambient) && r.ambient_cct_K && *r.ambient_cct_K > 0)
      f.ambientCctErr_mired = 1e6 / ambient - 1e6 / *r.ambient_cct_K;
    if (std::isfinite(f.sunCctErr_mired) && std::isfinite(f.ambientCctErr_mired))
      f.differenceErr_mired = f.sunCctErr_mired - f.ambientCctErr_mired;
    if (std::isfinite(sun) && std::isfinite(sigma)) f.sunCctSigma_mired = 1e6 * sigma / (sun * sun);
  }
  if (const json* tm = member(j, "timings_ms"); tm && tm->is_object()) {
    double sum = 0;
    for (const auto& [stage, v] : tm->items())
      if (v.is_number()) sum += v.get<double>();
    f.cpu_ms = sum;
  }
}

void measureBack(FrameResult& f, const FrameResult* front) {
  const json& j = f.log->j;
  const TruthRow& r = *f.truth;
  f.markerFound = boolOf(j, "marker");
  f.sunLit = lightDrawn(j);
  f.ms = numberOf(j, "ms");
  f.latency_ms = numberOf(j, "latency_ms");
  if (f.sunLit)
    if (const json* s = member(j, "sun_device"))
      if (auto d = vec3(*s)) {
        const Vec3 drawn = r.q_world_device * d->normalized();
        f.drawnVsTruth_deg = deg(drawn, r.sun_enu);
        if (front && front->log)
          if (auto rep = reportedDevice(front->log->j))
            f.drawnVsReported_deg = deg(drawn, front->truth->q_world_device * rep->normalized());
      }
  if (r.marker_cam)
    if (const json* m = member(j, "marker_cam"))
      if (auto mc = vec3(*m); mc && r.marker_cam->norm() > 0)
        f.markerPos_pct = 100.0 * (*mc - *r.marker_cam).norm() / r.marker_cam->norm();
  if (r.q_marker_cam)
    if (const json* m = member(j, "marker_q"))
      if (auto q = quat(*m)) f.markerRot_deg = radToDeg(q->angularDistance(*r.q_marker_cam));
}

SegmentResult segmentOf(const std::string& name, const std::vector<const FrameResult*>& frames) {
  SegmentResult s;
  s.name = name;
  std::vector<double> world, az, el, face, enu;
  for (const FrameResult* f : frames) {
    if (!f->log) continue;
    ++s.frames;
    if (std::isfinite(f->world_deg)) {
      world.push_back(f->world_deg);
      az.push_back(f->azimuth_deg);
      el.push_back(f->elevation_deg);
    }
    if (std::isfinite(f->faceOnly_deg)) face.push_back(f->faceOnly_deg);
    if (std::isfinite(f->daemonEnu_deg)) enu.push_back(f->daemonEnu_deg);
  }
  s.world = errorStats(world);
  s.azimuthMedian_deg = quantile(az, 0.5);
  s.elevationMedian_deg = quantile(el, 0.5);
  s.faceOnly = errorStats(face);
  s.daemonEnu = errorStats(enu);
  return s;
}

std::vector<ChangeResult> changes(const SessionTruth& t, const std::vector<FrameResult>& frames) {
  std::vector<ChangeResult> out;
  const std::int64_t first_ns = t.rows.front().stamp_ns;
  const double first_s = t.rows.front().t_s;
  auto stampOf = [&](double t_s) { return first_ns + static_cast<std::int64_t>(std::llround((t_s - first_s) * 1e9)); };
  const std::int64_t end_ns = std::numeric_limits<std::int64_t>::max();
  for (std::size_t k = 0; k < t.events.size(); ++k) {
    const TruthEvent& ev = t.events[k];
    ChangeResult c;
    c.event = ev.event;
    c.t_s = ev.t_s;
    const std::int64_t at_ns = stampOf(ev.t_s);
    // The window: to the next event later than this one (events at the same time share it) or the end.
    std::int64_t until_ns = end_ns;
    for (std::size_t n = k + 1; n < t.events.size(); ++n)
      if (t.events[n].t_s > ev.t_s) {
        until_ns = stampOf(t.events[n].t_s);
        break;
      }
    auto inWindow = [&](const FrameResult& f) {
      return f.log && f.log->stamp_ns >= at_ns && f.log->stamp_ns < until_ns;
    };
    std::function<bool(const FrameResult&)> changed;
    if (ev.event == "cloud-start" || ev.event == "shade-start")
      changed = [](const FrameResult& f) { return f.state != "sun"; };
    else if (ev.event == "cloud-end" || ev.event == "shade-end")
      changed = [](const FrameResult& f) { return f.state == "sun"; };
    else if (ev.event == "face-lost")
      changed = [](const FrameResult& f) { return !f.face; };
    else if (ev.event == "face-back")
      changed = [](const FrameResult& f) { return f.face; };
    if (!changed) {
      c.note = "unknown event";
      out.push_back(std::move(c));
      continue;
    }
    for (const FrameResult& f : frames)
      if (f.truth->stream == Stream::Front && inWindow(f) && changed(f)) {
        c.latency_s = static_cast<double>(f.log->stamp_ns - at_ns) * 1e-9;
        break;
      }
    if (ev.event == "face-lost") {
      // The hold: the unbroken run of back lines drawing a light from the event on.
      std::vector<double> errors;
      std::int64_t last_ns = at_ns;
      bool broken = false;
      for (const FrameResult& f : frames) {
        if (f.truth->stream != Stream::Back || !inWindow(f)) continue;
        if (!f.sunLit) {
          broken = true;
          break;
        }
        ++c.heldFrames;
        last_ns = f.log->stamp_ns;
        if (std::isfinite(f.drawnVsTruth_deg)) errors.push_back(f.drawnVsTruth_deg);
      }
      c.held_s = static_cast<double>(last_ns - at_ns) * 1e-9;
      c.heldToWindowEnd = !broken && c.heldFrames > 0;
      c.heldError_deg = quantile(errors, 0.5);
    }
    out.push_back(std::move(c));
  }
  return out;
}

// ---- the report -----------------------------------------------------------------------------------------------------

PhotometricSegment photometricOf(const std::string& name, const std::vector<const FrameResult*>& frames) {
  PhotometricSegment s;
  s.name = name;
  std::vector<double> err, absErr, vsClear;
  for (const FrameResult* f : frames) {
    if (!f->log || !f->face) continue;
    ++s.frames;
    if (f->sunLuxUnknown) ++s.unknown;
    if (f->sunLux == 0) ++s.noDirect;
    if (f->sunLuxClipped) ++s.clipped;
    if (std::isfinite(f->sunLuxErr_stops)) err.push_back(f->sunLuxErr_stops), absErr.push_back(std::abs(err.back()));
    const TruthRow& t = *f->truth;
    if (t.sun_lux && *t.sun_lux == 0 && t.sun_clear_lux && *t.sun_clear_lux > 0 && std::isfinite(f->sunLux))
      vsClear.push_back(std::log2(std::max(f->sunLux, 1.0) / *t.sun_clear_lux));
  }
  s.n = err.size();
  s.signedMedian_stops = quantile(err, 0.5);
  s.absMedian_stops = quantile(absErr, 0.5);
  s.absP90_stops = quantile(absErr, 0.9);
  s.vsClearSunMedian_stops = quantile(vsClear, 0.5);
  std::vector<double> sun, sunAbs, amb, ambAbs, diff, diffAbs, sigma;
  for (const FrameResult* f : frames) {
    if (!f->log || !f->face || !std::isfinite(f->sunCctErr_mired)) continue;
    sun.push_back(f->sunCctErr_mired), sunAbs.push_back(std::abs(f->sunCctErr_mired));
    if (std::isfinite(f->sunCctSigma_mired)) sigma.push_back(f->sunCctSigma_mired);
    if (std::isfinite(f->ambientCctErr_mired))
      amb.push_back(f->ambientCctErr_mired), ambAbs.push_back(std::abs(f->ambientCctErr_mired));
    if (std::isfinite(f->differenceErr_mired))
      diff.push_back(f->differenceErr_mired), diffAbs.push_back(std::abs(f->differenceErr_mired));
  }
  s.nCct = sun.size();
  s.sunCctSignedMedian_mired = quantile(sun, 0.5);
  s.sunCctAbsP90_mired = quantile(sunAbs, 0.9);
  s.ambientCctSignedMedian_mired = quantile(amb, 0.5);
  s.ambientCctAbsP90_mired = quantile(ambAbs, 0.9);
  s.differenceSignedMedian_mired = quantile(diff, 0.5);
  s.differenceAbsP90_mired = quantile(diffAbs, 0.9);
  s.sunCctSigmaMedian_mired = quantile(sigma, 0.5);
  return s;
}

PhotometricResult photometricOf(const SessionTruth& t, const std::vector<FrameResult>& frames) {
  PhotometricResult p;
  std::vector<std::string> order;
  std::map<std::string, std::vector<const FrameResult*>> groups;
  std::vector<const FrameResult*> clear;
  std::vector<double> ies;
  for (const FrameResult& f : frames) {
    const TruthRow& r = *f.truth;
    if (r.stream != Stream::Front) continue;
    if (r.sun_lux) p.truthHasLux = true;
    if (r.sun_cct_K || r.ambient_cct_K) p.truthHasCct = true;
    if (f.log && p.colourUnknownWhy.empty())
      if (const json* w = member(f.log->j, "cct_unknown"); w && w->is_string())
        p.colourUnknownWhy = w->get<std::string>();
    if (f.log && f.sunLuxUnknown && p.unknownWhy.empty())
      if (const json* w = member(f.log->j, "absolute_light_unknown"); w && w->is_string())
        p.unknownWhy = w->get<std::string>();
    if (r.sun_clear_lux && *r.sun_clear_lux > 0)
      if (auto c = photometry::clearSkyIlluminance(elevationFromEnu(r.sun_enu)); c && c->directNormal_lux > 0)
        ies.push_back(std::log2(c->directNormal_lux / *r.sun_clear_lux));
    if (!r.faceInView) continue;
    const std::string name = r.sunVisible ? r.motion : r.weather;
    if (!r.sunVisible && r.weather == "night") continue;
    if (!groups.count(name)) order.push_back(name);
    groups[name].push_back(&f);
    if (r.sunVisible) clear.push_back(&f);
  }
  for (const auto& name : order) p.segments.push_back(photometricOf(name, groups[name]));
  p.clear = photometricOf("clear", clear);
  p.iesVsTruth_stops = quantile(ies, 0.5);
  (void)t;
  return p;
}

std::string latencyText(const ChangeResult& c) {
  if (!c.note.empty()) return c.note;
  return c.latency_s ? fmt("%.3f s", *c.latency_s) : "never";
}

std::string segmentRow(const SegmentResult& s) {
  return "| " + s.name + " | " + std::to_string(s.frames) + " | " + std::to_string(s.world.n) + " | " +
         cell(s.world.median) + " | " + cell(s.world.p90) + " | " + cell(s.azimuthMedian_deg, "%+.2f") + " | " +
         cell(s.elevationMedian_deg, "%+.2f") + " | " + cell(s.faceOnly.median) + " | " + cell(s.daemonEnu.median) +
         " |\n";
}

std::string pct(double fraction) { return std::isfinite(fraction) ? fmt("%.1f %%", 100 * fraction) : "–"; }

bool writeFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  return static_cast<bool>(f);
}

std::string quoteArg(const std::string& s) {
  if (s.find_first_of(" \t'\"$") == std::string::npos) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

// ---- parsing --------------------------------------------------------------------------------------------------------

Result<SessionTruth> parseSessionTruth(const std::string& csv, const std::string& jsonText, const std::string& csvName,
                                       const std::string& jsonName) {
  SessionTruth t;
  auto rows = parseTruthCsv(csv, csvName);
  if (!rows) return rows.error();
  t.rows = std::move(*rows);
  if (Status s = parseTruthJson(jsonText, jsonName, t); !s) return s.error();
  return t;
}

Result<SessionTruth> readSessionTruth(const std::filesystem::path& dir) {
  auto csv = readText(dir / "truth.csv");
  if (!csv) return csv.error();
  auto js = readText(dir / "truth.json");
  if (!js) return js.error();
  return parseSessionTruth(*csv, *js, (dir / "truth.csv").string(), (dir / "truth.json").string());
}

Result<SessionLog> parseSessionLog(const std::string& text, const std::string& name) {
  SessionLog log;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (trim(line).empty()) continue;
    const std::string at = name + ":" + std::to_string(n) + ": ";
    LogLine l;
    l.line = n;
    try {
      l.j = json::parse(line);
    } catch (const json::exception& e) {
      return makeError(at + "not JSON (" + e.what() + ")");
    }
    if (!l.j.is_object()) return makeError(at + "not a JSON object");
    const json* kind = member(l.j, "kind");
    if (kind && !kind->is_string()) return makeError(at + "\"kind\" is not text");
    const std::string k = kind ? kind->get<std::string>() : "front";  // an older daemon: front lines only, no kind
    if (k != "front" && k != "back") {
      ++log.skipped;
      continue;
    }
    l.stream = k == "front" ? Stream::Front : Stream::Back;
    const json* stamp = member(l.j, "stamp_ns");
    if (!stamp || !stamp->is_number_integer()) return makeError(at + "a " + k + " line without an integer stamp_ns");
    l.stamp_ns = stamp->get<std::int64_t>();
    log.lines.push_back(std::move(l));
  }
  return log;
}

Result<SessionLog> readSessionLog(const std::filesystem::path& file) {
  auto text = readText(file);
  if (!text) return text.error();
  return parseSessionLog(*text, file.string());
}

// ---- the evaluation -------------------------------------------------------------------------------------------------

SessionEvaluation evaluateSession(const SessionTruth& t, const SessionLog& log) {
  SessionEvaluation e;
  e.scenario = t.scenario;
  e.utc = t.utc;
  e.site = t.site;
  e.skippedLines = static_cast<std::size_t>(log.skipped);
  e.frames.resize(t.rows.size());
  std::map<std::pair<int, std::int64_t>, std::size_t> index;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    e.frames[i].truth = &t.rows[i];
    index.emplace(std::make_pair(static_cast<int>(t.rows[i].stream), t.rows[i].stamp_ns), i);
    (t.rows[i].stream == Stream::Front ? e.frontRows : e.backRows)++;
  }
  for (const LogLine& l : log.lines) {
    (l.stream == Stream::Front ? e.frontLines : e.backLines)++;
    const auto it = index.find({static_cast<int>(l.stream), l.stamp_ns});
    if (it == index.end()) {
      (l.stream == Stream::Front ? e.unmatchedFront : e.unmatchedBack)++;
      continue;
    }
    FrameResult& f = e.frames[it->second];
    if (f.log) {
      ++e.duplicates;  // the first line of a frame is the one measured
      continue;
    }
    f.log = &l;
  }
  // Front first: a back frame compares with the latest front line at or before it (by stamp).
  for (FrameResult& f : e.frames)
    if (f.log && f.truth->stream == Stream::Front) measureFront(f, t);
  std::vector<const FrameResult*> fronts;  // the logged front frames, by log stamp
  for (const FrameResult& f : e.frames)
    if (f.log && f.truth->stream == Stream::Front) fronts.push_back(&f);
  std::stable_sort(fronts.begin(), fronts.end(),
                   [](const auto* a, const auto* b) { return a->log->stamp_ns < b->log->stamp_ns; });
  for (FrameResult& f : e.frames) {
    if (!f.log || f.truth->stream != Stream::Back) continue;
    const auto after = std::upper_bound(fronts.begin(), fronts.end(), f.log->stamp_ns,
                                        [](std::int64_t s, const FrameResult* x) { return s < x->log->stamp_ns; });
    measureBack(f, after == fronts.begin() ? nullptr : *(after - 1));
  }

  // Segments: the motion segments in order of appearance, then face-lost and the weather that is not clear.
  std::vector<std::string> order;
  std::map<std::string, std::vector<const FrameResult*>> groups;
  std::vector<const FrameResult*> clear;
  auto add = [&](const std::string& name, const FrameResult* f) {
    if (!groups.count(name)) order.push_back(name);
    groups[name].push_back(f);
  };
  for (const FrameResult& f : e.frames)
    if (f.truth->stream == Stream::Front) add(f.truth->motion, &f);
  for (const FrameResult& f : e.frames)
    if (f.truth->stream == Stream::Front && !f.truth->faceInView) add("face-lost", &f);
  for (const char* w : {"cloud", "shade", "night"})
    for (const FrameResult& f : e.frames)
      if (f.truth->stream == Stream::Front && f.truth->weather == w) add(w, &f);
  for (const FrameResult& f : e.frames)
    if (f.truth->stream == Stream::Front && f.truth->sunVisible && f.truth->faceInView) clear.push_back(&f);
  for (const auto& name : order) e.segments.push_back(segmentOf(name, groups[name]));
  e.clear = segmentOf("clear", clear);
  std::size_t found = 0, sun = 0;
  for (const FrameResult* f : clear)
    if (f->log) found += f->face ? 1 : 0, sun += f->state == "sun" ? 1 : 0;
  if (e.clear.frames > 0) {
    e.clearFaceFound = static_cast<double>(found) / static_cast<double>(e.clear.frames);
    e.clearSunReported = static_cast<double>(sun) / static_cast<double>(e.clear.frames);
  }

  e.changes = changes(t, e.frames);

  std::vector<double> vsTruth, vsReported, pos, rot, frontCpu, backCpu, latency;
  std::map<std::string, std::vector<double>> stages;
  for (const FrameResult& f : e.frames) {
    if (f.truth->stream == Stream::Back && f.truth->marker_cam) ++e.markerInView;
    if (!f.log) {
      (f.truth->stream == Stream::Front ? e.droppedFront : e.droppedBack)++;
      continue;
    }
    if (f.truth->stream == Stream::Front) {
      if (std::isfinite(f.cpu_ms)) frontCpu.push_back(f.cpu_ms);
      if (const json* tm = member(f.log->j, "timings_ms"); tm && tm->is_object())
        for (const auto& [stage, v] : tm->items())
          if (v.is_number()) stages[stage].push_back(v.get<double>());
      continue;
    }
    if (f.markerFound) ++e.markerFound;
    if (f.markerFound && f.truth->marker_cam) ++e.markerFoundInView;
    if (boolOf(f.log->j, "presented")) ++e.presented;
    for (auto [v, out] : {std::pair{f.drawnVsTruth_deg, &vsTruth}, std::pair{f.drawnVsReported_deg, &vsReported},
                          std::pair{f.markerPos_pct, &pos}, std::pair{f.markerRot_deg, &rot}, std::pair{f.ms, &backCpu},
                          std::pair{f.latency_ms, &latency}})
      if (std::isfinite(v)) out->push_back(v);
  }
  e.drawnVsTruth = errorStats(vsTruth);
  e.drawnVsReported = errorStats(vsReported);
  e.markerPos_pct = errorStats(pos);
  e.markerRot_deg = errorStats(rot);
  e.frontCpu = costStats(frontCpu);
  e.backCpu = costStats(backCpu);
  e.latency = costStats(latency);
  for (const auto& [stage, v] : stages) e.stageMedian_ms[stage] = quantile(v, 0.5);
  e.photometric = photometricOf(t, e.frames);
  e.backLight = measureBackLight(e);
  return e;
}

std::string sessionMarkdown(const SessionEvaluation& e, const std::string& command) {
  const std::string by = "\n_made by `" + command + "`_\n\n";
  std::string md;
  md += "## Session " + (e.scenario.empty() ? std::string("(no scenario)") : e.scenario) +
        (e.utc.empty() ? "" : ", first frame " + e.utc) + "\n\n";
  md += "Frames: front " + std::to_string(e.frontLines - e.unmatchedFront) + " logged of " +
        std::to_string(e.frontRows) + " (" + std::to_string(e.droppedFront) + " dropped), back " +
        std::to_string(e.backLines - e.unmatchedBack) + " of " + std::to_string(e.backRows) + " (" +
        std::to_string(e.droppedBack) + " dropped); log lines without a truth frame: front " +
        std::to_string(e.unmatchedFront) + ", back " + std::to_string(e.unmatchedBack) +
        (e.duplicates ? "; " + std::to_string(e.duplicates) + " repeated lines (the first read)" : "") +
        (e.skippedLines ? "; lines of another kind skipped: " + std::to_string(e.skippedLines) : "") + "\n";

  md += "\n### The unit's light in the world (true orientation), degrees\n\n";
  md +=
      "| segment | frames | n | median | p90 | azimuth median | elevation median | face only median | daemon ENU "
      "median |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : e.segments) md += segmentRow(s);
  md += segmentRow(e.clear);
  md += "\nclear = sun visible and face in view: the face found on " + pct(e.clearFaceFound) +
        " of the logged frames, the unit reporting a sun on " + pct(e.clearSunReported) +
        ". n = frames with unit_sun.state \"sun\"; azimuth clockwise positive, estimate − truth. face only = the "
        "strongest face light through the front mount; daemon ENU = unit_sun.enu (the AHRS heading included).\n" +
        by;

  md +=
      "### Change latencies\n\n| event | t (s) | latency | held (s) | held light error (deg) "
      "|\n|---|---|---|---|---|\n";
  for (const auto& c : e.changes)
    md += "| " + c.event + " | " + fmt("%.3f", c.t_s) + " | " + latencyText(c) + " | " +
          (c.held_s ? fmt("%.3f", *c.held_s) + (c.heldToWindowEnd ? " (to the next event)" : "") : "") + " | " +
          (c.held_s ? cell(c.heldError_deg) : "") + " |\n";
  if (e.changes.empty()) md += "| (no events) | | | | |\n";
  md +=
      "\nlatency = first front line at or after the event showing the change (sky: unit_sun.state; face: `face`); "
      "never = not before the next event.\n" +
      by;

  md += "### The drawn sun and the marker\n\n| measure | n | median | p90 | max |\n|---|---|---|---|---|\n";
  auto row = [&](const char* name, const ErrorStats& s) {
    md += std::string("| ") + name + " | " + std::to_string(s.n) + " | " + cell(s.median) + " | " + cell(s.p90) +
          " | " + cell(s.max) + " |\n";
  };
  row("drawn vs true sun (deg)", e.drawnVsTruth);
  row("drawn vs reported sun (deg)", e.drawnVsReported);
  row("marker position error (% of distance)", e.markerPos_pct);
  row("marker rotation error (deg)", e.markerRot_deg);
  md += "\nmarker found on " + std::to_string(e.markerFound) + " back frames; in view on " +
        std::to_string(e.markerInView) + " (found on " + std::to_string(e.markerFoundInView) + " of those); " +
        std::to_string(e.presented) + " back frames presented" +
        (e.drawnFiles ? ", " + std::to_string(*e.drawnFiles) + " drawn images in --drawn" : "") + ".\n" + by;

  {
    const PhotometricResult& p = e.photometric;
    md += "### Photometric: the sun's illuminance, stops (log2 estimate / truth)\n\n";
    if (!p.truthHasLux) {
      md += "not measured: the truth has no sun_lux (a session made before facelight-sim's format 4)\n" + by;
    } else {
      md +=
          "| segment | frames | n | signed median | |err| median | |err| p90 | unknown | no direct light | clipped | "
          "covered: vs clear sun |\n|---|---|---|---|---|---|---|---|---|---|\n";
      auto prow = [&](const PhotometricSegment& s) {
        md += "| " + s.name + " | " + std::to_string(s.frames) + " | " + std::to_string(s.n) + " | " +
              cell(s.signedMedian_stops) + " | " + cell(s.absMedian_stops) + " | " + cell(s.absP90_stops) + " | " +
              std::to_string(s.unknown) + " | " + std::to_string(s.noDirect) + " | " + std::to_string(s.clipped) +
              " | " + cell(s.vsClearSunMedian_stops) + " |\n";
      };
      for (const auto& s : p.segments) prow(s);
      prow(p.clear);
      md +=
          "\nclear = sun visible, face in view (goal: |err| median ≤ 0.5 stop); clipped = the face's samples more "
          "than 5 % saturated (sun_lux_clipped: a lower bound, not counted in n). Motion segments hold their clear "
          "frames; cloud/shade (the sun covered) compare the unit's sun_lux with the clear sun's. The ephemeris's "
          "IES clear sky against the rendered sun: " +
          cell(p.iesVsTruth_stops) + " stops." +
          (p.unknownWhy.empty() ? std::string() : " Absolute light unknown: " + p.unknownWhy + ".") + "\n" + by;
    }
  }
  {
    const PhotometricResult& p = e.photometric;
    md += "### Photometric: the light's colour, mired (1e6/K; estimate − truth, + warmer)\n\n";
    if (!p.truthHasCct) {
      md += "not measured: the truth has no sun_cct_K (a grey front camera: facelight-sim before format 6)\n" + by;
    } else {
      md +=
          "| segment | n | sun: signed median | sun: |err| p90 | ambient: signed median | ambient: |err| p90 | "
          "sun − ambient: signed median | sun − ambient: |err| p90 | stated 1-σ (sun) |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
      auto crow = [&](const PhotometricSegment& s) {
        md += "| " + s.name + " | " + std::to_string(s.nCct) + " | " + cell(s.sunCctSignedMedian_mired, "%.1f") +
              " | " + cell(s.sunCctAbsP90_mired, "%.1f") + " | " + cell(s.ambientCctSignedMedian_mired, "%.1f") +
              " | " + cell(s.ambientCctAbsP90_mired, "%.1f") + " | " + cell(s.differenceSignedMedian_mired, "%.1f") +
              " | " + cell(s.differenceAbsP90_mired, "%.1f") + " | " + cell(s.sunCctSigmaMedian_mired, "%.1f") + " |\n";
      };
      for (const auto& s : p.segments)
        if (s.nCct) crow(s);
      crow(p.clear);
      md +=
          "\nThe front camera's face in colour, the frame's white balance undone and the skin-colour prior's mean "
          "taken out (docs/photometry.md §13). 10 mired is about 300 K at 5500 K; the sun and a clear sky differ by "
          "~80–100 mired." +
          (p.colourUnknownWhy.empty() ? std::string() : " Colour unknown: " + p.colourUnknownWhy + ".") + "\n" + by;
    }
  }
  {
    const CardResult& c = e.cards;
    md += "### Photometric: the virtual grey card against the real one, and the drawn light\n\n";
    if (c.frames.empty()) {
      md += "Grey cards not measured: " + (c.note.empty() ? std::string("no --drawn images") : c.note) + ".\n";
    } else {
      md += "| measure | n | signed median | |err| median | |err| p90 | goal |\n|---|---|---|---|---|---|\n";
      md += "| card exposure (stops, log2 virtual/real) | " + std::to_string(c.frames.size()) + " | " +
            cell(c.exposureSignedMedian_stops) + " | " + cell(c.exposureAbsMedian_stops) + " | " +
            cell(c.exposureAbsP90_stops) + " | ≤ 0.33 median |\n";
      md += "| card colour (ΔE2000) | " + std::to_string(c.frames.size()) + " | " + cell(c.deltaEMedian) + " | " +
            cell(c.deltaEMedian) + " | " + cell(c.deltaEP90) + " | ≤ 5 median |\n";
    }
    const BackLightResult& b = e.backLight;
    md += std::string(
              c.frames.empty()
                  ? "\n| measure | n | signed median | |err| median | |err| p90 | goal |\n|---|---|---|---|---|---|\n"
                  : "") +
          "| shadow ratio (drawn − true) | " + std::to_string(b.n) + " | " + cell(b.shadowRatioSignedMedian, "%.3f") +
          " | " + cell(b.shadowRatioAbsMedian, "%.3f") + " | " + cell(b.shadowRatioAbsP90, "%.3f") + " | – |\n";
    md += "| drawn sun (stops, log2 drawn/true lux) | " + std::to_string(b.sunN) + " | " +
          cell(b.sunLuxSignedMedian_stops) + " | – | " + cell(b.sunLuxAbsP90_stops) + " | – |\n";
    md += "| marker's ground light (stops) | " + std::to_string(b.groundN) + " | " +
          cell(b.groundLuxSignedMedian_stops) + " | – | " + cell(b.groundLuxAbsP90_stops) + " | – |\n";
    md += "\nThe cards' inner halves at the true marker pose in the drawn frames (" +
          std::to_string(c.cameraDisplayFrames) + " of " + std::to_string(c.frames.size()) +
          " drawn through the back camera's own exposure; the real card rendered by the simulator's ray caster). The "
          "shadow ratio is the ground's sky-only over sun-plus-sky light the catcher darkens by; the drawn sun and "
          "the marker's ground light against the truth's illuminance.\n" +
          by;
  }

  md += "### Cost\n\n| measure | n | median | p95 | mean |\n|---|---|---|---|---|\n";
  auto cost = [&](const std::string& name, const CostStats& s) {
    md += "| " + name + " | " + std::to_string(s.n) + " | " + cell(s.median) + " | " + cell(s.p95) + " | " +
          cell(s.mean) + " |\n";
  };
  cost("front CPU per frame (ms, sum of timings_ms)", e.frontCpu);
  cost("back per frame (ms)", e.backCpu);
  cost("back latency, stamp to presented (ms)", e.latency);
  if (!e.stageMedian_ms.empty()) {
    md += "\nfront stages (median ms):";
    for (const auto& [stage, v] : e.stageMedian_ms) md += " " + stage + " " + cell(v) + ";";
    md.back() = '\n';
  }
  md += by;
  return md;
}

nlohmann::json sessionJson(const SessionEvaluation& e) {
  json j;
  j["scenario"] = e.scenario;
  j["utc"] = e.utc;
  j["site"] = e.site;
  auto seg = [](const SegmentResult& s) {
    return json{{"name", s.name},
                {"frames", s.frames},
                {"n", s.world.n},
                {"median_deg", num(s.world.median)},
                {"p90_deg", num(s.world.p90)},
                {"azimuth_median_deg", num(s.azimuthMedian_deg)},
                {"elevation_median_deg", num(s.elevationMedian_deg)},
                {"face_only_median_deg", num(s.faceOnly.median)},
                {"daemon_enu_median_deg", num(s.daemonEnu.median)}};
  };
  j["segments"] = json::array();
  for (const auto& s : e.segments) j["segments"].push_back(seg(s));
  j["clear"] = seg(e.clear);
  j["clear"].erase("name");
  j["clear"]["face_found"] = num(e.clearFaceFound);
  j["clear"]["sun_reported"] = num(e.clearSunReported);
  j["changes"] = json::array();
  for (const auto& c : e.changes) {
    json cj{{"event", c.event}, {"t_s", c.t_s}, {"latency_s", c.latency_s ? json(*c.latency_s) : json(nullptr)}};
    if (!c.note.empty()) cj["note"] = c.note;
    if (c.held_s) {
      cj["held_s"] = *c.held_s;
      cj["held_to_window_end"] = c.heldToWindowEnd;
      cj["held_frames"] = c.heldFrames;
      cj["held_error_deg"] = num(c.heldError_deg);
    }
    j["changes"].push_back(std::move(cj));
  }
  j["drawn_vs_reported_deg"] = {
      {"n", e.drawnVsReported.n}, {"median", num(e.drawnVsReported.median)}, {"max", num(e.drawnVsReported.max)}};
  j["drawn_vs_truth_deg"] = {{"n", e.drawnVsTruth.n},
                             {"median", num(e.drawnVsTruth.median)},
                             {"p90", num(e.drawnVsTruth.p90)},
                             {"max", num(e.drawnVsTruth.max)}};
  j["marker"] = {{"position_err_pct_median", num(e.markerPos_pct.median)},
                 {"position_err_pct_p90", num(e.markerPos_pct.p90)},
                 {"rotation_err_deg_median", num(e.markerRot_deg.median)},
                 {"rotation_err_deg_p90", num(e.markerRot_deg.p90)},
                 {"found", e.markerFound},
                 {"in_view", e.markerInView},
                 {"found_in_view", e.markerFoundInView}};
  j["latency_ms"] = {{"n", e.latency.n}, {"p50", num(e.latency.median)}, {"p95", num(e.latency.p95)}};
  j["dropped"] = {{"front", e.droppedFront}, {"back", e.droppedBack}};
  j["unmatched"] = {{"front", e.unmatchedFront}, {"back", e.unmatchedBack}};
  j["frames"] = {{"front", e.frontRows}, {"back", e.backRows}};
  j["cpu_ms_per_frame"] = {{"front", num(e.frontCpu.mean)}, {"back", num(e.backCpu.mean)}};
  json stages = json::object();
  for (const auto& [stage, v] : e.stageMedian_ms) stages[stage] = num(v);
  j["cpu_ms"] = {{"front", {{"median", num(e.frontCpu.median)}, {"p95", num(e.frontCpu.p95)}, {"stages", stages}}},
                 {"back", {{"median", num(e.backCpu.median)}, {"p95", num(e.backCpu.p95)}}}};
  if (e.drawnFiles) j["drawn_files"] = *e.drawnFiles;
  {
    const PhotometricResult& p = e.photometric;
    auto pseg = [](const PhotometricSegment& s) {
      return json{{"name", s.name},
                  {"frames", s.frames},
                  {"n", s.n},
                  {"sun_lux_err_stops_median", num(s.signedMedian_stops)},
                  {"sun_lux_abs_err_stops_median", num(s.absMedian_stops)},
                  {"sun_lux_err_stops_p90", num(s.absP90_stops)},
                  {"unknown", s.unknown},
                  {"no_direct", s.noDirect},
                  {"clipped", s.clipped},
                  {"covered_sun_lux_vs_clear_stops_median", num(s.vsClearSunMedian_stops)},
                  {"cct_n", s.nCct},
                  {"sun_cct_err_mired_median", num(s.sunCctSignedMedian_mired)},
                  {"sun_cct_err_mired_p90", num(s.sunCctAbsP90_mired)},
                  {"ambient_cct_err_mired_median", num(s.ambientCctSignedMedian_mired)},
                  {"ambient_cct_err_mired_p90", num(s.ambientCctAbsP90_mired)},
                  {"sun_minus_ambient_err_mired_median", num(s.differenceSignedMedian_mired)},
                  {"sun_minus_ambient_err_mired_p90", num(s.differenceAbsP90_mired)},
                  {"sun_cct_sigma_mired_median", num(s.sunCctSigmaMedian_mired)}};
    };
    json pj = pseg(p.clear);
    pj.erase("name");
    pj["truth_has_lux"] = p.truthHasLux;
    pj["truth_has_cct"] = p.truthHasCct;
    if (!p.colourUnknownWhy.empty()) pj["colour_unknown"] = p.colourUnknownWhy;
    if (!p.unknownWhy.empty()) pj["absolute_light_unknown"] = p.unknownWhy;
    pj["ies_clear_sky_vs_truth_stops"] = num(p.iesVsTruth_stops);
    pj["segments"] = json::array();
    for (const auto& s : p.segments) pj["segments"].push_back(pseg(s));
    const CardResult& c = e.cards;
    pj["card_frames"] = c.frames.size();
    pj["card_camera_display_frames"] = c.cameraDisplayFrames;
    pj["card_exposure_err_stops_median"] = num(c.exposureSignedMedian_stops);
    pj["card_exposure_abs_err_stops_median"] = num(c.exposureAbsMedian_stops);
    pj["card_exposure_err_stops_p90"] = num(c.exposureAbsP90_stops);
    pj["card_deltaE_median"] = num(c.deltaEMedian);
    pj["card_deltaE_p90"] = num(c.deltaEP90);
    if (c.frames.empty()) pj["card_not_measured"] = c.note.empty() ? "no --drawn images" : c.note;
    const BackLightResult& b = e.backLight;
    pj["shadow_ratio_err_median"] = num(b.shadowRatioSignedMedian);
    pj["shadow_ratio_abs_err_median"] = num(b.shadowRatioAbsMedian);
    pj["shadow_ratio_abs_err_p90"] = num(b.shadowRatioAbsP90);
    pj["drawn_sun_lux_err_stops_median"] = num(b.sunLuxSignedMedian_stops);
    pj["drawn_sun_lux_err_stops_p90"] = num(b.sunLuxAbsP90_stops);
    pj["ground_lux_err_stops_median"] = num(b.groundLuxSignedMedian_stops);
    pj["ground_lux_err_stops_p90"] = num(b.groundLuxAbsP90_stops);
    j["photometric"] = std::move(pj);
  }
  return j;
}

std::string sessionPerFrameCsv(const SessionEvaluation& e) {
  std::string out =
      "stream,sequence,stamp_ns,t_s,motion,weather,face_in_view,sun_visible,logged,face,state,source,world_err_deg,"
      "azimuth_err_deg,elevation_err_deg,face_only_err_deg,daemon_enu_err_deg,cpu_ms,marker_found,marker_pos_err_pct,"
      "marker_rot_err_deg,sun_lit,drawn_vs_truth_deg,drawn_vs_reported_deg,ms,latency_ms\n";
  auto v = [](double x) { return std::isfinite(x) ? fmt("%.4f", x) : std::string(); };
  for (const FrameResult& f : e.frames) {
    const TruthRow& r = *f.truth;
    const bool front = r.stream == Stream::Front, logged = f.log != nullptr;
    out += std::string(front ? "front" : "back") + "," + std::to_string(r.sequence) + "," + std::to_string(r.stamp_ns) +
           "," + fmt("%.6f", r.t_s) + "," + r.motion + "," + r.weather + "," + (r.faceInView ? "1" : "0") + "," +
           (r.sunVisible ? "1" : "0") + "," + (logged ? "1" : "0") + ",";
    if (front && logged)
      out += std::string(f.face ? "1" : "0") + "," + f.state + "," + f.source + ",";
    else
      out += ",,,";
    out += v(f.world_deg) + "," + v(f.azimuth_deg) + "," + v(f.elevation_deg) + "," + v(f.faceOnly_deg) + "," +
           v(f.daemonEnu_deg) + "," + v(f.cpu_ms) + ",";
    out += !front && logged ? std::string(f.markerFound ? "1" : "0") : std::string();
    out += "," + v(f.markerPos_pct) + "," + v(f.markerRot_deg) + ",";
    out += !front && logged ? std::string(f.sunLit ? "1" : "0") : std::string();
    out += "," + v(f.drawnVsTruth_deg) + "," + v(f.drawnVsReported_deg) + "," + v(f.ms) + "," + v(f.latency_ms) + "\n";
  }
  return out;
}

bool writeWorldErrorPlot(const SessionEvaluation& e, const SessionTruth& truth, const std::filesystem::path& png) {
  const int W = 1100, H = 520, L = 60, R = 170, T = 40, B = 50;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double t0 = truth.rows.front().t_s, t1 = truth.rows.back().t_s;
  if (t1 <= t0) t1 = t0 + 1;
  // The y range: the world error's p98 and the signed errors' (clipped at the edges), at least ±5°.
  std::vector<double> mags;
  for (const auto& f : e.frames)
    for (double v : {f.world_deg, f.azimuth_deg, f.elevation_deg})
      if (std::isfinite(v)) mags.push_back(std::abs(v));
  const double ymax = std::max(5.0, std::ceil(quantile(mags, 0.98) / 5.0) * 5.0);
  const double ymin = -ymax;
  auto X = [&](double t) {
    return L + static_cast<int>(std::lround(std::clamp((t - t0) / (t1 - t0), 0.0, 1.0) * (W - L - R)));
  };
  auto Y = [&](double v) {
    v = std::clamp(v, ymin, ymax);
    return H - B - static_cast<int>(std::lround((v - ymin) / (ymax - ymin) * (H - T - B)));
  };
  // Shading: the weather (truth.json's segments, else the rows' runs) and face-lost (the rows' runs).
  const cv::Scalar cloudColour(225, 215, 205), shadeColour(205, 230, 205), nightColour(200, 200, 200),
      lostColour(215, 215, 250);
  auto colourOf = [&](const std::string& w) {
    return w == "cloud" ? cloudColour : w == "shade" ? shadeColour : nightColour;
  };
  std::vector<TimeSegment> weather = truth.weather;
  std::vector<TimeSegment> lost;
  auto runs = [&](auto inside, auto nameOf, std::vector<TimeSegment>& out) {
    const TruthRow* start = nullptr;
    const TruthRow* last = nullptr;
    for (const auto& r : truth.rows) {
      if (r.stream != Stream::Front) continue;
      if (start && (!inside(r) || nameOf(r) != nameOf(*start))) {
        out.push_back({nameOf(*start), start->t_s, r.t_s});
        start = nullptr;
      }
      if (!start && inside(r)) start = &r;
      last = &r;
    }
    if (start && last) out.push_back({nameOf(*start), start->t_s, last->t_s});
  };
  if (weather.empty())
    runs([](const TruthRow& r) { return r.weather != "clear"; }, [](const TruthRow& r) { return r.weather; }, weather);
  runs([](const TruthRow& r) { return !r.faceInView; }, [](const TruthRow&) { return std::string("face-lost"); }, lost);
  for (const auto& s : weather)
    if (s.name != "clear") cv::rectangle(img, {X(s.start_s), T}, {X(s.end_s), H - B}, colourOf(s.name), cv::FILLED);
  // face-lost: a hatched band along the top and bottom thirds, so it shows over the weather.
  for (const auto& s : lost) {
    cv::Mat band = img(cv::Rect(cv::Point(X(s.start_s), T), cv::Point(std::max(X(s.end_s), X(s.start_s) + 1), H - B)));
    for (int x = -band.rows; x < band.cols; x += 8) cv::line(band, {x, band.rows}, {x + band.rows, 0}, lostColour, 2);
  }
  cv::rectangle(img, {L, T}, {W - R, H - B}, cv::Scalar(0, 0, 0), 1);
  const double step = ymax > 40 ? 20 : ymax > 20 ? 10 : ymax > 10 ? 5 : 1;
  for (double v = ymin; v <= ymax + 1e-9; v += step) {
    cv::line(img, {L, Y(v)}, {W - R, Y(v)}, v == 0 ? cv::Scalar(120, 120, 120) : cv::Scalar(235, 235, 235), 1);
    cv::putText(img, fmt("%.0f", v), {L - 40, Y(v) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0});
  }
  const double tstep = (t1 - t0) > 120 ? 30 : (t1 - t0) > 30 ? 10 : (t1 - t0) > 10 ? 2 : 1;
  for (double t = std::ceil(t0 / tstep) * tstep; t <= t1 + 1e-9; t += tstep)
    cv::putText(img, fmt("%.0f s", t), {X(t) - 12, H - B + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0});
  cv::putText(img, "unit's sun vs truth (deg) against time" + (e.scenario.empty() ? std::string() : " - " + e.scenario),
              {L, T - 14}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0});
  struct Curve {
    const char* name;
    double FrameResult::*value;
    cv::Scalar colour;
  };
  const Curve curves[] = {{"world error", &FrameResult::world_deg, {0, 0, 0}},
                          {"azimuth error", &FrameResult::azimuth_deg, {200, 80, 0}},
                          {"elevation error", &FrameResult::elevation_deg, {0, 120, 230}}};
  for (const Curve& c : curves) {
    std::optional<cv::Point> prev;
    for (const auto& f : e.frames) {
      if (f.truth->stream != Stream::Front) continue;
      const double v = f.*c.value;
      if (!std::isfinite(v)) {
        prev.reset();  // a gap: the unit reported no sun
        continue;
      }
      const cv::Point p(X(f.truth->t_s), Y(v));
      if (prev)
        cv::line(img, *prev, p, c.colour, 1, cv::LINE_AA);
      else
        cv::circle(img, p, 1, c.colour, cv::FILLED);
      prev = p;
    }
  }
  int ly = T + 16;
  for (const Curve& c : curves) {
    cv::line(img, {W - R + 10, ly - 4}, {W - R + 30, ly - 4}, c.colour, 2);
    cv::putText(img, c.name, {W - R + 36, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.45, c.colour);
    ly += 20;
  }
  for (const auto& [name, colour] : {std::pair{"cloud", cloudColour}, std::pair{"shade", shadeColour},
                                     std::pair{"night", nightColour}, std::pair{"face lost", lostColour}}) {
    cv::rectangle(img, {W - R + 10, ly - 10}, {W - R + 30, ly}, colour, cv::FILLED);
    cv::putText(img, name, {W - R + 36, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0});
    ly += 20;
  }
  return cv::imwrite(png.string(), img);
}

// ---- pictures -------------------------------------------------------------------------------------------------------

namespace {

// Progress on stderr: the bar on a terminal, a line at each quarter otherwise (a log stays short).
class Progress {
 public:
  Progress(std::string label, std::size_t total, bool on)
      : label_(std::move(label)), total_(total), on_(on), tty_(isatty(STDERR_FILENO) == 1) {
    if (on_ && tty_) bar_.emplace(label_, total_);
  }
  void update(std::size_t done) {
    if (!on_) return;
    if (bar_) {
      bar_->update(done);
      return;
    }
    if (total_ == 0) return;
    const std::size_t quarter = done * 4 / total_;
    if (quarter > quarter_ && done < total_) {
      quarter_ = quarter;
      std::fprintf(stderr, "%s: %zu/%zu\n", label_.c_str(), done, total_);
    }
  }

 private:
  std::string label_;
  std::size_t total_;
  bool on_, tty_;
  std::size_t quarter_ = 0;
  std::optional<datasets::ProgressBar> bar_;
};

std::string listOf(const std::vector<std::size_t>& v, std::size_t most = 6) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < most; ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  if (v.size() > most) s += ", ...";
  return s;
}

// The session's recording: DIR/session.flrec, else the folder's first *.flrec by name.
std::optional<std::filesystem::path> recordingIn(const std::filesystem::path& dir) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(dir / "session.flrec", ec)) return dir / "session.flrec";
  std::vector<std::filesystem::path> found;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".flrec") found.push_back(entry.path());
  if (found.empty()) return std::nullopt;
  std::sort(found.begin(), found.end());
  return found.front();
}

void label(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& colour, int thick = 1) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thick, cv::LINE_AA);
}

// A cell with nothing to show: dark, the reason in the middle.
void placeholder(cv::Mat cell, const std::string& why) {
  cell.setTo(cv::Scalar(70, 70, 70));
  int base = 0;
  const cv::Size ts = cv::getTextSize(why, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &base);
  label(cell, why, {std::max(2, (cell.cols - ts.width) / 2), (cell.rows + ts.height) / 2}, 0.5, {230, 230, 230});
}

// The frame of `stream` nearest the middle of each second (seconds since the first truth row).
struct Column {
  int second = 0;
  const FrameResult* front = nullptr;
  const FrameResult* back = nullptr;
};
std::vector<Column> sheetColumns(const SessionEvaluation& e) {
  std::map<int, Column> bySecond;
  if (e.frames.empty()) return {};
  const double t0 = e.frames.front().truth->t_s;
  for (const FrameResult& f : e.frames) {
    const double t = f.truth->t_s - t0;
    const int second = static_cast<int>(std::floor(t + 1e-9));
    Column& c = bySecond[second];
    c.second = second;
    const FrameResult*& slot = f.truth->stream == Stream::Front ? c.front : c.back;
    const double mid = second + 0.5;
    if (!slot || std::abs(t - mid) < std::abs(slot->truth->t_s - t0 - mid)) slot = &f;
  }
  std::vector<Column> out;
  for (const auto& entry : bySecond) out.push_back(entry.second);
  return out;
}

}  // namespace

SheetLayout contactSheetLayout(int columns, int frontWidth, int frontHeight, int backWidth, int backHeight,
                               int maxWidth, int cellWidth) {
  SheetLayout l;
  l.columns = std::max(0, columns);
  l.cellWidth = std::max(1, cellWidth);
  const int most = std::max(1, maxWidth / l.cellWidth);
  l.rows = l.columns == 0 ? 0 : (l.columns + most - 1) / most;
  l.perRow = l.rows == 0 ? 0 : (l.columns + l.rows - 1) / l.rows;
  auto h = [&](int w, int hh) {
    return w > 0 && hh > 0 ? std::max(1, static_cast<int>(std::lround(static_cast<double>(l.cellWidth) * hh / w)))
                           : l.cellWidth * 3 / 4;
  };
  l.frontHeight = h(frontWidth, frontHeight);
  l.backHeight = h(backWidth, backHeight);
  return l;
}

daemon::FrontResult frontResultFromLog(const nlohmann::json& j) {
  daemon::FrontResult r;
  r.faceFound = boolOf(j, "face");
  r.front.valid = boolOf(j, "valid");
  r.front.overcast = boolOf(j, "overcast");
  if (const json* f = member(j, "failure"); f && f->is_string()) r.front.failure = f->get<std::string>();
  if (const json* lights = member(j, "lights"); lights && lights->is_array())
    for (const auto& lj : *lights) {
      const json* c = member(lj, "camera");
      const auto v = c ? vec3(*c) : std::nullopt;
      if (!v) continue;
      DirectionalLight l;
      l.direction = v->normalized();
      auto value = [&](const char* key) {
        const double x = numberOf(lj, key);
        return std::isfinite(x) ? x : 0.0;
      };
      l.intensity = value("intensity");
      l.confidence = value("confidence");
      l.spread = degToRad(value("spread_deg"));
      r.front.lights.push_back(l);
    }
  if (const json* sh = member(j, "ambient_sh"); sh && sh->is_array() && sh->size() == 9)
    for (std::size_t i = 0; i < 9; ++i) {
      const double c = (*sh)[i].is_number() ? (*sh)[i].get<double>() : 0.0;
      for (auto& ch : r.front.ambient.channel) ch[i] = std::isfinite(c) ? c : 0.0;
    }
  if (const json* box = member(j, "face_box");
      box && box->is_array() && box->size() == 4 &&
      std::all_of(box->begin(), box->end(), [](const json& x) { return x.is_number(); })) {
    FaceObservation f;
    f.box = Rect{(*box)[0].get<double>(), (*box)[1].get<double>(), (*box)[2].get<double>(), (*box)[3].get<double>()};
    if (const json* pts = member(j, "landmarks"); pts && pts->is_array())
      for (std::size_t i = 0; i + 1 < pts->size(); i += 2)
        if ((*pts)[i].is_number() && (*pts)[i + 1].is_number())
          f.landmarks.emplace_back((*pts)[i].get<double>(), (*pts)[i + 1].get<double>());
    r.face = std::move(f);
  }
  return r;
}

Result<PictureResult> writeSessionPictures(const SessionEvaluation& e, const SessionTruth& truth, const SessionLog& log,
                                           const PictureOptions& o) {
  using Clock = std::chrono::steady_clock;
  PictureResult res;
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return makeError(o.out.string() + ": " + ec.message());

  // The drawn images by number, and the number of each presented back line (the surfaceless output's count).
  std::map<std::size_t, std::filesystem::path> drawnFiles;
  for (const auto& entry : std::filesystem::directory_iterator(o.drawn, ec))
    if (entry.is_regular_file() && isImage(entry.path()))
      if (auto n = frameNumber(entry.path()))
        if (auto [it, fresh] = drawnFiles.emplace(*n, entry.path()); !fresh && entry.path() < it->second)
          it->second = entry.path();  // two files of one number: the first by name
  if (ec) res.notes.push_back("--drawn " + o.drawn.string() + ": " + ec.message());
  std::map<const LogLine*, std::size_t> drawnIndex;
  std::size_t presented = 0;
  for (const LogLine& l : log.lines)
    if (l.stream == Stream::Back && boolOf(l.j, "presented")) drawnIndex[&l] = presented++;

  const std::vector<Column> columns = sheetColumns(e);
  std::map<std::size_t, const CardFrame*> cardOf;  // the grey-card pairs measured, by truth row
  for (const CardFrame& c : e.cards.frames) cardOf[c.truthIndex] = &c;
  std::map<std::size_t, cv::Mat> sheetBack;  // the drawn images the sheet shows, read once with the video's
  for (const Column& c : columns)
    if (c.back && c.back->log)
      if (auto it = drawnIndex.find(c.back->log); it != drawnIndex.end()) sheetBack[it->second] = cv::Mat();

  // drawn.avi: frames 0..last, a missing or unreadable one repeating the one before.
  const auto v0 = Clock::now();
  std::size_t total = presented;
  if (!drawnFiles.empty()) total = std::max(total, drawnFiles.rbegin()->first + 1);
  {
    std::vector<const TruthRow*> backRows;
    for (const TruthRow& r : truth.rows)
      if (r.stream == Stream::Back) backRows.push_back(&r);
    const double span = backRows.size() > 1 ? backRows.back()->t_s - backRows.front()->t_s : 0.0;
    res.videoFps = span > 0 ? static_cast<double>(backRows.size() - 1) / span : 30.0;
  }
  cv::VideoWriter writer;
  cv::Mat last;
  std::size_t pendingBlack = 0;
  std::vector<std::size_t> missing;
  const std::filesystem::path avi = o.out / "drawn.avi";
  {
    Progress bar("drawn.avi", total, o.progress);
    for (std::size_t k = 0; k < total; ++k) {
      cv::Mat img;
      if (auto it = drawnFiles.find(k); it != drawnFiles.end()) img = cv::imread(it->second.string(), cv::IMREAD_COLOR);
      if (img.empty()) {
        missing.push_back(k);
      } else {
        if (auto s = sheetBack.find(k); s != sheetBack.end()) s->second = img;
        if (!writer.isOpened()) {
          if (!writer.open(avi.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                           res.videoFps, img.size(), true))
            return makeError(avi.string() + ": cannot open an MJPG/AVI writer");
          const cv::Mat black(img.size(), CV_8UC3, cv::Scalar(0, 0, 0));
          for (; pendingBlack > 0; --pendingBlack) {
            writer.write(black);
            ++res.videoFrames;
          }
        }
        if (img.size() != last.size() && !last.empty()) cv::resize(img, img, last.size(), 0, 0, cv::INTER_AREA);
        last = img;
      }
      if (writer.isOpened() && !last.empty()) {
        writer.write(last);
        ++res.videoFrames;
      } else {
        ++pendingBlack;
      }
      bar.update(k + 1);
    }
  }
  if (writer.isOpened()) {
    writer.release();
    res.videoWritten = true;
  }
  res.drawnMissing = missing.size();
  if (!missing.empty())
    res.notes.push_back(std::to_string(missing.size()) + " of " + std::to_string(total) + " drawn frames have no " +
                        "readable image in " + o.drawn.string() + " (frame " + listOf(missing) + ")" +
                        (res.videoWritten ? "; drawn.avi repeats the frame before each" : ""));
  if (total > 0 && !res.videoWritten) res.notes.push_back("no drawn image could be read: drawn.avi not written");
  if (drawnFiles.size() > presented)
    res.notes.push_back(std::to_string(drawnFiles.size()) + " drawn images for " + std::to_string(presented) +
                        " presented back lines");
  res.videoSeconds = std::chrono::duration<double>(Clock::now() - v0).count();

  // The front frames the sheet shows, from the recording.
  const auto s0 = Clock::now();
  std::set<std::int64_t> wantFront;
  for (const Column& c : columns)
    if (c.front) wantFront.insert(c.front->truth->stamp_ns);
  std::map<std::int64_t, cv::Mat> fronts;  // gray, full size
  std::shared_ptr<const drivers::recording::RecordingReader> reader;
  if (auto path = recordingIn(o.session); !path) {
    res.notes.push_back("no recording in " + o.session.string() + ": the front frames are not shown");
  } else if (auto r = drivers::recording::RecordingReader::open(path->string()); !r) {
    res.notes.push_back("the recording: " + r.error().message + ": the front frames are not shown");
  } else {
    reader = *r;
    for (const auto& ref : reader->records()) {
      if (ref.type != drivers::recording::RecordType::Frame) continue;
      auto f = reader->frame(ref);
      if (!f || f->info.stream != "front" || !wantFront.count(f->info.stamp.sinceEpoch.count())) continue;
      const auto& plane = f->planes.front();
      cv::Mat gray;
      if (drivers::isCompressed(f->info.format.fourcc)) {
        gray =
            cv::imdecode(cv::Mat(1, static_cast<int>(plane.size()), CV_8UC1, const_cast<std::uint8_t*>(plane.data())),
                         cv::IMREAD_GRAYSCALE);
      } else if (auto pf = drivers::pixelFormatOf(f->info.format.fourcc)) {
        const ImageView view{plane.data(), f->info.format.width, f->info.format.height,
                             f->info.format.planes.front().stride, *pf};
        cv::Mat scratch;
        if (auto g = face::grayView(view, scratch)) gray = g->clone();
      }
      if (!gray.empty()) fronts[f->info.stamp.sinceEpoch.count()] = std::move(gray);
    }
  }

  // The layout: the sources' sizes (the first front frame, the first drawn image), else the cameras'.
  cv::Size frontSize(640, 480), backSize(640, 360);
  if (!fronts.empty()) frontSize = fronts.begin()->second.size();
  if (!last.empty()) backSize = last.size();  // the drawn stream's size (the video's)
  const SheetLayout L = contactSheetLayout(static_cast<int>(columns.size()), frontSize.width, frontSize.height,
                                           backSize.width, backSize.height);
  res.layout = L;
  if (columns.empty()) return res;
  cv::Mat sheet(L.height(), L.width(), CV_8UC3, cv::Scalar(255, 255, 255));
  {
    std::string title = "field session " + (truth.scenario.empty() ? std::string("(no scenario)") : truth.scenario) +
                        (truth.utc.empty() ? "" : ", " + truth.utc) + ": one column per second";
    label(sheet, title, {8, 17}, 0.5, {0, 0, 0});
    label(sheet,
          "top: the front frame as the estimator saw it (box, landmarks, the lit ball); middle: the back frame as "
          "drawn; bottom: truth and the unit's world error",
          {8, 34}, 0.42, {60, 60, 60});
  }
  std::vector<std::size_t> frontMissing, backMissing;
  Progress bar("contact sheet", columns.size(), o.progress);
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const Column& c = columns[i];
    const int row = static_cast<int>(i) / L.perRow, col = static_cast<int>(i) % L.perRow;
    const int x = col * L.cellWidth, y = L.headerHeight + row * (L.frontHeight + L.backHeight + L.captionHeight);
    cv::Mat frontCell = sheet(cv::Rect(x, y, L.cellWidth, L.frontHeight));
    cv::Mat backCell = sheet(cv::Rect(x, y + L.frontHeight, L.cellWidth, L.backHeight));
    cv::Mat caption = sheet(cv::Rect(x, y + L.frontHeight + L.backHeight, L.cellWidth, L.captionHeight));
    std::vector<std::string> flags;
    bool noDrawn = false;

    // The front frame, scaled to the column, and the snapshot drawn on it with the face scaled alike.
    const auto fit = c.front ? fronts.find(c.front->truth->stamp_ns) : fronts.end();
    if (!c.front) {
      placeholder(frontCell, "no front frame");
    } else if (fit == fronts.end()) {
      placeholder(frontCell, reader ? "not in the recording" : "no recording");
      frontMissing.push_back(static_cast<std::size_t>(c.second));
    } else {
      cv::Mat small;
      cv::resize(fit->second, small, frontCell.size(), 0, 0, cv::INTER_AREA);
      if (c.front->log) {
        daemon::FrontResult r = frontResultFromLog(c.front->log->j);
        const double sx = static_cast<double>(small.cols) / fit->second.cols,
                     sy = static_cast<double>(small.rows) / fit->second.rows;
        if (r.face) {
          r.face->box = Rect{r.face->box.x * sx, r.face->box.y * sy, r.face->box.width * sx, r.face->box.height * sy};
          for (Vec2& p : r.face->landmarks) p = Vec2(p.x() * sx, p.y() * sy);
        }
        const ImageView view{small.data, small.cols, small.rows, small.step[0], PixelFormat::Gray8};
        if (auto drawn = daemon::drawFrontSnapshot(view, r); drawn && drawn->size() == frontCell.size())
          drawn->copyTo(frontCell);
        else
          cv::cvtColor(small, frontCell, cv::COLOR_GRAY2BGR);
      } else {
        cv::cvtColor(small, frontCell, cv::COLOR_GRAY2BGR);
        label(frontCell, "not logged", {6, frontCell.rows - 8}, 0.5, {0, 0, 255});
      }
    }

    // The back frame as drawn.
    if (!c.back) {
      placeholder(backCell, "no back frame");
    } else if (!c.back->log) {
      placeholder(backCell, "back frame not logged");
    } else if (auto it = drawnIndex.find(c.back->log); it == drawnIndex.end()) {
      placeholder(backCell, "not presented");
    } else if (const cv::Mat& img = sheetBack[it->second]; img.empty()) {
      placeholder(backCell, "no drawn image");
      backMissing.push_back(static_cast<std::size_t>(c.second));
      noDrawn = true;
    } else {
      cv::resize(img, backCell, backCell.size(), 0, 0, cv::INTER_AREA);
      // The grey-card pair measured on this frame (facelight-eval's card rows): the real card's patch in green, the
      // virtual one's in magenta, the pair's exposure and colour error over them.
      const auto k = static_cast<std::size_t>(c.back->truth - truth.rows.data());
      if (const auto card = cardOf.find(k); card != cardOf.end()) {
        const double sx = static_cast<double>(backCell.cols) / img.cols,
                     sy = static_cast<double>(backCell.rows) / img.rows;
        auto outline = [&](const std::vector<Vec2>& poly, const cv::Scalar& colour) {
          std::vector<cv::Point> pts;
          for (const Vec2& p : poly)
            pts.emplace_back(static_cast<int>(std::lround(p.x() * sx)), static_cast<int>(std::lround(p.y() * sy)));
          cv::polylines(backCell, pts, true, colour, 1, cv::LINE_AA);
        };
        outline(card->second->realPatch_px, {0, 200, 0});
        outline(card->second->virtualPatch_px, {200, 0, 200});
        label(backCell,
              "card " + fmt("%+.2f", card->second->exposureErr_stops) + " st, dE " + fmt("%.1f", card->second->deltaE),
              {4, backCell.rows - 6}, 0.4, {255, 255, 255}, 1);
      }
    }

    // The caption: when, what the truth says, what the unit made of it, what went missing.
    caption.setTo(cv::Scalar(245, 245, 245));
    const TruthRow& t = c.front ? *c.front->truth : *c.back->truth;
    label(caption, "t = " + std::to_string(c.second) + " s   " + t.motion + "   " + t.weather, {6, 18}, 0.5, {0, 0, 0},
          1);
    std::string second;
    if (!c.front)
      second = "no front frame";
    else if (!c.front->log)
      second = "front frame not logged";
    else if (std::isfinite(c.front->world_deg))
      second = "world error " + fmt("%.1f", c.front->world_deg) + " deg";
    else
      second = "world error -  (unit: " + c.front->state + ")";
    label(caption, second, {6, 38}, 0.48, {0, 0, 0}, 1);
    if (c.front && !c.front->truth->faceInView)
      flags.push_back(c.front->log && c.front->face ? "face lost (logged as found)" : "face lost");
    else if (c.front && c.front->log && !c.front->face)
      flags.push_back("face not found");
    if (c.back && c.back->log && !c.back->markerFound) flags.push_back("no marker");
    if (c.back && !c.back->log) flags.push_back("back not logged");
    if (noDrawn) flags.push_back("no drawn image");
    std::string third;
    for (const auto& f : flags) third += (third.empty() ? "" : ", ") + f;
    if (!third.empty())
      label(caption, third, {6, 58}, 0.48, {0, 0, 220}, 1);
    else if (c.back && std::isfinite(c.back->drawnVsTruth_deg))
      label(caption, "drawn sun " + fmt("%.1f", c.back->drawnVsTruth_deg) + " deg off", {6, 58}, 0.45, {90, 90, 90});
    else if (c.back && c.back->log && !c.back->sunLit)
      label(caption, "drawn under the overcast sky", {6, 58}, 0.45, {90, 90, 90});
    // Column and row rules.
    cv::line(sheet, {x, y}, {x, y + L.frontHeight + L.backHeight + L.captionHeight - 1}, {255, 255, 255}, 1);
    cv::line(sheet, {x, y + L.frontHeight + L.backHeight}, {x + L.cellWidth - 1, y + L.frontHeight + L.backHeight},
             {200, 200, 200}, 1);
    bar.update(i + 1);
  }
  res.sheetFrontMissing = frontMissing.size();
  res.sheetBackMissing = backMissing.size();
  if (!frontMissing.empty() && reader)
    res.notes.push_back("contact sheet: " + std::to_string(frontMissing.size()) +
                        " front frames not in the recording (second " + listOf(frontMissing) + ")");
  if (!backMissing.empty())
    res.notes.push_back("contact sheet: " + std::to_string(backMissing.size()) +
                        " columns without their drawn image (second " + listOf(backMissing) + ")");
  const std::filesystem::path png = o.out / "contact_sheet.png";
  if (!cv::imwrite(png.string(), sheet)) return makeError(png.string() + ": cannot be written");
  res.sheetWritten = true;
  res.sheetSeconds = std::chrono::duration<double>(Clock::now() - s0).count();
  return res;
}

// ---- the command ----------------------------------------------------------------------------------------------------

CLI::App* addSessionCommand(CLI::App& app, SessionOptions& o) {
  auto* s = app.add_subcommand("session",
                               "a simulated field session (facelight-sim session) against facelightd's --log-json: "
                               "the unit's light, the drawn sun and the marker against the truth, change latencies, "
                               "cost (docs/field-session.md)");
  s->add_option("--session", o.session, "the session folder (truth.csv, truth.json)")->required();
  s->add_option("--log", o.log, "facelightd --log-json of its replay")->required();
  s->add_option("--report", o.report, "folder for report.md, per_frame.csv, world_error.png");
  s->add_option("--json", o.json, "write the summary as JSON");
  s->add_option("--drawn", o.drawn,
                "facelightd's --output surfaceless folder: its images counted; with --report, contact_sheet.png and "
                "drawn.avi");
  return s;
}

int runSession(const SessionOptions& o) {
  auto truth = readSessionTruth(o.session);
  if (!truth) {
    std::fprintf(stderr, "facelight-eval session: %s\n", truth.error().message.c_str());
    return 2;
  }
  auto log = readSessionLog(o.log);
  if (!log) {
    std::fprintf(stderr, "facelight-eval session: %s\n", log.error().message.c_str());
    return 2;
  }
  SessionEvaluation e = evaluateSession(*truth, *log);
  if (!o.drawn.empty()) {
    std::error_code ec;
    std::size_t n = 0;
    for (const auto& entry : std::filesystem::directory_iterator(o.drawn, ec))
      if (entry.is_regular_file() && isImage(entry.path())) ++n;
    if (ec) {
      std::fprintf(stderr, "facelight-eval session: --drawn %s: %s\n", o.drawn.c_str(), ec.message().c_str());
      return 2;
    }
    e.drawnFiles = n;
    auto setup = parseGreyCardSetup(truth->cameras, truth->greyCards,
                                    (std::filesystem::path(o.session) / "truth.json").string());
    if (!setup) {
      std::fprintf(stderr, "facelight-eval session: %s\n", setup.error().message.c_str());
      return 2;
    }
    e.cards = measureGreyCards(*truth, e, *log, *setup, o.drawn);
  }
  std::string command = "facelight-eval session --session " + quoteArg(o.session) + " --log " + quoteArg(o.log);
  if (!o.drawn.empty()) command += " --drawn " + quoteArg(o.drawn);
  const std::string md = sessionMarkdown(e, command);
  std::printf("%s", md.c_str());
  if (!o.json.empty() && !writeFile(o.json, sessionJson(e).dump(2) + "\n")) {
    std::fprintf(stderr, "facelight-eval session: cannot write %s\n", o.json.c_str());
    return 1;
  }
  if (!o.report.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.report, ec);
    const std::filesystem::path dir(o.report);
    // The pictures first: the report says what they hold and what was missing.
    std::string pictures, pictureFiles;
    if (!o.drawn.empty()) {
      PictureOptions po;
      po.session = o.session;
      po.drawn = o.drawn;
      po.out = dir;
      auto p = writeSessionPictures(e, *truth, *log, po);
      if (!p) {
        std::fprintf(stderr, "facelight-eval session: %s\n", p.error().message.c_str());
        return 1;
      }
      for (const auto& n : p->notes) std::fprintf(stderr, "facelight-eval session: %s\n", n.c_str());
      const SheetLayout& L = p->layout;
      if (p->sheetWritten)
        std::fprintf(stderr,
                     "facelight-eval session: contact_sheet.png: %d columns in %d rows of %d, %dx%d px, %.2f s\n",
                     L.columns, L.rows, L.perRow, L.width(), L.height(), p->sheetSeconds);
      if (p->videoWritten)
        std::fprintf(stderr, "facelight-eval session: drawn.avi: %zu frames at %.2f fps, %.2f s\n", p->videoFrames,
                     p->videoFps, p->videoSeconds);
      pictureFiles = std::string(p->sheetWritten ? ",contact_sheet.png" : "") + (p->videoWritten ? ",drawn.avi" : "");
      pictures = "### Pictures\n\n";
      if (p->sheetWritten)
        pictures += "- `contact_sheet.png`: " + std::to_string(L.columns) + " seconds, " + std::to_string(L.rows) +
                    " rows of " + std::to_string(L.perRow) + " columns (" + std::to_string(L.width()) + "x" +
                    std::to_string(L.height()) +
                    " px): the front frame nearest each second's middle as the estimator saw it, the back frame as "
                    "drawn, the truth and the unit's world error\n";
      if (p->videoWritten)
        pictures += "- `drawn.avi`: the drawn back stream, " + std::to_string(p->videoFrames) + " frames at " +
                    fmt("%.2f", p->videoFps) + " fps (MJPG)\n";
      for (const auto& n : p->notes) pictures += "- " + n + "\n";
      pictures += "\n";
    }
    const bool ok = !ec && writeFile(dir / "report.md", "# Field session against its truth\n\n" + md + pictures) &&
                    writeFile(dir / "per_frame.csv", sessionPerFrameCsv(e)) &&
                    writeFile(dir / "grey_cards.csv", greyCardCsv(e.cards, *truth)) &&
                    writeWorldErrorPlot(e, *truth, dir / "world_error.png");
    if (!ok) {
      std::fprintf(stderr, "facelight-eval session: cannot write the report in %s\n", o.report.c_str());
      return 1;
    }
    std::printf("report: %s/{report.md,per_frame.csv,grey_cards.csv,world_error.png%s}\n", o.report.c_str(),
                pictureFiles.c_str());
  }
  return 0;
}

}  // namespace facelight::eval
