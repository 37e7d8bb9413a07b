// facelight-eval session (firmware/eval/session_eval.cpp) on a hand-made field session: 60 front and 60 back frames
// 0.1 s apart, the sun due south at 40° elevation, the device turning about its own x axis (pointing east). The unit's
// device-frame sun is the truth on some frames and the truth turned by exactly 2° about the device's x axis on the
// others: in the world that is the sun turned 2° about east, so 2° of error, all of it elevation (−2°). The statistics,
// latencies and counts below are worked out by hand from that construction.
#include "session_eval.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>

#include "card_eval.hpp"
#include "facelight/daemon/front_path.hpp"
#include "facelight/drivers/recording/writer.hpp"
#include "facelight/photometry/colour.hpp"
#include "facelight/photometry/daylight.hpp"

namespace facelight::eval {
namespace {

using nlohmann::json;

constexpr int kFrames = 60;
constexpr std::int64_t kBase_ns = 1'000'000'000'000;
constexpr std::int64_t kStep_ns = 100'000'000;  // 0.1 s
constexpr std::int64_t kBackOffset_ns = 50'000'000;

const Vec3 kSun = Vec3(0, -std::cos(degToRad(40)), std::sin(degToRad(40)));  // due south, 40° up
// R_device_front of the test's board (a −90° turn about z, not the devkit's default: the mount must be read).
const Mat3 kDeviceFront = (Mat3() << 0, 1, 0, -1, 0, 0, 0, 0, 1).finished();

double tOf(int k, bool back) { return 0.1 * k + (back ? 0.05 : 0.0); }
std::int64_t stampOf(int k, bool back) { return kBase_ns + k * kStep_ns + (back ? kBackOffset_ns : 0); }
// Still for 2 s, then turning at 30°/s about the device's x axis (world east).
Quat qWorldDevice(double t_s) {
  return Quat(Eigen::AngleAxisd(degToRad(10 + 30 * std::max(0.0, t_s - 2.0)), Vec3::UnitX()));
}
const char* motionOf(int k) { return k < 20 ? "still" : k < 50 ? "turning" : "shake"; }
const char* weatherOf(int k) { return k >= 10 && k < 15 ? "cloud" : k >= 52 ? "shade" : "clear"; }
bool faceInView(int k) { return k < 40 || k >= 45; }
// The front frames whose unit sun is 2° off: the odd ones before the shake, and only k = 55 in it.
bool offset(int k) { return k < 50 ? k % 2 == 1 : k == 55; }
std::string unitState(int k) { return k >= 14 && k < 17 ? "overcast" : "sun"; }  // the cloud seen 4 frames late
bool daemonFace(int k) { return k < 41 || k >= 46; }
bool sunLit(int k) { return k < 43 || k >= 48; }
bool markerInView(int k) { return k < 50; }
bool markerFound(int k) { return markerInView(k) && k != 5; }
const Vec3 kMarkerCam(0.1, -0.2, 1.5);
const Quat kMarkerQ = Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));

