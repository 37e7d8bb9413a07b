// facelight-eval: evaluations of the estimators against data with known light.
//
//   facelight-eval yaleb --data ../shared/data/yaleb-dev [--align crop|detect] [--estimator NAME]...
//                        [--json FILE] [--report DIR] [--folds K] [--no-sweep]
//
// yaleb: leave-subjects-out (default: one fold per subject) over every flash image; prints the tables, and with
// --report writes report.md, sweep.csv, sweep.md and pareto.png (error against run time over the knob sweep).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "calibration_eval.hpp"
#include "daemon_study.hpp"
#include "direction_map_study.hpp"
#include "facelight/daemon/front_path.hpp"
#include "facelight/datasets/progress.hpp"
#include "facelight/face/preprocess.hpp"
#include "facelight/light/shading_estimator.hpp"
#include "facelight/light/thesis_estimator.hpp"
#include "policy_eval.hpp"
#include "report.hpp"
#include "session_eval.hpp"
#include "synth_eval.hpp"

using namespace facelight;

namespace {

std::string fmtGain(double g) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", g);
  return b;
}

double nowMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

eval::EstimatorConfig shading(const std::string& knobs, light::ShadingSettings s, double scale = 0.5) {
  return {"shading", knobs,
          [s](const light::FaceModel& m) { return std::make_unique<light::ShadingEstimator>(m, s, nowMs); }, scale,
          nullptr};
}
eval::EstimatorConfig shadingWithMap(eval::EstimatorConfig c, const light::DirectionMap& map) {
  if (!map.empty()) c.directionMap = std::make_shared<const light::DirectionMap>(map);
  return c;
}
eval::EstimatorConfig thesis(const std::string& knobs, light::ThesisSettings s, double scale = 0.5) {
  return {"thesis", knobs,
          [s](const light::FaceModel& m) { return std::make_unique<light::ThesisEstimator>(m, s, nowMs); }, scale,
          nullptr};
}
eval::EstimatorConfig frontal() {
  return {"frontal", "default", [](const light::FaceModel&) { return std::make_unique<light::FrontalGuess>(); }, 0.5,
          nullptr};
}

// The knob sweep: each point changes one knob from the default.
std::vector<eval::EstimatorConfig> sweep(const std::vector<std::string>& names) {
  std::vector<eval::EstimatorConfig> out;
  auto want = [&](const char* n) { return std::find(names.begin(), names.end(), n) != names.end(); };
  if (want("shading")) {
    for (double scale : {0.25, 0.75}) out.push_back(shading("scale=" + std::to_string(scale).substr(0, 4), {}, scale));
    for (int stride : {1, 3, 4}) {
      light::ShadingSettings s;
      s.stride = stride;
      s.coarseStride = std::max(stride, 4);
      out.push_back(shading("stride=" + std::to_string(stride), s));
    }
    for (int order : {0, 2}) {
      light::ShadingSettings s;
      s.ambientOrder = order;
      out.push_back(shading("sh_order=" + std::to_string(order), s));
    }
    for (int dirs : {60, 500}) {
      light::ShadingSettings s;
      s.coarseDirections = dirs;
      out.push_back(shading("coarse_dirs=" + std::to_string(dirs), s));
    }
    // One knob away from the defaults.
    auto point = [&](const char* label, const std::function<void(light::ShadingSettings&)>& change) {
      light::ShadingSettings s;
      change(s);
      out.push_back(shading(label, s));
    };
    point("no_cast_shadows", [](auto& s) { s.castShadows = false; });
    point("irls=0", [](auto& s) { s.irlsRounds = 0; });
    point("terminator=0", [](auto& s) { s.terminatorOffset = 0; });
    point("terminator=0.2", [](auto& s) { s.terminatorOffset = 0.2; });
    point("search=pattern", [](auto& s) { s.levenbergMarquardt = false; });
    point("shape_modes=0", [](auto& s) { s.shapeModes = 0; });
  }
  if (want("thesis")) {
    for (int d : {0, 5, 15}) {
      light::ThesisSettings s;
      s.bilateralDiameter = d;
      out.push_back(thesis("bilateral_d=" + std::to_string(d), s));
    }
    for (double sc : {10.0, 80.0}) {
      light::ThesisSettings s;
      s.bilateralSigmaColor = sc;
      out.push_back(thesis("sigma_color=" + std::to_string(static_cast<int>(sc)), s));
    }
    {
      light::ThesisSettings s;
      s.stride = 2;
      out.push_back(thesis("stride=2", s));
    }
    for (int it : {5, 20}) {
      light::ThesisSettings s;
      s.fcm.maxIterations = it;
      out.push_back(thesis("fcm_iter=" + std::to_string(it), s));
    }
    out.push_back(thesis("scale=0.25", {}, 0.25));
  }
  return out;
}

