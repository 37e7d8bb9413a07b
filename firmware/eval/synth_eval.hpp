#pragma once
// facelight-eval synth: the light estimators on rendered faces whose light is known exactly and continuous, the
// cases the Yale B flashes cannot show (a sun anywhere, sky and overcast ambient, two lights, rotated heads).
//
// Leave-subjects-out like `yaleb`: each rendered face is one subject's own photometric-stereo surface (normals,
// albedo, depth integrated from its normals; firmware/synth face_render.hpp), and the estimators look at it with the
// mean face model built without that subject (the subject's fold), so the face in the image differs from the model as a
// new face would. Scenarios (each frame's light from a seeded RNG, never the 64 Yale directions):
//   sun           one sun, uniform over the cap within 100° of the camera axis
//   sun-sky       the sun plus a clear-sky-like 2nd-order SH sky, ambient/direct irradiance 0.1–0.5
//   overcast      a CIE overcast sky only, or with a sun at ≤ 10 % of the ambient irradiance
//   two-lights    the sun plus a second light 40–140° away at 0.3–1.0 of its intensity
//   head-rotation sun-sky with the head rotated (yaw, pitch ±30°, roll ±20°), the known R_cam_head passed on
#include <cstdint>
#include <string>
#include <vector>

#include "facelight/light/shading_estimator.hpp"

namespace CLI {
class App;
}

namespace facelight::eval {

struct SynthOptions {
  std::string data;    ///< Yale-B-style folder (the subjects whose faces are rendered and modelled)
  std::string report;  ///< folder for report.md, synth.csv, per_frame.csv, error_vs_time.png (empty: none)
  std::string json;    ///< summary JSON (yaleb's format plus per-scenario fields)
  int count = 90;      ///< frames per scenario
  std::uint64_t seed = 1;
  int folds = 0;                   ///< leave-subjects-out folds (0: one per subject)
  std::vector<std::string> knobs;  ///< --set key=value, applied by the caller to `shading`
  light::ShadingSettings shading;  ///< the shading estimators' base settings (their variants change one field)
};

/// Adds the `synth` subcommand and its options to the tool's CLI.
CLI::App* addSynthCommand(CLI::App& app, SynthOptions& options);
/// Runs the evaluation; returns the process exit code.
int runSynth(const SynthOptions& options);

}  // namespace facelight::eval
