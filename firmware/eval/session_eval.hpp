#pragma once
// facelight-eval session: a simulated field session (facelight-sim session, docs/field-session.md) against what
// facelightd logged while replaying it (--log-json): how far the unit's light, the drawn sun and the marker pose are
// from the truth, how fast the unit notices a change of sky or of the face, and what it costs.
//
//   facelight-eval session --session DIR --log FILE [--report DIR] [--json FILE] [--drawn DIR]
//
// Reads DIR/truth.csv (version 1) and DIR/truth.json, and the log (one JSON object per line: "kind" "front" or
// "back"; a line without "kind" is a front line of an older daemon; other kinds are skipped). Each log line is joined
// to its truth row by (stream, stamp_ns) exactly; lines without a row are counted as unmatched, truth rows without a
// line as dropped. A malformed truth row or log line is an error naming file:line (exit 2).
//
// What is measured (angles in degrees, between unit vectors towards the light):
//   world error      per front line with unit_sun.state "sun" and unit_sun.device: the device-frame sun turned into
//                    ENU by the TRUE q_world_device of the frame, against the true sun_enu; with the signed azimuth
//                    error (estimate − truth, clockwise positive, wrapped to ±180) and elevation error (estimate −
//                    truth). What the user sees on the find, whatever the IMU believed.
//   face only        the strongest (highest intensity) light's `camera` direction turned by R_device_front
//                    (truth.json mounts.front.R, row-major; default the devkit's diag(−1, −1, 1)) and the true
//                    orientation, against the true sun: the face estimate alone (diagnostic).
//   daemon ENU       unit_sun.enu (the daemon's own orientation, its AHRS heading error included) against the sun.
//   segments         every front truth row is in its motion segment (the rows' `motion`, in order of appearance);
//                    also in `face-lost` when face_in_view is 0 and in its weather (`cloud`, `shade`, `night`) when
//                    not clear. n counts the frames with a world error; `frames` the front rows with a log line.
//   clear            front rows with sun_visible 1 and face_in_view 1; face_found = the fraction of those with a
//                    front line whose `face` is true (dropped frames are not in the denominator).
//   photometric      per front line with a numeric sun_lux > 0 where the truth's sun_lux > 0 (sun visible) and the
//                    face in view: log2(sun_lux / truth sun_lux), signed median, |·| median and p90, over the clear
//                    frames and per motion segment; where the sun is covered (cloud, shade) the unit's sun_lux
//                    against the truth's clear sun. The back half (a grey card's exposure and ΔE2000) is not
//                    measured: the JSON says so with nulls.
//   quantiles        linear between order statistics: q(p) = v[⌊p(n−1)⌋] + frac · (v[⌈p(n−1)⌉] − v[⌊p(n−1)⌋]).
//
// Change latencies. An event at t_s happens at stamp first_stamp + (t_s − first_t_s) · 1e9 (first_*: the first truth
// row). Its window runs to the next event (any kind) or the end of the session. latency_s = the stamp of the first
// front line at or after the event (in the window) showing the change − the event's stamp; null ("never") when no
// line in the window shows it:
//   cloud-start, shade-start   unit_sun.state != "sun" (a line without unit_sun has no sun to draw: counts)
//   cloud-end, shade-end       unit_sun.state == "sun"
//   face-lost                  the front line's `face` false (the daemon notices the face is gone); and the hold:
//                              held_s = the last back line of the unbroken run from the event with the light drawn
//                              (sun_lit true, light_missing not true) − the event (0 when the first back line after
//                              it draws none), held_to_window_end when the run reaches the window's end, and
//                              held_error_deg = the median drawn-vs-truth error over that run
//   face-back                  the front line's `face` true
//   any other name             latency_s null, note "unknown event"
//
// Back lines: drawn_vs_truth = sun_device (sun_lit) turned by the true orientation of the back frame against the true
// sun; drawn_vs_reported = the same against the unit's reported sun (unit_sun.device at the latest front line at or
// before the back line, state "sun") turned by the true orientation of THAT front frame: the back path's own
// propagation and drawing error, the device's motion between the two frames taken out. Marker: |marker_cam −
// truth| / |truth| in percent and the rotation between marker_q and the true qmc (degrees), where both exist; found =
// back lines with `marker` true, in_view = back truth rows with a marker_cam.
//
// Cost: per front line the sum of timings_ms (median, p95, mean, per-stage medians); per back line `ms`; latency_ms of
// the back lines (where present) p50/p95. cpu_ms_per_frame in the JSON is the MEAN per logged frame (the budget).
// --drawn DIR: the daemon's --output surfaceless folder; its image files are counted against the back lines that say
// they were presented.
//
// Pictures (--drawn with --report): the drawn back frames are numbered as the surfaceless output names them
// (frame_NNNNNN.png: N counts the presented frames from 0, so the N-th back line in the log with `presented` true is
// frame N; any image file whose name ends in a number is taken by that number).
//   contact_sheet.png  one column per second of the session (seconds from the first truth row; a column where a row
//                      of either stream falls in the second), each stream's frame nearest the second's middle:
//                      the FRONT frame as the estimator saw it (decoded from the session's recording, DIR/session.flrec
//                      or the folder's first *.flrec, gray), redrawn by the daemon's own daemon::drawFrontSnapshot from
//                      the front log line (frontResultFromLog); below it the BACK frame as drawn (its PNG); a caption
//                      strip: t = N s, motion and weather (truth), the unit's world error (the tables' join) and what
//                      went missing: face lost (truth; "logged as found" when the daemon still says face), face not
//                      found, no marker, not logged, no drawn image. Columns kSheetCellWidth px wide (the snapshot's
//                      own size: its text and lines are made for a 240 px high frame), wrapped into rows of at most
//                      ⌊2400 / kSheetCellWidth⌋ columns, the columns spread evenly over the rows (contactSheetLayout).
//   drawn.avi          the drawn back stream, frame 0 to the last presented (or the highest numbered file), MJPG in
//                      AVI (OpenCV's own writer) at the back stream's rate from the truth (n − 1 frames over the
//                      stamps' span, 30 without two rows); a missing or unreadable image repeats the frame before it.
// Missing inputs (no recording, a drawn image missing or unreadable, a front frame not in the recording) are said on
// stderr and in report.md, never fatal; an output that cannot be written is exit 1.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"