// --set key=value: one shading knob away from its default (experiments without a rebuild). Returns an error text.
std::string applyKnob(light::ShadingSettings& s, datasets::FaceModelBuildSettings& b, double& scale,
                      const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) return "--set wants key=value, got '" + kv + "'";
  const std::string k = kv.substr(0, eq);
  double v = 0;
  try {
    std::size_t used = 0;
    v = std::stod(kv.substr(eq + 1), &used);
    if (used != kv.size() - eq - 1) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    return "--set " + k + ": '" + kv.substr(eq + 1) + "' is not a number";
  }
  const int i = static_cast<int>(v);
  const std::map<std::string, std::function<void()>> knobs = {
      {"stride", [&] { s.stride = i; }},
      {"coarse_stride", [&] { s.coarseStride = i; }},
      {"coarse_dirs", [&] { s.coarseDirections = i; }},
      {"sh_order", [&] { s.ambientOrder = i; }},
      {"ridge", [&] { s.ambientRidge = v; }},
      {"refine_with_ambient", [&] { s.refineWithAmbient = i != 0; }},
      {"cast_shadows", [&] { s.castShadows = i != 0; }},
      {"reliability", [&] { s.useReliability = i != 0; }},
      {"shape_modes", [&] { s.shapeModes = i; }},
      {"shape_iterations", [&] { s.shapeIterations = i; }},
      {"horizon_bins", [&] { s.horizonBins = i; }},
      {"irls", [&] { s.irlsRounds = i; }},
      {"tukey_c", [&] { s.tukeyC = v; }},
      {"terminator", [&] { s.terminatorOffset = v; }},
      {"saturated_at", [&] { s.saturatedAt = v; }},
      {"min_step_deg", [&] { s.minStep_deg = v; }},
      {"max_lights", [&] { s.maxLights = i; }},
      {"lm", [&] { s.levenbergMarquardt = i != 0; }},
      {"register_px", [&] { s.registrationRadius_px = i; }},
      {"model_spread", [&] { s.modelSpread_deg = v; }},
      {"lateral_relief", [&] { s.lateralRelief = v; }},
      {"lm_iterations", [&] { s.lmIterations = i; }},
      {"gamma", [&] { s.prepare.inputGamma = v; }},
      {"model_scale", [&] { scale = v; }},
      {"model_modes", [&] { b.mean.modes = i; }},
      {"model_register", [&] { b.registerLandmarks = i != 0; }},
      {"model_register_lambda", [&] { b.registerLambda = v; }},
      {"model_align_rotation", [&] { b.alignRotation = i; }},
      {"model_min_agreement", [&] { b.mean.minNormalAgreement = v; }},
      {"model_min_valid", [&] { b.mean.minValidFraction = v; }},
  };
  const auto it = knobs.find(k);
  if (it == knobs.end()) {
    std::string names;
    for (const auto& [n, f] : knobs) names += " " + n;
    return "--set: unknown knob '" + k + "'; knobs:" + names;
  }
  if (k == "model_align_rotation" && (v != i || i < 0 || i > 2))
    return "--set model_align_rotation: 0 (off), 1 (pitch only) or 2 (any rotation), got '" + kv.substr(eq + 1) + "'";
  it->second();
  return {};
}

bool writeFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  return static_cast<bool>(f);
}

// The reading a direction map is learnt for and applied to (DirectionMap::learntFor): the shading fit's knobs and scale
// and the user's frames.
std::string readingKey(const std::string& knobs, double scale, const eval::UserShapeSettings& shape,
                       const eval::UserFaceSettings& face, bool faceDepth) {
  char b[512];
  std::snprintf(b, sizeof b,
                "shading knobs=%s scale=%g user_shape=%d lambda=%g pose_gain=%g,%g pose_weights=%g,%g,%g,%g,%g "
                "user_face=%d iterations=%d prior=%g depth=%d",
                knobs.c_str(), scale, shape.frames, shape.lambda, shape.yawGain, shape.pitchGain, shape.poseWeights.jaw,
                shape.poseWeights.brows, shape.poseWeights.nose, shape.poseWeights.eyes, shape.poseWeights.mouth,
                face.frames, face.iterations, face.solve.prior, faceDepth ? 1 : 0);
  return b;
}

