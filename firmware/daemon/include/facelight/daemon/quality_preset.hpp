#pragma once
// The unit's quality presets: `eco`, `default`, `best` (the board file's `[quality] preset`, facelightd's `--preset`;
// docs/daemon.md, "Quality presets"). A preset is a named set of knobs the daemon already has, trading the world sun's
// accuracy against CPU; this is the one table of them. `default` is the daemon's own defaults, knob for knob
// (quality_preset_test holds it to FrontPathSettings{}, BackPathSettings{} and gl::RendererOptions{}), so a default
// session is what it was before presets. An explicit command-line option (`--detect-every`) wins over its preset.
//
// Pure: no I/O, no state.
#include "facelight/board/board_config.hpp"

namespace facelight::daemon {

struct PresetKnobs {
  // The front path: what the world sun is read with (the estimation thread's CPU).
  int detectEvery = 10;       ///< full face detection every N frames, landmark refit between (--detect-every)
  int detectEveryStill = 30;  ///< the scene policy's cadence while the unit is held still (≥ detectEvery)
  int detectEveryFast = 5;    ///< and while it turns fast (≤ detectEvery)
  /// The face detector's frame scale (FrontPathSettings::preprocess.resize: HOG on the frame resampled by this; its
  /// landmarks on the same image; the refit between detections stays at the frame's resolution).
  double detectScale = 1.0;
  // The back path: the marker and the drawn picture (the render thread's CPU). The world sun is the front's.
  float tagDecimate = 2.0f;       ///< AprilTag's quads found on a 1/N image (TagDetectorSettings::decimate)
  int renderBand = 8;             ///< SH bands of the sky the renderer uses at most (gl::RendererOptions::maxBand)
  int bakeBand = 3;               ///< the find's transfer band, baked at start (BackPathSettings::bakeBand)
  int bakeSamples = 256;          ///< rays per vertex of that bake (BackPathSettings::bakeSamples)
  int shadowMapSize = 2048;       ///< texels per side of the sun's shadow map (gl::RendererOptions::shadowMapSize)
  double relightAbove_deg = 0.5;  ///< the sky re-projected only when the light moved more (ScenePolicySettings)
};

/// The knobs of preset `p`.
[[nodiscard]] constexpr PresetKnobs presetKnobs(board::QualityPreset p) {
  switch (p) {
    case board::QualityPreset::Eco:
      // Detection half as often and on the frame at half scale (the field's faces are ~200 px at 640x480, HOG's
      // window 80 px); the sky and the transfer to band 2 (9 coefficients: the overcast sky's plan already stops
      // there); a quarter of the shadow map's texels; the sky re-projected only after 2° of light movement. The
      // marker's decimation stays 2: at 3 the field session's marker was found in 477 of 704 frames, not 697.
      return {20, 60, 10, 0.5, 2.0f, 2, 2, 256, 1024, 2.0};
    case board::QualityPreset::Default: return {};
    case board::QualityPreset::Best:
      // Detection twice as often (a detection frame reads the light ~1.9° better than a tracked one: docs/daemon.md
      // "Tested"), the marker's quads at full resolution, the transfer baked from 4x the rays, the sky re-projected
      // after 0.25°. The shadow map stays 2048 (fitted to the find's bounds, its texels are already well below a
      // back pixel at the marker's 2-4 m): 4096 cost 8 ms per frame on the field session for nothing to see.
      return {5, 15, 3, 1.0, 1.0f, 8, 3, 1024, 2048, 0.25};
  }
  return {};
}

}  // namespace facelight::daemon