std::string g(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
json vec(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

std::string truthCsv() {
  std::string s =
      "# facelight-session-truth 1\n"
      "stream,sequence,stamp_ns,t_s,motion,face_in_view,weather,sun_visible,qwd_w,qwd_x,qwd_y,qwd_z,sun_enu_x,"
      "sun_enu_y,sun_enu_z,sun_elevation_deg,sun_azimuth_deg,sun_front_x,sun_front_y,sun_front_z,sun_head_x,"
      "sun_head_y,sun_head_z,lamp_enu_x,lamp_enu_y,lamp_enu_z,lamp_front_x,lamp_front_y,lamp_front_z,qch_w,qch_x,"
      "qch_y,qch_z,marker_cam_x,marker_cam_y,marker_cam_z,qmc_w,qmc_x,qmc_y,qmc_z\n";
  for (int k = 0; k < kFrames; ++k)
    for (bool back : {false, true}) {
      const Quat q = qWorldDevice(tOf(k, back));
      const bool visible = std::string(weatherOf(k)) == "clear";
      s += std::string(back ? "back" : "front") + "," + std::to_string(k) + "," + std::to_string(stampOf(k, back)) +
           "," + g(tOf(k, back)) + "," + motionOf(k) + "," + (faceInView(k) ? "1" : "0") + "," + weatherOf(k) + "," +
           (visible ? "1" : "0") + "," + g(q.w()) + "," + g(q.x()) + "," + g(q.y()) + "," + g(q.z()) + "," +
           g(kSun.x()) + "," + g(kSun.y()) + "," + g(kSun.z()) + ",40,180,,,,,,,,,,,,,,,,,";
      if (back && markerInView(k))
        s += g(kMarkerCam.x()) + "," + g(kMarkerCam.y()) + "," + g(kMarkerCam.z()) + "," + g(kMarkerQ.w()) + "," +
             g(kMarkerQ.x()) + "," + g(kMarkerQ.y()) + "," + g(kMarkerQ.z()) + "\n";
      else
        s += ",,,,,,\n";
    }
  return s;
}

std::string truthJson() {
  json j{{"scenario", "hand-made"},
         {"site", {{"latitude_deg", 52.0}, {"longitude_deg", 13.0}, {"elevation_m", 40.0}}},
         {"utc", "2024-06-21T10:00:00Z"},
         {"segments",
          {{"motion", json::array({{{"name", "still"}, {"start_s", 0.0}, {"end_s", 2.0}},
                                   {{"name", "turning"}, {"start_s", 2.0}, {"end_s", 5.0}},
                                   {{"name", "shake"}, {"start_s", 5.0}, {"end_s", 6.0}}})},
           {"weather", json::array({{{"name", "clear"}, {"start_s", 0.0}, {"end_s", 1.0}},
                                    {{"name", "cloud"}, {"start_s", 1.0}, {"end_s", 1.5}},
                                    {{"name", "clear"}, {"start_s", 1.5}, {"end_s", 5.2}},
                                    {{"name", "shade"}, {"start_s", 5.2}, {"end_s", 6.0}}})}}},
         {"events", json::array({{{"event", "cloud-start"}, {"t_s", 1.0}},
                                 {{"event", "cloud-end"}, {"t_s", 1.5}},
                                 {{"event", "face-lost"}, {"t_s", 4.0}},
                                 {{"event", "face-back"}, {"t_s", 4.5}},
                                 {{"event", "shade-start"}, {"t_s", 5.2}}})},
         {"mounts", {{"front", {{"R", json::array({{0, 1, 0}, {-1, 0, 0}, {0, 0, 1}})}}}}}};
  return j.dump();
}

std::string logText() {
  std::string s;
  for (int k = 0; k < kFrames; ++k) {
    if (k != 30 && k != 31) {  // two front frames dropped
      const Mat3 R_device_world = qWorldDevice(tOf(k, false)).toRotationMatrix().transpose();
      const Vec3 trueDevice = R_device_world * kSun;
      const Vec3 device = offset(k) ? Vec3(Eigen::AngleAxisd(degToRad(2), Vec3::UnitX()) * trueDevice) : trueDevice;
      // The daemon's own ENU: 5° of heading error.
      const Vec3 enu = Eigen::AngleAxisd(degToRad(5), Vec3::UnitZ()) * kSun;
      const Vec3 camera = kDeviceFront.transpose() * trueDevice;  // the face light: the sun exactly
      json j{{"stamp_ns", stampOf(k, false)},
             {"sequence", k},
             {"face", daemonFace(k)},
             {"lights", json::array({{{"camera", vec(-camera)}, {"intensity", 0.2}},
                                     {{"camera", vec(camera)}, {"intensity", 0.9}}})},
             {"timings_ms", {{"detect", k % 2 == 1 ? 2.0 : 1.0}, {"fit", 3.0}}},
             {"unit_sun", {{"state", unitState(k)}, {"device", vec(device)}, {"enu", vec(enu)}, {"source", "face"}}}};
      if (k != 0) j["kind"] = "front";  // the first as an older daemon wrote it: no kind
      s += j.dump() + "\n";
    }
    if (k == 20) continue;  // a back frame dropped
    const Mat3 R_device_world = qWorldDevice(tOf(k, true)).toRotationMatrix().transpose();
    json b{{"kind", "back"},
           {"stamp_ns", stampOf(k, true)},
           {"sequence", k},
           {"marker", markerFound(k)},
           {"sun_lit", sunLit(k)},
           {"presented", true},
           {"ms", 2.0},
           {"latency_ms", 10.0 + k}};
    if (sunLit(k)) b["sun_device"] = vec(R_device_world * kSun);
    if (markerFound(k)) {
      b["marker_cam"] = vec(1.01 * kMarkerCam);  // 1 % of the distance off
      const Quat q = kMarkerQ * Quat(Eigen::AngleAxisd(degToRad(3), Vec3(0, 1, 1).normalized()));
      b["marker_q"] = json::array({q.w(), q.x(), q.y(), q.z()});
    }
    s += b.dump() + "\n";
  }
  // A line for no truth frame, which must not count, and a line of another kind.
  s += json{{"kind", "front"}, {"stamp_ns", 7}, {"face", true}, {"timings_ms", {{"detect", 100.0}}}}.dump() + "\n";
  s += "{\"kind\":\"status\",\"uptime_s\":3}\n";
  return s;
}

struct Fixture {
  SessionTruth truth;
  SessionLog log;
};
Fixture parsed() {
  auto t = parseSessionTruth(truthCsv(), truthJson());
  EXPECT_TRUE(t) << (t ? "" : t.error().message);
  auto l = parseSessionLog(logText(), "log.jsonl");
  EXPECT_TRUE(l) << (l ? "" : l.error().message);
  return {std::move(*t), std::move(*l)};
}

const SegmentResult& segment(const SessionEvaluation& e, const std::string& name) {
  for (const auto& s : e.segments)
    if (s.name == name) return s;
  ADD_FAILURE() << "no segment " << name;
  static const SegmentResult none;
  return none;
}
const ChangeResult& change(const SessionEvaluation& e, const std::string& name) {
  for (const auto& c : e.changes)
    if (c.event == name) return c;
  ADD_FAILURE() << "no change " << name;
  static const ChangeResult none;
  return none;
}
const FrameResult& frame(const SessionEvaluation& e, Stream s, int k) {
  for (const auto& f : e.frames)
    if (f.truth->stream == s && f.truth->sequence == k) return f;
  ADD_FAILURE() << "no frame " << k;
  static const FrameResult none;
  return none;
}

constexpr double kTol = 1e-9;

TEST(SessionEval, WorldErrorPerSegmentMatchesTheHandCount) {
  const Fixture fx = parsed();
  const SessionEvaluation e = evaluateSession(fx.truth, fx.log);
  // still, k 0..19: state sun but k 14..16 → 17 errors, 9 odd (2°) and 8 even (0°): median v[8] = 2.
  const auto& still = segment(e, "still");
  EXPECT_EQ(still.frames, 20u);
  EXPECT_EQ(still.world.n, 17u);
  EXPECT_NEAR(still.world.median, 2.0, kTol);
  EXPECT_NEAR(still.world.p90, 2.0, kTol);
  EXPECT_NEAR(still.elevationMedian_deg, -2.0, kTol);
  EXPECT_NEAR(still.azimuthMedian_deg, 0.0, kTol);
  // turning, k 20..49 without the dropped 30 and 31: 14 odd, 14 even → median (0 + 2) / 2 = 1.
  const auto& turning = segment(e, "turning");
  EXPECT_EQ(turning.frames, 28u);
  EXPECT_EQ(turning.world.n, 28u);
  EXPECT_NEAR(turning.world.median, 1.0, kTol);
  EXPECT_NEAR(turning.world.p90, 2.0, kTol);
  EXPECT_NEAR(turning.elevationMedian_deg, -1.0, kTol);
  // shake, k 50..59: only k = 55 off → nine 0° and one 2°: median 0, p90 at 8.1 → 0.1 · 2 = 0.2.
  const auto& shake = segment(e, "shake");
  EXPECT_EQ(shake.world.n, 10u);
  EXPECT_NEAR(shake.world.median, 0.0, kTol);
  EXPECT_NEAR(shake.world.p90, 0.2, kTol);
  // shade, k 52..59: seven 0°, one 2° → p90 at 6.3 → 0.6.
  const auto& shade = segment(e, "shade");
  EXPECT_EQ(shade.world.n, 8u);
  EXPECT_NEAR(shade.world.p90, 0.6, kTol);
  // cloud, k 10..14: k 14 overcast → 0, 2, 0, 2: median 1.
  const auto& cloud = segment(e, "cloud");
  EXPECT_EQ(cloud.frames, 5u);
  EXPECT_EQ(cloud.world.n, 4u);
  EXPECT_NEAR(cloud.world.median, 1.0, kTol);
  // face-lost, k 40..44: 0, 2, 0, 2, 0 → median 0, p90 at 3.6 → 2.
  const auto& lost = segment(e, "face-lost");
  EXPECT_EQ(lost.world.n, 5u);
  EXPECT_NEAR(lost.world.median, 0.0, kTol);
  EXPECT_NEAR(lost.world.p90, 2.0, kTol);
  // The segments in order: motion as it appears, then face-lost, then the weather.
  ASSERT_EQ(e.segments.size(), 6u);
  EXPECT_EQ(e.segments[0].name, "still");
  EXPECT_EQ(e.segments[3].name, "face-lost");
  // clear: 38 frames with an error (k 0..9, 17..29, 32..39, 45..51), 19 of them off → median 1, p90 2.
  EXPECT_EQ(e.clear.frames, 40u);
  EXPECT_EQ(e.clear.world.n, 38u);
  EXPECT_NEAR(e.clear.world.median, 1.0, kTol);
  EXPECT_NEAR(e.clear.world.p90, 2.0, kTol);
  // The face found on 39 of the 40 logged clear frames (k = 45: the daemon still without it).
  EXPECT_NEAR(e.clearFaceFound, 39.0 / 40.0, kTol);
  // Diagnostics: the strongest face light through the board's mount is the sun exactly; the daemon's ENU 5° off.
  EXPECT_NEAR(e.clear.faceOnly.median, 0.0, 1e-6);
  EXPECT_NEAR(e.clear.faceOnly.max, 0.0, 1e-6);
  EXPECT_NEAR(e.clear.daemonEnu.median, 5.0 * std::cos(degToRad(40)), 0.05);  // 5° of azimuth at 40° up
  // Per frame: the offset frame 2° in the world with the TRUE orientation (the turning device's).
  EXPECT_NEAR(frame(e, Stream::Front, 33).world_deg, 2.0, kTol);
  EXPECT_NEAR(frame(e, Stream::Front, 34).world_deg, 0.0, kTol);
  EXPECT_TRUE(std::isnan(frame(e, Stream::Front, 15).world_deg));  // overcast: no sun to measure
}

TEST(SessionEval, ChangeLatenciesAreStampDifferences) {
  const Fixture fx = parsed();
  const SessionEvaluation e = evaluateSession(fx.truth, fx.log);
  ASSERT_EQ(e.changes.size(), 5u);
  // cloud-start at 1.0 s = frame 10; the state leaves "sun" at frame 14.
  ASSERT_TRUE(change(e, "cloud-start").latency_s);
  EXPECT_NEAR(*change(e, "cloud-start").latency_s, static_cast<double>(4 * kStep_ns) * 1e-9, 1e-12);
  // cloud-end at 1.5 s = frame 15; "sun" again at frame 17.
  ASSERT_TRUE(change(e, "cloud-end").latency_s);
  EXPECT_NEAR(*change(e, "cloud-end").latency_s, 0.2, 1e-12);
  // face-lost at 4.0 s: the daemon says no face from frame 41; the light held on back frames 40..42 (to 4.25 s).
  const ChangeResult& lost = change(e, "face-lost");
  ASSERT_TRUE(lost.latency_s);
  EXPECT_NEAR(*lost.latency_s, 0.1, 1e-12);
  ASSERT_TRUE(lost.held_s);
  EXPECT_NEAR(*lost.held_s, 0.25, 1e-12);
  EXPECT_EQ(lost.heldFrames, 3u);
  EXPECT_FALSE(lost.heldToWindowEnd);
  EXPECT_NEAR(lost.heldError_deg, 0.0, 1e-9);
  // face-back at 4.5 s = frame 45; the face found at frame 46.
  ASSERT_TRUE(change(e, "face-back").latency_s);
  EXPECT_NEAR(*change(e, "face-back").latency_s, 0.1, 1e-12);
  // shade-start at 5.2 s: the unit keeps "sun" to the end → never.
  EXPECT_FALSE(change(e, "shade-start").latency_s);
  const json j = sessionJson(e);
  EXPECT_TRUE(j["changes"][4]["latency_s"].is_null());
  EXPECT_EQ(j["changes"][4]["event"], "shade-start");
}

TEST(SessionEval, BackPathMarkerCostAndDrops) {
  const Fixture fx = parsed();
  const SessionEvaluation e = evaluateSession(fx.truth, fx.log);
  // The drawn sun is the truth at its back frame; against the unit's report at the latest front line at or before
  // it: 2° after an offset front frame (back 30 and 31 follow front 29: 30 and 31 were dropped), 0° otherwise.
  EXPECT_NEAR(e.drawnVsTruth.median, 0.0, 1e-9);
  EXPECT_NEAR(e.drawnVsTruth.max, 0.0, 1e-6);
  EXPECT_NEAR(frame(e, Stream::Back, 29).drawnVsReported_deg, 2.0, 1e-9);
  EXPECT_NEAR(frame(e, Stream::Back, 30).drawnVsReported_deg, 2.0, 1e-9);
  EXPECT_NEAR(frame(e, Stream::Back, 31).drawnVsReported_deg, 2.0, 1e-9);
  EXPECT_NEAR(frame(e, Stream::Back, 32).drawnVsReported_deg, 0.0, 1e-9);
  EXPECT_TRUE(std::isnan(frame(e, Stream::Back, 15).drawnVsReported_deg));  // the unit reported overcast
  // 51 back frames compared (60 − the dropped 20 − unlit 43..47 − overcast 14..16), 23 of them 2° off.
  EXPECT_EQ(e.drawnVsReported.n, 51u);
  EXPECT_NEAR(e.drawnVsReported.median, 0.0, 1e-9);
  EXPECT_NEAR(e.drawnVsReported.max, 2.0, 1e-9);
  // The marker: 1 % of the distance, 3° of rotation, found on 48 of the 50 frames in view (5 missed, 20 dropped).
  EXPECT_EQ(e.markerPos_pct.n, 48u);
  EXPECT_NEAR(e.markerPos_pct.median, 1.0, 1e-9);
  EXPECT_NEAR(e.markerPos_pct.p90, 1.0, 1e-9);
  EXPECT_NEAR(e.markerRot_deg.median, 3.0, 1e-6);
  EXPECT_EQ(e.markerFound, 48u);
  EXPECT_EQ(e.markerInView, 50u);
  // Cost: front sums 4 (even) or 5 (odd) ms, 29 of each → median 4.5, p95 5; the unmatched line's 100 ms not in it.
  EXPECT_EQ(e.frontCpu.n, 58u);
  EXPECT_NEAR(e.frontCpu.median, 4.5, kTol);
  EXPECT_NEAR(e.frontCpu.p95, 5.0, kTol);
  EXPECT_NEAR(e.frontCpu.mean, 4.5, kTol);
  EXPECT_NEAR(e.stageMedian_ms.at("detect"), 1.5, kTol);
  EXPECT_NEAR(e.stageMedian_ms.at("fit"), 3.0, kTol);
  EXPECT_NEAR(e.backCpu.mean, 2.0, kTol);
  // latency_ms 10 + k over k ≠ 20: 59 values; median v[29] = 40, p95 at 55.1 → 66 + 0.1 = 66.1.
  EXPECT_NEAR(e.latency.median, 40.0, kTol);
  EXPECT_NEAR(e.latency.p95, 66.1, 1e-9);
  EXPECT_EQ(e.droppedFront, 2u);
  EXPECT_EQ(e.droppedBack, 1u);
  EXPECT_EQ(e.unmatchedFront, 1u);
  EXPECT_EQ(e.unmatchedBack, 0u);
  EXPECT_EQ(e.skippedLines, 1u);
}

TEST(SessionEval, JsonHasTheDocumentedShapeAndNoNaN) {
  const Fixture fx = parsed();
  const json j = sessionJson(evaluateSession(fx.truth, fx.log));
  EXPECT_EQ(j["scenario"], "hand-made");
  ASSERT_TRUE(j["segments"].is_array());
  for (const auto& s : j["segments"])
    for (const char* k : {"name", "n", "median_deg", "p90_deg"}) EXPECT_TRUE(s.contains(k)) << k;
  for (const char* k : {"n", "median_deg", "p90_deg", "face_found"}) EXPECT_TRUE(j["clear"].contains(k)) << k;
  EXPECT_NEAR(j["clear"]["face_found"].get<double>(), 0.975, 1e-12);
  for (const char* k : {"event", "t_s", "latency_s"}) EXPECT_TRUE(j["changes"][0].contains(k)) << k;
  EXPECT_TRUE(j["drawn_vs_reported_deg"].contains("median") && j["drawn_vs_reported_deg"].contains("max"));
  EXPECT_TRUE(j["drawn_vs_truth_deg"].contains("median") && j["drawn_vs_truth_deg"].contains("p90"));
  for (const char* k : {"position_err_pct_median", "position_err_pct_p90", "found", "in_view"})
    EXPECT_TRUE(j["marker"].contains(k)) << k;
  EXPECT_EQ(j["marker"]["found"], 48);
  EXPECT_NEAR(j["latency_ms"]["p50"].get<double>(), 40.0, 1e-9);
  EXPECT_EQ(j["dropped"]["front"], 2);
  EXPECT_EQ(j["dropped"]["back"], 1);
  EXPECT_NEAR(j["cpu_ms_per_frame"]["front"].get<double>(), 4.5, 1e-9);
  EXPECT_NEAR(j["cpu_ms_per_frame"]["back"].get<double>(), 2.0, 1e-9);
  // A session without back lines: the back statistics are null, never NaN.
  SessionLog frontOnly = fx.log;
  std::erase_if(frontOnly.lines, [](const LogLine& l) { return l.stream == Stream::Back; });
  const std::string text = sessionJson(evaluateSession(fx.truth, frontOnly)).dump();
  EXPECT_EQ(text.find("NaN"), std::string::npos);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  const json empty = json::parse(text);
  EXPECT_TRUE(empty["drawn_vs_truth_deg"]["median"].is_null());
  EXPECT_TRUE(empty["latency_ms"]["p50"].is_null());
  EXPECT_TRUE(empty["cpu_ms_per_frame"]["back"].is_null());
}

TEST(SessionEval, MalformedInputNamesTheLine) {
  // Line 5 (the third frame): a stamp that is not a number.
  std::string csv = truthCsv();
  std::size_t at = 0;
  for (int line = 1; line < 5; ++line) at = csv.find('\n', at) + 1;
  const std::size_t c1 = csv.find(',', at), c2 = csv.find(',', c1 + 1), c3 = csv.find(',', c2 + 1);
  csv.replace(c2 + 1, c3 - c2 - 1, "12x");
  auto t = parseSessionTruth(csv, truthJson(), "s/truth.csv");
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("s/truth.csv:5:"), std::string::npos) << t.error().message;
  EXPECT_NE(t.error().message.find("stamp_ns"), std::string::npos) << t.error().message;
  // A row with a field missing.
  std::string shortRow = truthCsv() + "front,99,1,0.1,still\n";
  auto t2 = parseSessionTruth(shortRow, truthJson(), "truth.csv");
  ASSERT_FALSE(t2);
  EXPECT_NE(t2.error().message.find("truth.csv:" + std::to_string(2 + 2 * kFrames + 1) + ":"), std::string::npos)
      << t2.error().message;
  // The wrong version line; a missing column.
  EXPECT_FALSE(
      parseSessionTruth("# facelight-session-truth 2\n" + truthCsv().substr(truthCsv().find('\n') + 1), truthJson()));
  auto t3 = parseSessionTruth("# facelight-session-truth 1\nstream,sequence\n", truthJson());
  ASSERT_FALSE(t3);
  EXPECT_NE(t3.error().message.find("truth.csv:2:"), std::string::npos) << t3.error().message;
  // A log line that is not JSON.
  auto l = parseSessionLog("{\"kind\":\"front\",\"stamp_ns\":1}\n\n{\"kind\":\"back\",\"stamp_ns\":\n", "log.jsonl");
  ASSERT_FALSE(l);
  EXPECT_NE(l.error().message.find("log.jsonl:3:"), std::string::npos) << l.error().message;
  // A front line without its stamp.
  EXPECT_FALSE(parseSessionLog("{\"kind\":\"front\"}\n"));
}

TEST(SessionEval, TheCommandWritesTheReportAndFailsOnABadLog) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("session_eval_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "session");
  std::ofstream(dir / "session" / "truth.csv") << truthCsv();
  std::ofstream(dir / "session" / "truth.json") << truthJson();
  std::ofstream(dir / "log.jsonl") << logText();
  SessionOptions o;
  o.session = (dir / "session").string();
  o.log = (dir / "log.jsonl").string();
  o.report = (dir / "report").string();
  o.json = (dir / "session.json").string();
  o.drawn = (dir / "drawn").string();  // two drawn frames and a file that is not one
  std::filesystem::create_directories(dir / "drawn");
  for (const char* f : {"000001.png", "000002.png", "notes.txt"}) std::ofstream(dir / "drawn" / f) << "x";
  testing::internal::CaptureStdout();
  const int rc = runSession(o);
  const std::string out = testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0);
  EXPECT_NE(out.find("| turning | 28 | 28 | 1.00 | 2.00 |"), std::string::npos) << out;
  for (const char* f : {"report.md", "per_frame.csv", "world_error.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / "report" / f)) << f;
  std::ifstream csv(dir / "report" / "per_frame.csv");
  std::string line;
  int rows = -1;  // the header
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 2 * kFrames);
  std::ifstream js(dir / "session.json");
  const json j = json::parse(js);
  EXPECT_EQ(j["dropped"]["front"], 2);
  EXPECT_EQ(j["drawn_files"], 2);
  // A broken log: exit 2.
  std::ofstream(dir / "log.jsonl") << "{\"kind\":\"front\",\"stamp_ns\":1}\nnot json\n";
  testing::internal::CaptureStderr();
  EXPECT_EQ(runSession(o), 2);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("log.jsonl:2:"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// ---- the pictures: a tiny session of 3 s, 4 frames a second per stream ----------------------------------------------
//
// Front frames at t = 0.25 i (i = 0..11), 64x48 MJPEG, flat gray 128; back frames 0.1 s after each. The face is out
// of view at t = 1.5 and 1.75; front frame 10 (t = 2.5, second 2's middle) is not in the recording. Every back line
// is presented; the drawn images are 64x36, flat red (0, 0, 200), frame_000006.png (the back frame of second 1:
// t = 1.6 is the nearest 1.5) is missing and frame_000003.png is not an image.
//   sheet: 3 columns → ⌈3 / ⌊2400 / 320⌋⌉ = 1 row of 3; 3 · 320 = 960 wide; front 320 · 48 / 64 = 240, back
//          320 · 36 / 64 = 180, caption 66, title 40: 40 + 240 + 180 + 66 = 526 high.
//   video: 12 frames (frames 3 and 6 repeat the one before) at 11 frames / (2.85 − 0.1) s = 4 fps.

constexpr int kTiny = 12;
std::int64_t tinyStamp(int i, bool back) { return kBase_ns + i * 250'000'000LL + (back ? 100'000'000LL : 0); }
double tinyT(int i, bool back) { return 0.25 * i + (back ? 0.1 : 0.0); }
bool tinyFaceInView(int i) { return i != 6 && i != 7; }

std::string tinyTruthCsv() {
  std::string s =
      "# facelight-session-truth 1\n"
      "stream,sequence,stamp_ns,t_s,motion,face_in_view,weather,sun_visible,qwd_w,qwd_x,qwd_y,qwd_z,sun_enu_x,"
      "sun_enu_y,sun_enu_z\n";
  for (int i = 0; i < kTiny; ++i)
    for (bool back : {false, true})
      s += std::string(back ? "back" : "front") + "," + std::to_string(i) + "," + std::to_string(tinyStamp(i, back)) +
           "," + g(tinyT(i, back)) + "," + (i < 8 ? "still" : "walking") + "," + (tinyFaceInView(i) ? "1" : "0") +
           ",clear,1,1,0,0,0,0,0,1\n";
  return s;
}

json tinyFrontLine(int i) {
  json j{{"kind", "front"},
         {"stamp_ns", tinyStamp(i, false)},
         {"sequence", i},
         {"face", tinyFaceInView(i)},
         {"valid", tinyFaceInView(i)},
         {"overcast", false},
         {"lights", json::array()},
         {"timings_ms", {{"fit", 1.0}}},
         // World error: the device sun 3° from the zenith, the truth the zenith (identity orientation).
         {"unit_sun", {{"state", "sun"}, {"device", vec(Vec3(std::sin(degToRad(3)), 0, std::cos(degToRad(3))))}}}};
  if (tinyFaceInView(i)) {
    j["face_box"] = {16.0, 12.0, 32.0, 24.0};
    j["landmarks"] = {20.0, 20.0, 44.0, 20.0, 32.0, 30.0};
    j["lights"] =
        json::array({{{"camera", {0.3, -0.5, -0.81}}, {"intensity", 80.0}, {"confidence", 0.9}, {"spread_deg", 5.0}}});
    j["ambient_sh"] = {30.0, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.5};
  }
  return j;
}

TEST(SessionEval, FrontResultFromALogLine) {
  const daemon::FrontResult r = frontResultFromLog(tinyFrontLine(0));
  EXPECT_TRUE(r.faceFound);
  EXPECT_TRUE(r.front.valid);
  ASSERT_TRUE(r.face);
  EXPECT_DOUBLE_EQ(r.face->box.x, 16);
  EXPECT_DOUBLE_EQ(r.face->box.height, 24);
  ASSERT_EQ(r.face->landmarks.size(), 3u);
  EXPECT_DOUBLE_EQ(r.face->landmarks[2].y(), 30);
  ASSERT_EQ(r.front.lights.size(), 1u);
  EXPECT_NEAR(r.front.lights[0].direction.norm(), 1, 1e-12);
  EXPECT_DOUBLE_EQ(r.front.lights[0].intensity, 80);
  EXPECT_NEAR(r.front.lights[0].spread, degToRad(5), 1e-12);
  for (const auto& ch : r.front.ambient.channel) {
    EXPECT_DOUBLE_EQ(ch[0], 30);
    EXPECT_DOUBLE_EQ(ch[8], 0.5);
  }
  const daemon::FrontResult lost = frontResultFromLog(tinyFrontLine(6));
  EXPECT_FALSE(lost.faceFound);
  EXPECT_FALSE(lost.face);
}

TEST(SessionEval, SheetLayoutWrapsTheColumnsEvenly) {
  // 30 s of a 640x480 front and 640x360 back: ⌊2400 / 320⌋ = 7 a row at most → 5 rows → 6 a row.
  const SheetLayout l = contactSheetLayout(30, 640, 480, 640, 360);
  EXPECT_EQ(l.rows, 5);
  EXPECT_EQ(l.perRow, 6);
  EXPECT_EQ(l.width(), 1920);
  EXPECT_EQ(l.height(), 40 + 5 * (240 + 180 + 66));
  const SheetLayout one = contactSheetLayout(7, 640, 480, 640, 360);
  EXPECT_EQ(one.rows, 1);
  EXPECT_EQ(one.width(), 2240);
}

TEST(SessionEval, TheContactSheetAndTheDrawnVideo) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("session_sheet_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "session");
  std::filesystem::create_directories(dir / "drawn");
  std::ofstream(dir / "session" / "truth.csv") << tinyTruthCsv();
  std::ofstream(dir / "session" / "truth.json") << json{{"scenario", "tiny"}}.dump();
  {
    namespace rec = drivers::recording;
    auto sink = rec::openFileSink((dir / "session" / "session.flrec").string());
    ASSERT_TRUE(sink) << sink.error().message;
    auto w = rec::RecordingWriter::create(std::move(*sink));
    ASSERT_TRUE(w) << w.error().message;
    ASSERT_TRUE((*w)->writeMetadata("{}").ok());
    const cv::Mat gray(48, 64, CV_8UC1, cv::Scalar(128));
    std::vector<std::uint8_t> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", gray, jpeg));
    for (int i = 0; i < kTiny; ++i) {
      if (i == 10) continue;
      drivers::FrameInfo info;
      info.stream = "front";
      info.format.fourcc = drivers::fourcc::kMjpeg;
      info.format.width = 64;
      info.format.height = 48;
      info.format.planes.push_back({0, 64 * 48 * 2});
      info.stamp = Timestamp{Duration(tinyStamp(i, false))};
      info.sequence = static_cast<std::uint32_t>(i);
      const drivers::FramePlane plane{jpeg.data(), jpeg.size(), 0};
      ASSERT_TRUE((*w)->writeFrame(info, std::span<const drivers::FramePlane>(&plane, 1)).ok());
    }
  }
  std::string log;
  for (int i = 0; i < kTiny; ++i) {
    log += tinyFrontLine(i).dump() + "\n";
    log += json{{"kind", "back"},   {"stamp_ns", tinyStamp(i, true)},
                {"sequence", i},    {"marker", i != 4},
                {"sun_lit", false}, {"presented", true},
                {"ms", 2.0}}
               .dump() +
           "\n";
  }
  std::ofstream(dir / "log.jsonl") << log;
  const cv::Mat red(36, 64, CV_8UC3, cv::Scalar(0, 0, 200));
  char name[32];
  for (int k = 0; k < kTiny; ++k) {
    std::snprintf(name, sizeof name, "frame_%06d.png", k);
    if (k == 3) {
      std::ofstream(dir / "drawn" / name) << "not a png";
    } else if (k != 6) {
      ASSERT_TRUE(cv::imwrite((dir / "drawn" / name).string(), red));
    }
  }
  SessionOptions o;
  o.session = (dir / "session").string();
  o.log = (dir / "log.jsonl").string();
  o.report = (dir / "report").string();
  o.drawn = (dir / "drawn").string();
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = runSession(o);
  const std::string err = testing::internal::GetCapturedStderr();
  (void)testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0) << err;
  // The missing drawn images are said, not fatal; so is the front frame the recording lacks.
  EXPECT_NE(err.find("2 of 12 drawn frames have no readable image"), std::string::npos) << err;
  EXPECT_NE(err.find("(frame 3, 6)"), std::string::npos) << err;
  EXPECT_NE(err.find("1 front frames not in the recording (second 2)"), std::string::npos) << err;
  EXPECT_NE(err.find("1 columns without their drawn image (second 1)"), std::string::npos) << err;

  const cv::Mat sheet = cv::imread((dir / "report" / "contact_sheet.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(sheet.empty());
  EXPECT_EQ(sheet.cols, 960);
  EXPECT_EQ(sheet.rows, 526);
  const int top = 40, backTop = top + 240;
  auto near = [&](int x, int y, cv::Vec3b want, int tol) {
    const cv::Vec3b p = sheet.at<cv::Vec3b>(y, x);
    return std::abs(p[0] - want[0]) <= tol && std::abs(p[1] - want[1]) <= tol && std::abs(p[2] - want[2]) <= tol;
  };
  // Column 0: the drawn image (red) below; the front frame's gray, and the face box scaled by 5 (x 80..239, y 60..179
  // of the cell) in the snapshot's green.
  EXPECT_TRUE(near(160, backTop + 90, {0, 0, 200}, 3));
  EXPECT_TRUE(near(40, top + 120, {128, 128, 128}, 4));
  EXPECT_TRUE(near(80, top + 120, {60, 220, 60}, 40)) << sheet.at<cv::Vec3b>(top + 120, 80);
  EXPECT_TRUE(near(160, top + 60, {60, 220, 60}, 40)) << sheet.at<cv::Vec3b>(top + 60, 160);
  EXPECT_FALSE(near(16, top + 120, {60, 220, 60}, 40));  // where an unscaled box would be
  // Column 1: no drawn image (the placeholder); column 2: no front frame (the placeholder).
  EXPECT_TRUE(near(320 + 10, backTop + 10, {70, 70, 70}, 2));
  EXPECT_TRUE(near(640 + 10, top + 10, {70, 70, 70}, 2));
  EXPECT_TRUE(near(640 + 160, backTop + 90, {0, 0, 200}, 3));

  cv::VideoCapture video((dir / "report" / "drawn.avi").string());
  ASSERT_TRUE(video.isOpened());
  EXPECT_NEAR(video.get(cv::CAP_PROP_FPS), 4.0, 1e-3);
  int frames = 0;
  for (cv::Mat f; video.read(f); ++frames) EXPECT_EQ(f.size(), cv::Size(64, 36));
  EXPECT_EQ(frames, kTiny);
  std::ifstream md(dir / "report" / "report.md");
  const std::string report((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("### Pictures"), std::string::npos);
  EXPECT_NE(report.find("12 frames at 4.00 fps"), std::string::npos) << report;
  std::filesystem::remove_all(dir);
}

TEST(SessionEval, TheSubcommandTakesItsOptions) {
  CLI::App app;
  SessionOptions o;
  auto* session = addSessionCommand(app, o);
  app.parse(std::vector<std::string>{"d/drawn", "--drawn", "d/s.json", "--json", "d/r", "--report", "d/log.jsonl",
                                     "--log", "d/s", "--session", "session"});  // CLI11 reads the vector backwards
  EXPECT_TRUE(session->parsed());
  EXPECT_EQ(o.session, "d/s");
  EXPECT_EQ(o.log, "d/log.jsonl");
  EXPECT_EQ(o.report, "d/r");
  EXPECT_EQ(o.json, "d/s.json");
  EXPECT_EQ(o.drawn, "d/drawn");
  CLI::App app2;
  SessionOptions o2;
  addSessionCommand(app2, o2);
  EXPECT_THROW(app2.parse(std::vector<std::string>{"d/s", "--session", "session"}), CLI::RequiredError);  // no --log
}

// The hand-made session of truthCsv() and logText(): a grey camera's, made before the photometric columns.
SessionEvaluation greySession() {
  auto t = parseSessionTruth(truthCsv(), truthJson());
  auto l = parseSessionLog(logText());
  EXPECT_TRUE(t.ok() && l.ok());
  return t && l ? evaluateSession(*t, *l) : SessionEvaluation{};
}

// The photometric rows on a hand-made truth and log: 6 clear front frames whose logged sun_lux is the truth's 80 klux
// times 2^{0.5, −0.25, 0.1, −1, 0.3, 0}, then 4 covered frames (truth 0 lux, the clear sun 80 klux) logging 10 klux
// three times and "absolute_light_unknown" once.
TEST(SessionEval, PhotometricSunLuxInStops) {
  std::string csv =
      "# facelight-session-truth 1\n"
      "stream,sequence,stamp_ns,t_s,motion,face_in_view,weather,sun_visible,qwd_w,qwd_x,qwd_y,qwd_z,sun_enu_x,"
      "sun_enu_y,sun_enu_z,sun_lux,sun_clear_lux,sky_horizontal_lux,exposure_us,analogue_gain\n";
  const double errs[6] = {0.5, -0.25, 0.1, -1, 0.3, 0};
  std::string log;
  for (int k = 0; k < 10; ++k) {
    const bool clear = k < 6;
    const std::int64_t stamp = 1000000000 + k * 33333333LL;
    csv += "front," + std::to_string(k) + "," + std::to_string(stamp) + "," + g(k / 30.0) + ",still,1," +
           (clear ? "clear,1" : "cloud,0") + ",1,0,0,0,0,0.6,0.8," + (clear ? "80000" : "0") + ",80000,20000,200,1\n";
    json j{{"kind", "front"}, {"stamp_ns", stamp}, {"sequence", k}, {"face", true}};
    if (clear)
      j["sun_lux"] = 80000 * std::exp2(errs[k]);
    else if (k == 9)
      j["sun_lux"] = nullptr, j["absolute_light_unknown"] = "board x: the front camera's response is unknown";
    else
      j["sun_lux"] = 10000.0;
    log += j.dump() + "\n";
  }
  auto truth = parseSessionTruth(csv, truthJson());
  ASSERT_TRUE(truth.ok()) << truth.error().message;
  ASSERT_TRUE(truth->rows[0].sun_lux.has_value());
  EXPECT_DOUBLE_EQ(*truth->rows[0].sun_lux, 80000);
  auto l = parseSessionLog(log);
  ASSERT_TRUE(l.ok()) << l.error().message;
  const SessionEvaluation e = evaluateSession(*truth, *l);
  const PhotometricResult& p = e.photometric;
  EXPECT_TRUE(p.truthHasLux);
  EXPECT_EQ(p.clear.n, 6u);
  EXPECT_NEAR(p.clear.signedMedian_stops, 0.05, 1e-12);  // sorted −1, −0.25, 0, 0.1, 0.3, 0.5
  EXPECT_NEAR(p.clear.absMedian_stops, 0.275, 1e-12);    // 0, 0.1, 0.25, 0.3, 0.5, 1
  EXPECT_NEAR(p.clear.absP90_stops, 0.75, 1e-12);        // between 0.5 and 1 at 4.5
  ASSERT_EQ(p.segments.size(), 2u);
  EXPECT_EQ(p.segments[0].name, "still");
  EXPECT_EQ(p.segments[1].name, "cloud");
  EXPECT_EQ(p.segments[1].n, 0u);
  EXPECT_EQ(p.segments[1].unknown, 1u);
  EXPECT_NEAR(p.segments[1].vsClearSunMedian_stops, -3, 1e-12);
  EXPECT_EQ(p.unknownWhy, "board x: the front camera's response is unknown");
  // The IES clear sky at 53.13° against the 80 klux rendered: log2(E_IES / 80000).
  auto ies = photometry::clearSkyIlluminance(std::asin(0.8));
  ASSERT_TRUE(ies.ok());
  EXPECT_NEAR(p.iesVsTruth_stops, std::log2(ies->directNormal_lux / 80000), 1e-12);

  const json js = sessionJson(e);
  ASSERT_TRUE(js.contains("photometric"));
  const json& pj = js["photometric"];
  EXPECT_NEAR(pj["sun_lux_err_stops_median"].get<double>(), 0.05, 1e-12);
  EXPECT_NEAR(pj["sun_lux_err_stops_p90"].get<double>(), 0.75, 1e-12);
  EXPECT_TRUE(pj["card_exposure_err_stops_median"].is_null());
  EXPECT_TRUE(pj["card_deltaE_median"].is_null());
  EXPECT_EQ(pj["card_not_measured"], "no --drawn images");
  EXPECT_EQ(pj["segments"].size(), 2u);
  const std::string md = sessionMarkdown(e, "test");
  EXPECT_NE(md.find("### Photometric"), std::string::npos);

  // A truth without the columns: not measured, said.
  const SessionEvaluation eo = greySession();
  EXPECT_FALSE(eo.photometric.truthHasLux);
  EXPECT_NE(sessionMarkdown(eo, "test").find("not measured: the truth has no sun_lux"), std::string::npos);
}

// The colour rows on a hand-made truth and log: 5 clear frames, truth sun 5500 K and ambient 8000 K, logged sun CCTs
// off by {+10, −5, 0, +20, −30} mired and ambients by {+10, −5, 0, +10, −20} mired (a skin-like shift both share),
// one frame with no colour (cct_K null) and a clipped face, counted apart.
TEST(SessionEval, PhotometricColourInMired) {
  std::string csv =
      "# facelight-session-truth 1\n"
      "stream,sequence,stamp_ns,t_s,motion,face_in_view,weather,sun_visible,qwd_w,qwd_x,qwd_y,qwd_z,sun_enu_x,"
      "sun_enu_y,sun_enu_z,sun_lux,sun_clear_lux,sky_horizontal_lux,exposure_us,analogue_gain,sun_cct_K,"
      "ambient_cct_K\n";
  const double sunErr[5] = {10, -5, 0, 20, -30}, ambErr[5] = {10, -5, 0, 10, -20};
  std::string log;
  for (int k = 0; k < 6; ++k) {
    const std::int64_t stamp = 1000000000 + k * 33333333LL;
    csv += "front," + std::to_string(k) + "," + std::to_string(stamp) + "," + g(k / 30.0) +
           ",still,1,clear,1,1,0,0,0,0,0.6,0.8,80000,80000,20000,200,1,5500,8000\n";
    json j{{"kind", "front"}, {"stamp_ns", stamp}, {"sequence", k}, {"face", true}, {"sun_lux", 80000.0}};
    if (k < 5) {
      j["cct_K"] = 1e6 / (1e6 / 5500 + sunErr[k]);
      j["cct_K_sigma"] = 300.0;
      j["ambient_cct_K"] = 1e6 / (1e6 / 8000 + ambErr[k]);
    } else {  // no colour, and a clipped face (a lower bound 2 stops low): counted as clipped, not as an error
      j["cct_K"] = nullptr, j["cct_unknown"] = "the frame records no white balance";
      j["sun_lux"] = 20000.0, j["sun_lux_clipped"] = true;
    }
    log += j.dump() + "\n";
  }
  auto truth = parseSessionTruth(csv, truthJson());
  ASSERT_TRUE(truth.ok()) << truth.error().message;
  ASSERT_TRUE(truth->rows[0].sun_cct_K.has_value());
  auto l = parseSessionLog(log);
  ASSERT_TRUE(l.ok()) << l.error().message;
  const SessionEvaluation e = evaluateSession(*truth, *l);
  const PhotometricResult& p = e.photometric;
  EXPECT_TRUE(p.truthHasCct);
  EXPECT_EQ(p.clear.nCct, 5u);
  EXPECT_NEAR(p.clear.sunCctSignedMedian_mired, 0, 1e-6);      // −30, −5, 0, 10, 20
  EXPECT_NEAR(p.clear.sunCctAbsP90_mired, 26, 1e-6);           // 0, 5, 10, 20, 30: at 3.6 → 20 + 0.6·10
  EXPECT_NEAR(p.clear.ambientCctSignedMedian_mired, 0, 1e-6);  // −20, −5, 0, 10, 10
  EXPECT_NEAR(p.clear.differenceSignedMedian_mired, 0, 1e-6);  // 0, 0, 0, 10, −10
  EXPECT_NEAR(p.clear.differenceAbsP90_mired, 10, 1e-6);
  EXPECT_NEAR(p.clear.sunCctSigmaMedian_mired, 1e6 * 300 / (5500.0 * 5500.0), 0.5);  // ≈ 9.9 mired at 5500 K
  EXPECT_EQ(p.colourUnknownWhy, "the frame records no white balance");
  EXPECT_EQ(p.clear.clipped, 1u);
  EXPECT_EQ(p.clear.n, 5u);  // the clipped frame's −2 stops are not an error sample
  EXPECT_NEAR(p.clear.signedMedian_stops, 0, 1e-12);
  const json pj = sessionJson(e)["photometric"];
  EXPECT_TRUE(pj["truth_has_cct"].get<bool>());
  EXPECT_NEAR(pj["sun_cct_err_mired_p90"].get<double>(), 26, 1e-6);
  EXPECT_EQ(pj["cct_n"], 5);
  EXPECT_NE(sessionMarkdown(e, "test").find("the light's colour, mired"), std::string::npos);
  // A grey camera's session (no colour truth): said, not measured.
  EXPECT_NE(sessionMarkdown(greySession(), "test").find("the truth has no sun_cct_K"), std::string::npos);
}

// The grey cards (card_eval.hpp): the hand-made session seen straight down from 1.5 m, a drawn image per presented
// back line with the real card's inner half at code 100 and the virtual one's at 100·2^(1/2.2) (one stop brighter
// through a gamma-2.2 camera), the soil at 50: every measured pair is +1 stop, its ΔE2000 that of the two greys.
TEST(SessionEval, GreyCardPairsOnTheDrawnImages) {
  Fixture f = parsed();
  const Quat down(Eigen::AngleAxisd(kPi, Vec3::UnitX()));  // camera z = −marker z: looking straight down
  for (TruthRow& r : f.truth.rows)
    if (r.marker_cam) {
      r.marker_cam = Vec3(0, 0, 1.5);
      r.q_marker_cam = down;
    }
  const json setupJson{
      {"cameras",
       {{"back",
         {{"width", 640},
          {"height", 360},
          {"fx", 520.0},
          {"fy", 520.0},
          {"cx", 319.5},
          {"cy", 179.5},
          {"gamma", 2.2}}}}},
      {"grey_cards",
       {{"real", {{"centre_m", {-0.3, 0.0}}, {"size_m", 0.2}, {"yaw_deg", 0.0}, {"albedo", {0.18, 0.18, 0.18}}}},
        {"virtual", {{"centre_m", {0.3, 0.0}}, {"size_m", 0.2}, {"yaw_deg", 0.0}}}}}};
  auto setup = parseGreyCardSetup(setupJson.dump(), "truth.json");
  ASSERT_TRUE(setup) << setup.error().message;
  ASSERT_TRUE(setup->real && setup->virtualCard);
  Iso3 T_marker_cam = Iso3::Identity();
  T_marker_cam.linear() = down.toRotationMatrix();
  T_marker_cam.translation() = Vec3(0, 0, 1.5);
  const auto realPatch = cardPatch(*setup->real, T_marker_cam.inverse(), setup->back);
  const auto virtPatch = cardPatch(*setup->virtualCard, T_marker_cam.inverse(), setup->back);
  ASSERT_TRUE(realPatch && virtPatch);
  // The inner half of a 0.2-m card 1.5 m away: 0.1 m = 34.7 px across, centred 104 px left of the principal point.
  EXPECT_NEAR((*realPatch)[0].x(), 319.5 - 520 * 0.35 / 1.5, 1e-9);
  EXPECT_NEAR((*realPatch)[1].x() - (*realPatch)[0].x(), 520 * 0.1 / 1.5, 1e-9);
  const double brighter = 100 * std::pow(2.0, 1 / 2.2);
  cv::Mat img(360, 640, CV_8UC3, cv::Scalar::all(50));
  auto fill = [&](const std::vector<Vec2>& poly, double code) {
    std::vector<cv::Point> pts;
    for (const Vec2& p : poly)
      pts.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
    cv::fillConvexPoly(img, pts, cv::Scalar::all(code));
  };
  fill(*realPatch, 100);
  fill(*virtPatch, std::round(brighter));
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("facelight_cards_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::size_t presented = 0;
  for (const LogLine& l : f.log.lines)
    if (l.stream == Stream::Back && l.j.value("presented", false)) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06zu.png", presented++);
      ASSERT_TRUE(cv::imwrite((dir / name).string(), img));
    }
  SessionEvaluation e = evaluateSession(f.truth, f.log);
  const CardResult c = measureGreyCards(f.truth, e, f.log, *setup, dir);
  std::filesystem::remove_all(dir);
  EXPECT_EQ(c.frames.size(), 48u);  // markers found in view (k < 50, not 5), back line 20 dropped
  const double stops = 2.2 * std::log2(std::round(brighter) / 100);
  EXPECT_NEAR(c.exposureSignedMedian_stops, stops, 1e-6);
  EXPECT_NEAR(stops, 1.0, 0.01);
  EXPECT_NEAR(c.exposureAbsP90_stops, stops, 1e-6);
  const Vec3 lin0 = Vec3::Constant(std::pow(100 / 255.0, 2.2)),
             lin1 = Vec3::Constant(std::pow(std::round(brighter) / 255.0, 2.2));
  const Mat3 M = photometry::linearSrgbToXyzMatrix();
  EXPECT_NEAR(c.deltaEMedian, photometry::deltaE2000(photometry::xyzToLab(M * lin0), photometry::xyzToLab(M * lin1)),
              1e-6);
  EXPECT_GT(c.deltaEMedian, 5);  // a stop of lightness is far beyond the goal
  const std::string csv = greyCardCsv(c, f.truth);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 49);
  // No cards in the truth: nothing measured, said.
  const CardResult none = measureGreyCards(f.truth, e, f.log, GreyCardSetup{}, dir);
  EXPECT_TRUE(none.frames.empty());
  EXPECT_NE(none.note.find("format 5"), std::string::npos);
  EXPECT_FALSE(parseGreyCardSetup("[1,2]", "truth.json"));
  EXPECT_FALSE(parseGreyCardSetup(R"({"grey_cards": {"real": {"centre_m": [0, 0], "size_m": -1}}})", "t.json"));
}

}  // namespace
}  // namespace facelight::eval
