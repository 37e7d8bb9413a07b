#pragma once
// facelight-eval scene-policy: what the scene policy (pipeline/scene/scene_policy.hpp) saves and what it costs, per
// kind of scene, from two replays of one field session: facelightd --scene-policy on and off.
//
//   facelight-eval scene-policy --scenario NAME --on DIR --off DIR [--csv FILE [--append]] [--md FILE]
//                               [--summary FILE]
//
// Each DIR holds what one replay and its `facelight-eval session --report DIR/report` made: report/per_frame.csv,
// log.jsonl (facelightd --log-json), drawn/ (--output surfaceless:DIR/drawn, PNG per presented back frame, in
// order) and cpu.txt (the replay's user and system CPU seconds, optional). Rows are joined on (stream, sequence); a row
// missing from either run is left out of both.
//
// The kinds of scene, each a selection of the session's rows (a row may be in several):
//   clear sun       weather clear with the sun up (scenarios clear, passing-cloud, shade outside their spells)
//   low sun         scenario low-sun;   lamp at dusk: scenario lamp;   night: scenario night
//   passing cloud   weather cloud;      shade: weather shade
//   no face         face_in_view 0;     no marker: back rows whose frame had no marker (policy on)
//   held still      motion still;       turning fast: motion shake (±15° at 3 Hz, up to ~280°/s)
// Per kind: the front frames' CPU (ms, the estimation thread's: timings_ms summed) and the back frames' (the log's
// cpu_ms: the render thread's for the whole step, detect, draw, present; run with LP_NUM_THREADS=0 so that llvmpipe
// renders on that thread), mean over the rows, on and off; the world error (median over the front rows
// with one) on and off; the drawn picture's difference between the runs (mean absolute difference over the pixels
// and the back frames, 8-bit levels, and the fraction of pixels more than 8 levels apart); what the policy left out
// (the log's left_out, each with the share of the kind's frames that left it out).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

namespace facelight::eval {

struct PolicyOptions {
  std::string scenario;
  std::filesystem::path on, off;
  std::filesystem::path csv, md, summary;
  bool append = false;
};

CLI::App* addPolicyCommand(CLI::App& app, PolicyOptions& o);
int runPolicy(const PolicyOptions& o);

}  // namespace facelight::eval
