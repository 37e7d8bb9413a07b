// facelight-stageeval: error against run time of the stages the report lacks, each as a sweep over the stage's own
// knobs, written as DIR/<stage>.csv (setting,is_default,error,error_unit,cpu_ms, then the stage's columns) and
// DIR/<stage>.md (the command, the inputs, the table). Progress on stderr. Exit 2 on bad input.
//
//   facelight-stageeval tonemap --out DIR [--size smoke|report] [--probes DIR]   Reinhard 2002 (render/tonemap)
//   facelight-stageeval pose-filter --out DIR [--size smoke|report]              marker pose filter (tracking)
//
// --size smoke: tiny inputs, few repetitions (seconds; what tests/stageeval runs); report (default): 1280x720
// frames, a 60 s trajectory (under a minute each).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "stageeval.hpp"

namespace fs = std::filesystem;
namespace se = facelight::stageeval;

namespace {

/// The command line as typed, the program by its name alone, for the .md's first line.
std::string commandLine(int argc, char** argv) {
  std::string s = "facelight-stageeval";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    s += " " + (a.find_first_of(" \t'\"") == std::string::npos ? a : "'" + a + "'");
  }
  return s;
}

int finish(const facelight::Result<se::Table>& table, const fs::path& out, const std::string& stem,
           const std::string& command) {
  if (!table) {
    std::fprintf(stderr, "facelight-stageeval %s: %s\n", stem.c_str(), table.error().message.c_str());
    return 1;
  }
  if (facelight::Status s = se::writeTable(out, stem, command, *table); !s) {
    std::fprintf(stderr, "facelight-stageeval: %s\n", s.error().message.c_str());
    return 2;
  }
  std::fprintf(stderr, "wrote %s and %s\n", (out / (stem + ".csv")).c_str(), (out / (stem + ".md")).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight-stageeval: error against run time of one stage, as a sweep over its knobs (CSV + Markdown)"};
  app.require_subcommand(1);
  std::string out, size = "report";
  std::string probes = std::string(FACELIGHT_SHARED_DIR) + "/data/probes";
  auto common = [&](CLI::App* sub) {
    sub->add_option("--out", out, "output folder (made if absent)")->required();
    sub->add_option("--size", size, "smoke: seconds, tiny inputs; report: the stated sizes")
        ->check(CLI::IsMember({"smoke", "report"}))
        ->capture_default_str();
  };
  CLI::App* tonemap = app.add_subcommand("tonemap", "Reinhard global operator: stride, white point, accumulation");
  common(tonemap);
  CLI::Option* probesOpt =
      tonemap->add_option("--probes", probes, "folder of lat-long .hdr probes (absent default: skipped)")
          ->capture_default_str();
  CLI::App* pose = app.add_subcommand("pose-filter", "marker pose filter: process noise, gate, resets, gap");
  common(pose);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints the help, or the error
    return code == 0 ? 0 : 2;
  }
  // A folder named on the command line must exist; the default one may be absent (its probes are then skipped).
  if (probesOpt->count() > 0 && !fs::is_directory(probes)) {
    std::fprintf(stderr, "facelight-stageeval tonemap: --probes %s is not a folder\n", probes.c_str());
    return 2;
  }
  if (facelight::Status s = se::prepareOutputDir(out); !s) {
    std::fprintf(stderr, "facelight-stageeval: %s\n", s.error().message.c_str());
    return 2;
  }
  const se::Size sz = size == "smoke" ? se::Size::Smoke : se::Size::Report;
  const std::string command = commandLine(argc, argv);
  if (tonemap->parsed()) return finish(se::evaluateTonemap({sz, probes}), out, "tonemap", command);
  return finish(se::evaluatePoseFilter(sz), out, "pose_filter", command);
}
