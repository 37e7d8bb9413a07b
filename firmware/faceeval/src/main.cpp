// facelight-faceeval: how well and how fast the face detectors find the Yale B faces.
//
//   facelight-faceeval yaleb --data DIR [--pad W H] [--pad-mode gray|replicate] [--every K] [--combo NAME]...
//                            [--report DIR]
//   facelight-faceeval track --data DIR [--every K] [--detect-every N]... [--report DIR]
//   facelight-faceeval boxes --data DIR
#include <CLI/CLI.hpp>
#include <iostream>

#include "study.hpp"

int main(int argc, char** argv) {
  using namespace facelight;
  CLI::App app{"facelight-faceeval: face detection rate, landmark consistency and speed on Yale B crops"};
  app.require_subcommand(1);
  faceeval::StudyOptions opt;
  std::vector<int> pad{640, 480};
  std::string padMode = "gray";
  std::vector<int> detectEvery{1, 5, 10, 30};
  auto common = [&](CLI::App* sub) {
    sub->add_option("--data", opt.data, "dataset folder laid out like ../shared/data/yaleb-dev")->required();
    sub->add_option("--pad", pad, "frame W H each 168x192 crop is centred in")->expected(2);
    sub->add_option("--pad-mode", padMode, "what fills the frame around the crop: gray (128) or replicate (edges)")
        ->check(CLI::IsMember({"gray", "replicate"}));
    sub->add_option("--every", opt.every, "use every k-th image of each subject")->check(CLI::PositiveNumber);
    sub->add_option("--report", opt.report, "folder for the Markdown and CSV reports");
  };
  auto* yaleb = app.add_subcommand("yaleb", "detection rate of every detector x pre-processing combination");
  common(yaleb);
  yaleb->add_option("--combo", opt.combos,
                    "combination(s) to run, e.g. dlib/none, haar/gamma0.5+clahe2, dlib/clahe2+refine, "
                    "dlib/x0.5, dlib/none+thr-0.5, dlib/clahe2+lmraw (default: the standard list)");
  auto* track = app.add_subcommand("track", "detect every N frames and track between: error and time");
  common(track);
  track->add_option("--detect-every", detectEvery, "detection intervals to compare")->check(CLI::PositiveNumber);
  auto* boxes = app.add_subcommand("boxes", "mean detector boxes and landmarks on the frontal-lit crops");
  common(boxes);
  CLI11_PARSE(app, argc, argv);
  opt.padWidth = pad[0];
  opt.padHeight = pad[1];
  opt.padMode = padMode == "replicate" ? face::PadMode::Replicate : face::PadMode::MidGray;
  if (yaleb->parsed()) return faceeval::runYalebStudy(opt);
  if (track->parsed()) return faceeval::runTrackStudy(opt, detectEvery);
  return faceeval::runBoxes(opt);
}