namespace CLI {
class App;
}
namespace facelight::daemon {
struct FrontResult;
}

namespace facelight::eval {

struct SessionOptions {
  std::string session;  ///< the session folder (truth.csv, truth.json)
  std::string log;      ///< facelightd --log-json
  std::string report;   ///< folder for report.md, per_frame.csv, world_error.png (+ the pictures) (empty: none)
  std::string json;     ///< the summary JSON (empty: none)
  std::string drawn;    ///< facelightd's --output surfaceless folder (empty: not counted, no pictures)
};

/// Adds the `session` subcommand and its options to the tool's CLI.
CLI::App* addSessionCommand(CLI::App& app, SessionOptions& options);
/// Runs the evaluation; returns the process exit code (2: malformed input, 1: an output not written).
int runSession(const SessionOptions& options);

// ---- the pieces, for tests ----------------------------------------------------------------------------------------

/// The p-quantile (0..1) by linear interpolation between order statistics; NaN for none.
[[nodiscard]] double quantile(std::vector<double> v, double p);
/// A log line's member: null when absent or JSON null.
[[nodiscard]] const nlohmann::json* member(const nlohmann::json& j, const char* key);
[[nodiscard]] bool boolOf(const nlohmann::json& j, const char* key);
[[nodiscard]] double numberOf(const nlohmann::json& j, const char* key);  ///< NaN when absent or not a number
/// An image file by its extension (png, ppm, pgm, jpg, jpeg, bmp, raw).
[[nodiscard]] bool isImage(const std::filesystem::path& p);
/// The number a drawn image's name ends in (frame_000123.png → 123), if any.
[[nodiscard]] std::optional<std::size_t> frameNumber(const std::filesystem::path& p);

enum class Stream { Front, Back };

struct TruthRow {
  Stream stream = Stream::Front;
  std::int64_t sequence = 0;
  std::int64_t stamp_ns = 0;
  double t_s = 0;
  std::string motion, weather;
  bool faceInView = false, sunVisible = false;
  Quat q_world_device = Quat::Identity();
  Vec3 sun_enu = Vec3::UnitZ();
  std::optional<Vec3> marker_cam;    ///< the back camera's position in the marker frame (m), marker in view
  std::optional<Quat> q_marker_cam;  ///< R_marker_backcam
  /// Photometric truth (optional columns of truth.csv version 1): the direct sun at the user in lux on a plane
  /// facing it (0 when covered or shaded), the clear sun's before cloud and shade, the sky's horizontal illuminance.
  std::optional<double> sun_lux, sun_clear_lux, sky_horizontal_lux;
  /// The shadow catcher's truth (truth.csv format 5): the ground's sky-only over sun-plus-sky illuminance.
  std::optional<double> shadow_ratio;
  /// The ground renderer's own sun (facing it) and sky-on-the-ground illuminance, back rows (format 5).
  std::optional<double> ground_sun_lux, ground_sky_up_lux;
  /// Colour truth (format 6, front rows): the CCT of the sun's light on the face (empty when it does not reach it)
  /// and of the ambient's band 0 (the mean of the sky and ground radiance the face is lit with).
  std::optional<double> sun_cct_K, ambient_cct_K;
};

struct TimeSegment {
  std::string name;
  double start_s = 0, end_s = 0;
};
struct TruthEvent {
  std::string event;
  double t_s = 0;
};

struct SessionTruth {
  std::vector<TruthRow> rows;  ///< in stamp order (the file's, as the format promises)
  std::vector<TimeSegment> motion, weather;
  std::vector<TruthEvent> events;
  std::string scenario, utc;
  nlohmann::json site;  ///< as truth.json has it (null when absent)
  /// truth.json's `cameras` and `grey_cards` as they are (null when absent): card_eval's parseGreyCardSetup reads them.
  nlohmann::json cameras, greyCards;
  Mat3 R_device_front = (Mat3() << -1, 0, 0, 0, -1, 0, 0, 0, 1).finished();
};

/// DIR/truth.csv and DIR/truth.json. Errors name the file and line (or key).
[[nodiscard]] Result<SessionTruth> readSessionTruth(const std::filesystem::path& dir);
/// The truth from texts (the file names used in the messages).
[[nodiscard]] Result<SessionTruth> parseSessionTruth(const std::string& csv, const std::string& json,
                                                     const std::string& csvName = "truth.csv",
                                                     const std::string& jsonName = "truth.json");

struct LogLine {
  Stream stream = Stream::Front;
  std::int64_t stamp_ns = 0;
  int line = 0;  ///< 1-based line in the log
  nlohmann::json j;
};
struct SessionLog {
  std::vector<LogLine> lines;  ///< front and back lines, in file order
  int skipped = 0;             ///< lines of another kind
};
/// One JSON object per line; blank lines are skipped. Errors name file:line.
[[nodiscard]] Result<SessionLog> parseSessionLog(const std::string& text, const std::string& name = "log");
[[nodiscard]] Result<SessionLog> readSessionLog(const std::filesystem::path& file);

/// One truth frame with its log line (if any) and what was measured on it. NaN: not defined.
struct FrameResult {
  const TruthRow* truth = nullptr;
  const LogLine* log = nullptr;
  // front
  bool face = false;
  std::string state = "none", source;  ///< unit_sun's, "none" without unit_sun
  double world_deg = NAN, azimuth_deg = NAN, elevation_deg = NAN, faceOnly_deg = NAN, daemonEnu_deg = NAN;
  double cpu_ms = NAN;
  // back
  bool markerFound = false, sunLit = false;
  double drawnVsTruth_deg = NAN, drawnVsReported_deg = NAN, markerPos_pct = NAN, markerRot_deg = NAN;
  double ms = NAN, latency_ms = NAN;
  // photometric (front): the log's sun_lux, its error against the truth's in stops (log2 estimate/truth)
  double sunLux = NAN, sunLuxErr_stops = NAN;
  bool sunLuxUnknown = false;  ///< the line says absolute_light_unknown
  bool sunLuxClipped = false;  ///< the line says sun_lux_clipped (a lower bound: not an error sample)
  // colour (front): the log's cct_K and ambient_cct_K against the truth's, in mired (1e6/estimate − 1e6/truth: +
  // the estimate warmer), and the error of their difference (sun minus ambient, mired)
  double sunCctErr_mired = NAN, ambientCctErr_mired = NAN, differenceErr_mired = NAN;
  double sunCctSigma_mired = NAN;  ///< the log's 1-σ, in mired at its CCT
};

struct ErrorStats {
  std::size_t n = 0;
  double median = NAN, p90 = NAN, max = NAN;
};
struct SegmentResult {
  std::string name;
  std::size_t frames = 0;  ///< front rows of the segment with a log line
  ErrorStats world;
  double azimuthMedian_deg = NAN, elevationMedian_deg = NAN;
  ErrorStats faceOnly, daemonEnu;
};
struct ChangeResult {
  std::string event;
  double t_s = 0;
  std::optional<double> latency_s;
  std::string note;
  // face-lost only
  std::optional<double> held_s;
  bool heldToWindowEnd = false;
  std::size_t heldFrames = 0;
  double heldError_deg = NAN;
};
struct CostStats {
  std::size_t n = 0;
  double median = NAN, p95 = NAN, mean = NAN;
};

/// The photometric rows (issue 28): the unit's sun_lux against the truth's sun_lux, in stops (log2 estimate/truth),
/// over front frames with the sun visible, the face in view and a positive sun_lux in the log line.
struct PhotometricSegment {
  std::string name;
  std::size_t frames = 0;    ///< front rows of the segment with a log line and the face found
  std::size_t n = 0;         ///< with an error
  std::size_t unknown = 0;   ///< lines saying absolute_light_unknown
  std::size_t noDirect = 0;  ///< lines with sun_lux 0 (the fit found no direct light)
  std::size_t clipped = 0;   ///< lines with sun_lux_clipped (a clipped face: a lower bound, left out of the errors)
  double signedMedian_stops = NAN, absMedian_stops = NAN, absP90_stops = NAN;
  /// Where the sun is covered (truth sun_lux 0): the unit's sun_lux against the clear sun's, in stops (median).
  double vsClearSunMedian_stops = NAN;
  /// Colour, mired (1e6/K): the sun's and the ambient's CCT errors (signed median, |err| p90), the sun-minus-ambient
  /// difference's, and the log's median stated 1-σ of the sun's; nCct frames with both the estimate and the truth.
  std::size_t nCct = 0;
  double sunCctSignedMedian_mired = NAN, sunCctAbsP90_mired = NAN;
  double ambientCctSignedMedian_mired = NAN, ambientCctAbsP90_mired = NAN;
  double differenceSignedMedian_mired = NAN, differenceAbsP90_mired = NAN;
  double sunCctSigmaMedian_mired = NAN;
};
struct PhotometricResult {
  bool truthHasLux = false;                  ///< truth.csv carries sun_lux
  bool truthHasCct = false;                  ///< truth.csv carries sun_cct_K (format 6: a colour front camera)
  std::string colourUnknownWhy;              ///< the first cct_unknown reason
  PhotometricSegment clear;                  ///< sun visible, face in view, all clear frames of the session
  std::vector<PhotometricSegment> segments;  ///< the motion segments' clear frames, then `cloud` / `shade` (covered)
  std::string unknownWhy;                    ///< the first absolute_light_unknown reason
  /// The ephemeris reference: the IES clear-sky sun (photometry::clearSkyIlluminance at the truth's elevation)
  /// against the truth's clear sun, stops (median over the front rows): how good a prior the ephemeris is here.
  double iesVsTruth_stops = NAN;
};

/// The grey-card pairs (card_eval.hpp: measureGreyCards).
struct CardFrame {
  std::size_t truthIndex = 0;  ///< the back row in SessionTruth::rows
  double t_s = 0;
  bool cameraDisplay = false;                        ///< the log says display "camera"
  Vec3 realLinear{0, 0, 0}, virtualLinear{0, 0, 0};  ///< mean linear RGB of each patch
  std::vector<Vec2> realPatch_px, virtualPatch_px;   ///< the patches measured (the contact sheet outlines them)
  double exposureErr_stops = NAN, deltaE = NAN;
};

struct CardResult {
  bool truthHasCards = false;
  std::size_t tried = 0;  ///< back frames with the marker in view and found, and a drawn image
  std::vector<CardFrame> frames;
  double exposureSignedMedian_stops = NAN, exposureAbsMedian_stops = NAN, exposureAbsP90_stops = NAN;
  double deltaEMedian = NAN, deltaEP90 = NAN;
  std::size_t cameraDisplayFrames = 0;  ///< of `frames`, drawn through the camera's mapping
  std::string note;                     ///< why nothing was measured
};

/// The shadow catcher and the drawn light against the truth (back lines with the marker found): the log's
/// shadow_ratio against truth.csv's, the drawn sun's lux against the truth's (sun visible), stops.
struct BackLightResult {
  std::size_t n = 0;
  double shadowRatioSignedMedian = NAN, shadowRatioAbsMedian = NAN, shadowRatioAbsP90 = NAN;
  std::size_t sunN = 0;
  double sunLuxSignedMedian_stops = NAN, sunLuxAbsP90_stops = NAN;
  std::size_t groundN = 0;
  double groundLuxSignedMedian_stops = NAN, groundLuxAbsP90_stops = NAN;  ///< the marker's reading vs the truth's
};
struct SessionEvaluation {
  std::string scenario, utc;
  nlohmann::json site;
  std::vector<FrameResult> frames;  ///< one per truth row, in its order
  std::vector<SegmentResult> segments;
  SegmentResult clear;
  double clearFaceFound = NAN, clearSunReported = NAN;  ///< fractions of the clear frames with a front line
  std::vector<ChangeResult> changes;
  ErrorStats drawnVsTruth, drawnVsReported, markerPos_pct, markerRot_deg;
  std::size_t markerFound = 0, markerInView = 0, markerFoundInView = 0;
  CostStats frontCpu, backCpu, latency;
  std::map<std::string, double> stageMedian_ms;
  std::size_t frontRows = 0, backRows = 0, frontLines = 0, backLines = 0;
  std::size_t droppedFront = 0, droppedBack = 0, unmatchedFront = 0, unmatchedBack = 0, duplicates = 0;
  std::size_t skippedLines = 0, presented = 0;
  std::optional<std::size_t> drawnFiles;  ///< --drawn: image files found
  PhotometricResult photometric;
  BackLightResult backLight;  ///< evaluateSession
  CardResult cards;           ///< runSession with --drawn (measureGreyCards); else `note` says why not
};

/// Joins and measures. `truth` and `log` must outlive the result (frames point into them).
[[nodiscard]] SessionEvaluation evaluateSession(const SessionTruth& truth, const SessionLog& log);
/// The compact summary (stdout) and the report's tables; `command` is said under each table.
[[nodiscard]] std::string sessionMarkdown(const SessionEvaluation& e, const std::string& command);
/// The JSON of docs/field-session.md (NaN written as null).
[[nodiscard]] nlohmann::json sessionJson(const SessionEvaluation& e);
/// One row per truth frame: the joined fields and the errors (empty: not defined).
[[nodiscard]] std::string sessionPerFrameCsv(const SessionEvaluation& e);
/// World error, azimuth and elevation error against time, weather and face-lost shaded, as a PNG.
[[nodiscard]] bool writeWorldErrorPlot(const SessionEvaluation& e, const SessionTruth& truth,
                                       const std::filesystem::path& png);

// ---- pictures: the contact sheet and the drawn video ----------------------------------------------------------------

inline constexpr int kSheetCellWidth = 320;     ///< a column's width (px)
inline constexpr int kSheetMaxWidth = 2400;     ///< the sheet's width at most (px)
inline constexpr int kSheetCaptionHeight = 66;  ///< the caption strip under a column (three lines)
inline constexpr int kSheetHeaderHeight = 40;   ///< the title strip over the sheet

struct SheetLayout {
  int columns = 0;  ///< seconds shown
  int perRow = 0, rows = 0;
  int cellWidth = kSheetCellWidth, frontHeight = 0, backHeight = 0;
  int captionHeight = kSheetCaptionHeight, headerHeight = kSheetHeaderHeight;
  [[nodiscard]] int width() const { return perRow * cellWidth; }
  [[nodiscard]] int height() const { return headerHeight + rows * (frontHeight + backHeight + captionHeight); }
};
/// rows = ⌈columns / ⌊maxWidth / cellWidth⌋⌉, perRow = ⌈columns / rows⌉; a frame's height in its column is
/// round(cellWidth · height / width) of its source (front: the recording's frame, back: the drawn image).
[[nodiscard]] SheetLayout contactSheetLayout(int columns, int frontWidth, int frontHeight, int backWidth,
                                             int backHeight, int maxWidth = kSheetMaxWidth,
                                             int cellWidth = kSheetCellWidth);

/// A front log line back as the FrontResult the snapshot draws: `face` (faceFound), `face_box` [x, y, w, h] and
/// `landmarks` (x0, y0, x1, y1, ...) as the face, `lights[]` (`camera`, `intensity`, `confidence`, `spread_deg`),
/// `valid`, `overcast`, `failure`, `ambient_sh` (9 numbers, in all three channels). The sun verdict is left out
/// (the caption strip says what the unit concluded; the snapshot's caption line then fits a column).
[[nodiscard]] daemon::FrontResult frontResultFromLog(const nlohmann::json& line);

struct PictureOptions {
  std::filesystem::path session;  ///< the session folder (its recording)
  std::filesystem::path drawn;    ///< facelightd's --output surfaceless folder
  std::filesystem::path out;      ///< where contact_sheet.png and drawn.avi go
  bool progress = true;           ///< progress on stderr
};
struct PictureResult {
  SheetLayout layout;
  bool sheetWritten = false, videoWritten = false;
  std::size_t videoFrames = 0;
  double videoFps = 0;
  std::size_t drawnMissing = 0;       ///< numbered frames 0..last without a readable image (the video's repeats)
  std::size_t sheetFrontMissing = 0;  ///< sheet columns without their front frame (no recording, not in it)
  std::size_t sheetBackMissing = 0;   ///< sheet columns without their drawn image
  std::vector<std::string> notes;     ///< what was missing, one sentence each
  double sheetSeconds = 0, videoSeconds = 0;
};
/// Writes out/contact_sheet.png and out/drawn.avi. Errors: an output that cannot be written (missing inputs are
/// notes).
[[nodiscard]] Result<PictureResult> writeSessionPictures(const SessionEvaluation& e, const SessionTruth& truth,
                                                         const SessionLog& log, const PictureOptions& options);

}  // namespace facelight::eval