// --direction-map nested: the row of the shading fit through each subject's nested map (direction_map_study.hpp),
// appended to `main`; --direction-map-out FILE: the map for a model of all the subjects, from `shadingRun`.
Status writeDirectionMaps(eval::YaleEvaluation& ev, const eval::ConfigResult& shadingRun,
                          std::vector<eval::ConfigResult>& main, bool nested, const std::string& out,
                          const std::string& data, const std::string& reading, const eval::UserShapeSettings& userShape,
                          const eval::UserFaceSettings& userFace) {
  const light::DirectionMapSettings settings;
  if (!out.empty()) {
    std::vector<const eval::ImageResult*> images;
    std::string names;
    for (const auto& r : shadingRun.images) images.push_back(&r);
    for (const auto& subj : ev.dataset().subjects) names += (names.empty() ? "" : ",") + subj.name;
    if (!ev.leaveOneOut())
      return makeError("--direction-map-out learns from each subject read by the model without it alone (--folds 0)");
    auto map = eval::learnDirectionMap(images, settings);
    if (!map) return map.error();
    char prov[512];
    std::snprintf(prov, sizeof prov,
                  "facelight-eval yaleb --direction-map-out: the shading fit's estimates of %s's subjects (%s), each "
                  "read by the model without it (user shape %d, user pitch gain %.2f, user face %d frames), for the "
                  "model of all of them; ridge %g",
                  std::filesystem::path(data).filename().string().c_str(), names.c_str(), userShape.frames,
                  userShape.pitchGain, userFace.frames, settings.ridge);
    map->provenance = prov;
    map->learntFor = reading;
    if (!writeFile(out, map->toText())) return makeError("cannot write " + out);
    std::printf("direction map: %s (%zu support directions)\n", out.c_str(), map->support().size());
  }
  if (nested) {
    const std::size_t rounds = eval::roundRobinRounds(ev.dataset().subjects.size());
    std::printf("direction map: %zu rounds of pair models (each subject's map from the others read without both)\n",
                rounds);
    std::fflush(stdout);
    datasets::ProgressBar bar("direction map, pair models", rounds);
    auto study = eval::nestedDirectionMap(ev, shadingRun.config, shadingRun, settings, &userShape, &userFace,
                                          [&](std::size_t d, std::size_t) { bar.update(d); });
    bar.finish();
    if (!study) return study.error();
    std::vector<double> c = study->correction_deg;
    std::sort(c.begin(), c.end());
    const std::size_t minPairs = *std::min_element(study->pairsLearnt.begin(), study->pairsLearnt.end());
    std::printf(
        "direction map: %zu pair models; each map from >= %zu estimates; corrections median %.2f°, p90 %.2f°, max "
        "%.2f° (clamp %.0f°)\n",
        study->pairModels, minPairs, c.empty() ? 0.0 : c[c.size() / 2], c.empty() ? 0.0 : c[c.size() * 9 / 10],
        c.empty() ? 0.0 : c.back(), settings.maxCorrection_deg);
    main.push_back(std::move(study->mapped));  // last: shadingRun may be an element of main
  }
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"facelight evaluations"};
  app.require_subcommand(1);
  auto* y = app.add_subcommand("yaleb", "light estimators on an Extended-Yale-B-style folder, leave-subjects-out");
  std::string data, align = "crop", json, report;
  std::vector<std::string> names;
  int folds = 0;
  int threads = 1;
  bool noSweep = false;
  y->add_option("--data", data, "dataset folder")->required();
  y->add_option("--align", align, "crop: the aligned crops; detect: the project's detector aligns the face")
      ->check(CLI::IsMember({"crop", "detect"}));
  y->add_option("--estimator", names, "estimators to run (shading, thesis, frontal); default: all")
      ->check(CLI::IsMember({"shading", "thesis", "frontal"}));
  y->add_option("--json", json, "write the default settings' summary as JSON");
  y->add_option("--report", report, "folder for report.md, sweep.csv, sweep.md, pareto.png");
  y->add_option("--folds", folds, "leave-subjects-out folds (0: one per subject)");
  y->add_flag("--no-sweep", noSweep, "skip the knob sweep");
  y->add_option("--threads", threads,
                "subjects read at once, each on its own thread (default 1, every ms one core's; the errors are the "
                "same for any count)")
      ->check(CLI::Range(1, 1024));
  std::string modelFile = "auto";
  y->add_option("--model", modelFile,
                "FILE: read every image with this face model, for faces it does not hold (refused if its provenance "
                "names a subject of the data; no photometric stereo of the data, so any lights and any number of "
                "images); folds: leave-subjects-out models built from the data; auto (default): the shipped model "
                "(assets/face_model.flfm) where none of the data's subjects is in it, else folds");
  std::string lightsOut = "none";
  y->add_option("--lights-out", lightsOut,
                "other: leave-lights-out, the flash directions split in two interleaved halves, each image read with "
                "the face model built from the other half's photometric stereo (never a light its model was built "
                "with); same: the control, read with its own half's; none (default): every light")
      ->check(CLI::IsMember({"none", "other", "same"}));
  eval::UserShapeSettings userShape;
  y->add_option("--user-shape", userShape.frames,
                "--align crop: read each face through this user's shape, the median landmarks of K other frames of "
                "the same subject (no light known; 0: off)")
      ->check(CLI::Range(0, 63));
  y->add_option("--user-shape-lambda", userShape.lambda, "the user shape's thin-plate smoothing (default 1000)")
      ->check(CLI::PositiveNumber);
  std::vector<double> userPoseGain{0, 0};
  y->add_option("--user-pose-gain", userPoseGain,
                "with --user-shape: turn the model by the user landmarks' head pose, yaw and pitch shrunk by these "
                "gains (default 0 0: off)")
      ->expected(2)
      ->check(CLI::Range(0.0, 1.0));
  std::vector<double> userPoseWeights{2.0, 0.5, 1.0, 2.0, 0.0};
  y->add_option("--user-pose-weights", userPoseWeights,
                "the user pose's landmark group weights: jaw brows nose eyes mouth (default 2 0.5 1 2 0)")
      ->expected(5)
      ->check(CLI::NonNegativeNumber);
  eval::UserFaceSettings userFace;
  y->add_option("--user-face", userFace.frames,
                "--align crop: read each face through this user's own normals and albedo, learnt from K other frames "
                "of the same subject by uncalibrated photometric stereo (no light known; 0: off)")
      ->check(CLI::Range(0, 31));
  y->add_option("--user-face-iterations", userFace.iterations, "alternations of lights and face (default 1)")
      ->check(CLI::Range(1, 10));
  y->add_option("--user-face-prior", userFace.solve.prior, "the mean face's weight, in frames (default 0.25)")
      ->check(CLI::PositiveNumber);
  bool userFaceNoDepth = false;
  y->add_flag("--user-face-no-depth", userFaceNoDepth, "keep the model's depth (cast shadows) with --user-face");
  std::vector<int> calibrateK;
  y->add_option("--calibrate", calibrateK,
                "per-user calibration study: K frames per subject with a known light calibrate the user (e.g. 1 3 10)")
      ->check(CLI::PositiveNumber);
  bool daemonStudy = false;
  y->add_flag("--daemon", daemonStudy,
              "instead: the unit's own front path (facelightd: detect + track, landmark pose, the user learnt from the "
              "frames) over each subject's images as one stream, against the same stream without learning");
  int daemonSunPairs = 10;
  y->add_option("--daemon-sun", daemonSunPairs,
                "with --daemon: also the path calibrating the user's pitch from the sun (a site and clock known), "
                "reported on the frames after this many pairs (0: off; default 10)")
      ->check(CLI::NonNegativeNumber);
  std::vector<std::string> knobs;
  y->add_option("--set", knobs, "shading/model knob key=value for the default run (e.g. sh_order=2); repeatable");
  eval::DetectSettings detect;
  std::vector<int> pad{640, 480};
  // The head pose. Measured on yaleb-dev (`--align detect --folds 3`, extra median error over crop alignment on the
  // same found faces): roll only +0.71°, PnP with an assumed 60° camera (gains 1) +1.28°, weak perspective (gains 1)
  // +0.64°, weak perspective with yaw gain 0.5 and pitch gain 0.75 +0.10° (7.84° against 7.75°). PnP's assumed
  // camera tilts the pitch (−4.4° mean on these padded crops against −0.1° by weak perspective); the landmarks' pitch
  // is noisy (4–6° within a subject, whose head does not move, against ≈ 6° between subjects), hence the gains.
  // Default: detect → wp; crop → frontal (the estimator alone); `--align crop --pose wp` reads the crop's alignment
  // with the landmarks' rotation (6.52° / 15.44° against 7.25° / 15.79° read frontal).
  std::string padMode = "gray", pose = "default";
  y->add_option("--pad", pad, "--align detect: frame W H each crop is centred in")->expected(2);
  y->add_option("--pad-mode", padMode, "--align detect: gray (128) or replicate (edges) around the crop")
      ->check(CLI::IsMember({"gray", "replicate"}));
  y->add_option("--pose", pose,
                "wp (3-D head pose from the landmarks by weak perspective; the default with --align detect), pnp "
                "(perspective-n-point with an assumed 60° camera) or roll (in-plane only; the default with --align "
                "crop, where it means frontal). With --align crop, wp and pnp give the rotation only (the crop's "
                "alignment kept).")
      ->check(CLI::IsMember({"pnp", "wp", "roll", "default"}));
  std::vector<double> poseGain{0.5, 0.75};
  y->add_option("--pose-gain", poseGain,
                "--pose pnp|wp: yaw and pitch gains towards frontal (face::shrinkHeadPose; default 0.5 0.75)")
      ->expected(2)
      ->check(CLI::Range(0.0, 1.0));
  std::string directionMap = "auto", directionMapOut;
  y->add_option("--direction-map", directionMap,
                "nested: also the shading fit's directions through the direction map, each subject's learnt from the "
                "other subjects' estimates by the models holding neither (a round-robin of pair models: n - 1 more "
                "runs; docs/face-model.md); FILE: the shading fit reads through this map (with --model, the map "
                "learnt for that model); auto (default): the shipped assets/direction_map.fldm where the shipped "
                "model reads and the reading is the one it was learnt for; none");
  y->add_option("--direction-map-out", directionMapOut,
                "write the direction map for a model of all the data's subjects (assets/face_model.flfm), learnt "
                "from this run's shading estimates (one fold per subject)");
  // facelight-eval synth (synth_eval.hpp): rendered faces with continuous, multiple and ambient light, rotated heads.
  eval::SynthOptions synthOptions;
  auto* synthCommand = eval::addSynthCommand(app, synthOptions);
  // facelight-eval session (session_eval.hpp): a field session's truth against facelightd's --log-json.
  eval::SessionOptions sessionOptions;
  auto* sessionCommand = eval::addSessionCommand(app, sessionOptions);
  // facelight-eval scene-policy (policy_eval.hpp): the scene policy's savings and costs from two replays.
  eval::PolicyOptions policyOptions;
  auto* policyCommand = eval::addPolicyCommand(app, policyOptions);
  CLI11_PARSE(app, argc, argv);
  if (sessionCommand->parsed()) return eval::runSession(sessionOptions);
  if (policyCommand->parsed()) return eval::runPolicy(policyOptions);
  if (synthCommand->parsed()) {
    datasets::FaceModelBuildSettings unusedBuild;
    double unusedScale = 1;
    for (const auto& kv : synthOptions.knobs) {
      if (kv.rfind("model_", 0) == 0) {
        std::fprintf(stderr, "facelight-eval synth: --set %s: model knobs apply to yaleb only\n", kv.c_str());
        return 2;
      }
      if (const std::string err = applyKnob(synthOptions.shading, unusedBuild, unusedScale, kv); !err.empty()) {
        std::fprintf(stderr, "facelight-eval synth: %s\n", err.c_str());
        return 2;
      }
    }
    return eval::runSynth(synthOptions);
  }

  auto ds = datasets::scanYaleDataset(data);
  if (!ds) {
    std::fprintf(stderr, "facelight-eval: %s\n", ds.error().message.c_str());
    return 1;
  }
  std::printf("dataset %s: %zu subjects, %zu flash images, %zu flagged bad files skipped on purpose; angles from %s\n",
              data.c_str(), ds->subjects.size(), ds->imageCount(), ds->badCount(),
              ds->fromManifest ? "MANIFEST.csv" : "the file names");
  if (ds->unlisted > 0)
    std::printf("dataset %s: %zu .pgm files in the subject folders are not in MANIFEST.csv: not read\n", data.c_str(),
                ds->unlisted);
  light::ShadingSettings shadingDefaults;
  datasets::FaceModelBuildSettings build;
  double shadingScale = 0.5;
  for (const auto& kv : knobs) {
    if (const auto err = applyKnob(shadingDefaults, build, shadingScale, kv); !err.empty()) {
      std::fprintf(stderr, "facelight-eval: %s\n", err.c_str());
      return 2;
    }
  }
  std::string knobText = knobs.empty() ? "default" : "";
  for (const auto& kv : knobs) knobText += (knobText.empty() ? "" : ",") + kv;
  const eval::LightSplit split = lightsOut == "other"  ? eval::LightSplit::Other
                                 : lightsOut == "same" ? eval::LightSplit::Same
                                                       : eval::LightSplit::None;
  if (split != eval::LightSplit::None && daemonStudy) {
    std::fprintf(stderr, "facelight-eval: --lights-out is not measured with --daemon (one model per stream)\n");
    return 2;
  }
  // Which model reads the data: the rule — one model, never holding the subjects it reads; folds built
  // from the data where it is the folder the model was built from.
  std::string needsFolds;  // an option that builds its models from the data
  if (split != eval::LightSplit::None) needsFolds = "--lights-out builds its models from the data";
  if (y->count("--folds")) needsFolds = "--folds splits the data for models built from it";
  for (const auto& kv : knobs)
    if (kv.starts_with("model_") && !kv.starts_with("model_scale="))
      needsFolds = "--set " + kv + " changes how a model is built";
  std::optional<light::FaceModel> external;
  bool shippedModel = false;  // --model auto chose assets/face_model.flfm
  std::string modelText;      // said with the folds' line
  if (modelFile == "auto") {
    const std::string shipped = FACELIGHT_SOURCE_FACE_MODEL;
    if (!needsFolds.empty()) {
      modelText = "leave-subjects-out models (" + needsFolds + ")";
    } else if (auto m = daemon::loadFaceModelFile(shipped); !m) {
      modelText = "leave-subjects-out models (the shipped model: " + m.error().message + ")";
    } else if (const std::string in = eval::YaleEvaluation::subjectsInModel(*ds, *m); !in.empty()) {
      modelText = "leave-subjects-out models (the shipped model holds " + in + ")";
    } else {
      modelText = "the shipped model " + shipped + " (none of the data's subjects in it)";
      external = std::move(*m);
      shippedModel = true;
    }
  } else if (modelFile != "folds") {
    if (!needsFolds.empty()) {
      std::fprintf(stderr, "facelight-eval: --model reads with a model already built: %s\n", needsFolds.c_str());
      return 2;
    }
    auto m = daemon::loadFaceModelFile(modelFile);
    if (!m) {
      std::fprintf(stderr, "facelight-eval: %s\n", m.error().message.c_str());
      return 1;
    }
    modelText = "the face model " + modelFile + " (none of the data's subjects in it)";
    external = std::move(*m);
  } else {
    modelText = "leave-subjects-out models (--model folds)";
  }
  auto ev = external ? eval::YaleEvaluation::prepareWithModel(*ds, std::move(*external))
                     : eval::YaleEvaluation::prepare(*ds, folds, build, split);
  if (!ev) {
    std::fprintf(stderr, "facelight-eval: %s\n", ev.error().message.c_str());
    return 1;
  }
  std::printf("read with %s\n", modelText.c_str());  // once the model is known to hold none of the subjects
  ev->setThreads(threads);
  if (threads > 1)
    std::printf("%d subjects read at once (each frame's ms measured on its own thread while the others ran)\n",
                threads);
  if (daemonStudy) {
    eval::DaemonStudySettings study;
    study.modelScale = shadingScale;
    if (y->count("--user-shape")) study.userShapeFrames = userShape.frames;
    if (y->count("--user-face")) study.userFaceFrames = userFace.frames;
    study.sunPairs = daemonSunPairs;
    return eval::runDaemonStudy(*ev, study, report, json);
  }
  if (pose == "default") pose = align == "detect" ? "wp" : "roll";
  if ((userShape.frames > 0 || userFace.frames > 0) && align != "crop") {
    std::fprintf(stderr,
                 "facelight-eval: --user-shape and --user-face are measured in crop frames: use them with --align "
                 "crop\n");
    return 2;
  }
  userFace.solve.integrateDepth = !userFaceNoDepth;
  userShape.yawGain = userPoseGain[0];
  userShape.pitchGain = userPoseGain[1];
  userShape.poseWeights = {userPoseWeights[0], userPoseWeights[1], userPoseWeights[2],
                           userPoseWeights[3], userPoseWeights[4], 0.0};
  if (userShape.frames > 0) {
    if (auto st = ev->prepareLandmarks(); !st) {
      std::fprintf(stderr, "facelight-eval: --user-shape: %s\n", st.error().message.c_str());
      return 1;
    }
  }
  const bool posing = pose == "pnp" || pose == "wp";
  const bool detecting = align == "detect" || posing;
  detect.pose.weakPerspective = pose == "wp";
  detect.pose.yawGain = poseGain[0];
  detect.pose.pitchGain = poseGain[1];
  detect.poseOnly = align == "crop";
  if (detecting) {
    detect.frameWidth = pad[0];
    detect.frameHeight = pad[1];
    detect.replicateBorder = padMode == "replicate";
    detect.headPose = posing;
    // facelight-faceeval's best combination on these crops (99.3 % found): gamma 0.5 + CLAHE 2, threshold −1;
    // plain dlib behind it.
    eval::DetectSettings::Stage lifted, plain;
    lifted.preprocess.gamma = 0.5;
    lifted.preprocess.claheClip = 2.0;
    lifted.adjustThreshold = -1.0;
    detect.stages = {lifted, plain};
    if (auto st = ev->prepareDetection(); !st) {
      std::fprintf(stderr, "facelight-eval: %s\n", st.error().message.c_str());
      return 1;
    }
  }
  const std::string detectText =
      "each crop centred in a " + std::to_string(pad[0]) + "x" + std::to_string(pad[1]) + " frame (" + padMode +
      " around it); dlib HOG + 68 landmarks, stages gamma0.5+clahe2+thr-1 → none; pose " + pose +
      (posing ? " (yaw gain " + fmtGain(poseGain[0]) + ", pitch gain " + fmtGain(poseGain[1]) + ")" : "");
  const std::string alignText = !detecting        ? "crop (each image is the dataset's aligned crop)"
                                : detect.poseOnly ? "crop + head rotation from landmarks (the crop's alignment; " +
                                                        detectText + "; a missed face is read frontal)"
                                                  : "detect: " + detectText;
  if (ev->external())
    std::printf("one face model for every subject; align=%s\n", alignText.c_str());
  else
    std::printf(
        "%zu leave-subjects-out folds%s; align=%s; model %s\n", ev->foldDescriptions().size(),
        split == eval::LightSplit::Other  ? " x 2 halves of the lights (each image read with the other half's model)"
        : split == eval::LightSplit::Same ? " x 2 halves of the lights (each image read with its own half's model)"
                                          : "",
        alignText.c_str(), build.registerLandmarks ? "registered by the subjects' landmarks" : "unregistered");
  if (userShape.frames > 0)
    std::printf("user shape: median landmarks of %d other frames of the same subject (thin-plate lambda %g)\n",
                userShape.frames, userShape.lambda);
  if (userFace.frames > 0)
    std::printf("user face: normals and albedo from %d other frames of the same subject (%d alternations, prior %g)\n",
                userFace.frames, userFace.iterations, userFace.solve.prior);
  if (names.empty()) names = {"shading", "thesis", "frontal"};
  const bool nestedMap = directionMap == "nested";
  if ((nestedMap || !directionMapOut.empty()) && (detecting || split != eval::LightSplit::None || ev->external() ||
                                                  std::find(names.begin(), names.end(), "shading") == names.end())) {
    std::fprintf(stderr,
                 "facelight-eval: --direction-map nested and --direction-map-out learn from the shading fit's "
                 "leave-subjects-out estimates: --estimator shading, --align crop without --pose, no --lights-out, "
                 "the models built from the data (--model folds)\n");
    return 2;
  }
  light::DirectionMap fileMap;
  const std::string reading = readingKey(knobText, shadingScale, userShape, userFace, userFace.solve.integrateDepth);
  if (directionMap == "auto") {
    directionMap = "none";
    if (shippedModel) {
      std::ifstream in(FACELIGHT_SOURCE_DIRECTION_MAP);
      std::stringstream text;
      text << in.rdbuf();
      auto map = light::DirectionMap::fromText(text.str());
      if (map && map->learntFor == reading) {
        directionMap = FACELIGHT_SOURCE_DIRECTION_MAP;
      } else {
        std::printf("direction map: none (%s)\n",
                    !map ? map.error().message.c_str() : "the shipped map is learnt for another reading");
      }
    }
  }
  if (directionMap != "none" && !nestedMap) {
    if (!ev->external()) {
      std::fprintf(stderr,
                   "facelight-eval: --direction-map %s: a map is its model's, and these models are built from the "
                   "data (read with --model FLFM, the model the map was learnt for)\n",
                   directionMap.c_str());
      return 2;
    }
    std::ifstream in(directionMap);
    std::stringstream text;
    text << in.rdbuf();
    auto map = in ? light::DirectionMap::fromText(text.str()) : Result<light::DirectionMap>(makeError("unreadable"));
    if (!map) {
      std::fprintf(stderr, "facelight-eval: %s: %s\n", directionMap.c_str(), map.error().message.c_str());
      return 2;
    }
    fileMap = std::move(*map);
    std::printf("direction map: %s (%s)\n", directionMap.c_str(), fileMap.provenance.c_str());
  }
  std::vector<eval::EstimatorConfig> defaults;
  for (const auto& n : names)
    defaults.push_back(n == "shading"  ? shadingWithMap(shading(knobText, shadingDefaults, shadingScale), fileMap)
                       : n == "thesis" ? thesis("default", {})
                                       : frontal());

  std::vector<eval::ConfigResult> main, all, cropRuns;
  for (const auto& c : defaults) {
    datasets::ProgressBar bar(c.name, ev->imageCount());
    main.push_back(ev->run(
        c, [&](std::size_t d, std::size_t) { bar.update(d); }, detecting ? &detect : nullptr, &userShape, &userFace));
  }
  if (nestedMap || !directionMapOut.empty()) {
    const auto shadingRun =
        std::find_if(main.begin(), main.end(), [](const auto& r) { return r.config.name == "shading"; });
    if (Status ok =
            writeDirectionMaps(*ev, *shadingRun, main, nestedMap, directionMapOut, data, reading, userShape, userFace);
        !ok) {
      std::fprintf(stderr, "facelight-eval: %s\n", ok.error().message.c_str());
      return 1;
    }
  }
  std::string tables = eval::markdownTables(main);
  if (detecting) {
    for (const auto& c : defaults) cropRuns.push_back(ev->run(c, {}));
    tables = eval::detectionTables(main, cropRuns, detect.poseOnly) + "\n" + tables;
  }
  if (!calibrateK.empty()) {
    for (const auto& r : main) {
      if (r.config.name == "frontal") continue;
      tables += "\n" + eval::calibrationMarkdown(r.config.name, eval::userCalibrationStudy(r, calibrateK, 5, 1));
    }
  }
  std::printf("\n%s\n", tables.c_str());
  all = main;
  if (!noSweep && !report.empty() && !detecting) {
    const auto points = sweep(names);
    datasets::ProgressBar bar("sweep", points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      all.push_back(ev->run(points[i], {}));
      bar.update(i + 1);
    }
  }
  if (!json.empty() && !writeFile(json, eval::summaryJson(main, cropRuns))) {
    std::fprintf(stderr, "facelight-eval: cannot write %s\n", json.c_str());
    return 1;
  }
  if (!report.empty()) {
    std::filesystem::create_directories(report);
    const auto dir = std::filesystem::path(report);
    std::string md = "# Light estimation on " + data + "\n\n";
    for (const auto& f : ev->foldDescriptions()) md += "- " + f + "\n";
    if (split != eval::LightSplit::None)
      md += std::string(
                "- leave-lights-out: each fold's model built twice, from each half of the flash directions; "
                "an image is read with the half that ") +
            (split == eval::LightSplit::Other ? "does not hold its light\n" : "holds its light (the control)\n");
    md += "\n" + tables;
    bool ok = writeFile(dir / "report.md", md) && writeFile(dir / "sweep.csv", eval::sweepCsv(all)) &&
              writeFile(dir / "sweep.md", "# Error against run time\n\n" + eval::markdownTables(all));
    ok = ok && eval::writeParetoPlot(all, dir / "pareto.png");
    for (const auto& r : main)
      ok = ok && writeFile(dir / ("per_image_" + r.config.name + ".csv"), eval::perImageCsv(r));
    if (!ok) {
      std::fprintf(stderr, "facelight-eval: cannot write the report in %s\n", report.c_str());
      return 1;
    }
    std::printf("report: %s/{report.md,sweep.csv,sweep.md,pareto.png}\n", report.c_str());
    if (all.size() > main.size()) std::printf("\n%s\n", eval::sweepCsv(all).c_str());
  }
  return 0;
}
