#pragma once
// facelight-eval yaleb --daemon: the unit's own front path (firmware/daemon FrontPath: dlib detection every N
// frames and landmark tracking between, the landmarks' head pose, the shading fit, and the user learnt from the
// frames) over each subject's images as one stream — the fixed user order, each crop centred in a 640x480 mid-gray
// frame — with the subject's fold model (never its own face). Compared with the same stream read without learning,
// frame by frame, so the learnt user's gain is measured on frames it was not learnt from.
#include <string>

#include "yaleb_eval.hpp"

namespace facelight::eval {

struct DaemonStudySettings {
  int detectEvery = 10;
  int userShapeFrames = 0;  ///< > 0: a user shape from this many frames first (the daemon's default: none)
  int userFaceFrames = 30;
  double modelScale = 0.5;
  /// > 0: a third path, learning as the daemon does and calibrating the user's pitch from the sun (a site and a
  /// clock known): each frame's device orientation is the one under which the fixed sun of the SPA reference case
  /// falls on the frame's flash direction, as if the user had turned the unit until the sun lit the face from there.
  /// The frames read after this many kept pairs are reported against the same frames without the sun.
  int sunPairs = 10;
};

/// Prints the tables (and writes daemon.md into `reportDir` when not empty; with `jsonFile`, the summaries in
/// --json's layout: the frames read with the learnt user face, the same frames with the mean face, then every frame
/// with and without learning). Returns a process exit code.
int runDaemonStudy(const YaleEvaluation& ev, const DaemonStudySettings& s, const std::string& reportDir,
                   const std::string& jsonFile);

}  // namespace facelight::eval
