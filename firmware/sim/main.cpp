// facelight-sim: simulated sessions of the unit with ground truth, for hardware-in-the-loop runs of facelightd.
//
//   facelight-sim session --out DIR [--seconds S] [--seed N] [--site LAT,LON[,ELEV]] [--utc ISO8601]
//                         [--subject NAME] [--scenario clear|passing-cloud|low-sun|shade|lamp|night] [--data DIR]
//                         [--board FILE] [--threads N] [--cache DIR] [--force]
//
// Writes DIR/session.flrec (replay it with `facelightd --replay DIR/session.flrec`), DIR/truth.csv, DIR/truth.json,
// DIR/face_model.flfm, the cameras' DIR/front_camera.yaml and DIR/back_camera.yaml, and the virtual grey card's
// DIR/grey_card.flprt and DIR/grey_card.toml (docs/field-session.md). A folder that already holds the same session is
// left as it is.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "session.hpp"

int main(int argc, char** argv) {
  namespace fs = facelight::sim;
  CLI::App app{"facelight-sim: simulated field sessions with ground truth (docs/field-session.md)"};
  app.require_subcommand(1);
  fs::GenerateOptions o;
  o.data = FACELIGHT_DEFAULT_DATA;
  o.board = FACELIGHT_SOURCE_BOARD;
  o.shippedFaceModel = FACELIGHT_SOURCE_FACE_MODEL;
  o.cache = "build/sim-cache";
  o.subject = "yaleB01";
  std::vector<double> site;
  std::string utc, scenario = "clear";
  CLI::App* s = app.add_subcommand("session", "a person at a trench: recording + truth");
  s->add_option("--out", o.out, "the session folder")->required();
  s->add_option("--seconds", o.plan.seconds, "length (the script scales to it)")
      ->check(CLI::Range(2.0, 3600.0))
      ->capture_default_str();
  s->add_option("--seed", o.plan.seed, "noise, texture and stones")->capture_default_str();
  s->add_option("--site", site, "LAT,LON[,ELEVATION_M] (default: the Athenian Agora, 37.9747,23.7223,70)")
      ->delimiter(',');
  s->add_option("--utc", utc, "UTC of the first frame, ISO 8601 (default: the scenario's, on 2026-09-15)");
  s->add_option("--subject", o.subject, "the face: a subject of --data")->capture_default_str();
  s->add_option("--scenario", scenario, "clear | passing-cloud | low-sun | shade | lamp | night")
      ->capture_default_str();
  s->add_option("--data", o.data, "Yale-B-style folder of faces")->capture_default_str();
  s->add_option("--board", o.board, "the board file (mounts, IMU)")->capture_default_str();
  s->add_option("--face-model", o.shippedFaceModel, "the shipped face model (used where it lacks the subject)")
      ->capture_default_str();
  s->add_option("--cache", o.cache, "face models built without the subject")->capture_default_str();
  s->add_option("--threads", o.threads, "render threads (0: one per core; the bytes do not depend on it)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  s->add_option("--skin-tilt", o.skinTilt,
                "the skin's ln(R/B) off the default tint (the unit's skin prior: 0 ± 0.15; + redder)")
      ->check(CLI::Range(-1.0, 1.0))
      ->capture_default_str();
  s->add_flag("--force", o.force, "regenerate even when DIR holds this session already");
  CLI11_PARSE(app, argc, argv);

  auto scen = fs::parseScenario(scenario);
  if (!scen) {
    std::fprintf(stderr, "facelight-sim session: --scenario: %s\n", scen.error().message.c_str());
    return 2;
  }
  o.plan.scenario = *scen;
  if (!site.empty()) {
    if (site.size() < 2 || site.size() > 3 || !(site[0] >= -90 && site[0] <= 90) ||
        !(site[1] >= -180 && site[1] <= 180) || (site.size() == 3 && !(std::abs(site[2]) < 9000))) {
      std::fprintf(stderr,
                   "facelight-sim session: --site LAT,LON[,ELEV]: latitude in [-90, 90], longitude in "
                   "[-180, 180], elevation in metres (|e| < 9000)\n");
      return 2;
    }
    o.plan.latitude_deg = site[0];
    o.plan.longitude_deg = site[1];
    if (site.size() == 3) o.plan.elevation_m = site[2];
  }
  if (!utc.empty()) {
    auto t = facelight::geo::parseIso8601(utc);
    if (!t) {
      std::fprintf(stderr, "facelight-sim session: --utc: %s\n", t.error().message.c_str());
      return 2;
    }
    o.plan.utc = *t;
  }
  return fs::generateSession(o);
}
