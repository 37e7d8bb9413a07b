#pragma once
// The scene policy: per frame, what the scene needs and what it leaves out ("leave out what a given scene does not
// need"). One pure function per path, fed the facts of the frame; the daemon applies the plan and reports it (the
// status's `scene`, the log lines' `left_out`). docs/scene-policy.md has each decision's saving and cost, measured.
//
// Back path (per back frame):
//  - no marker: the find is hidden, so its transfer, the sky's re-projection and the shadow pass are left out (the
//    camera's picture is shown alone);
//  - no direct light (none read yet, a diffuse or unconfident one, the sun below the horizon): the sun and its shadow
//    pass are left out (the overcast sky lights the find);
//  - the light moved less than relightAbove_deg since it was last applied: the sky's SH projection and the tone
//    mapping's estimate are left out (the drawn sun is then up to that far from the one read);
//  - the sun and the find did not move in the world frame (whatever the camera does): the shadow map is kept from
//    the last frame (exact: the map does not depend on the camera).
// Front path (per front frame):
//  - the unit held still (turn rate below still_dps) with the face tracked: detect every detectEveryStill frames
//    instead of detectEvery (the landmark refit in between costs ~1 ms against ~25-100 ms for a detection);
//  - turning fast (above fast_dps): detect every detectEveryFast frames (a fast turn moves the face across the image
//    faster than the refit follows).
// With `enabled` false every plan keeps everything: the reference the savings and the errors are measured against.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace facelight::scene {

struct ScenePolicySettings {
  bool enabled = true;
  double relightAbove_deg = 0.5;
  double still_dps = 3.0;  ///< the unit's turn rate below which it is held still
  double fast_dps = 90.0;  ///< above: turning fast
  int detectEvery = 10;    ///< face detection cadence in frames (the tracker's default)
  int detectEveryStill = 30;
  int detectEveryFast = 5;
};

/// What the back path's light is this frame.
enum class BackLight : std::uint8_t {
  None,     ///< no face light (none yet, none within the hold)
  Diffuse,  ///< read, but overcast, unconfident or the sun below the horizon: the overcast sky
  Sun,      ///< a confident direct light: the sun and its shadow
};

struct BackFacts {
  bool marker = false;
  BackLight light = BackLight::None;
  bool lightKindChanged = true;  ///< from the light last applied (or none applied yet)
  double lightMoved_deg = 0;     ///< with Sun and the last applied one Sun: the angle between them
};

struct BackPlan {
  bool drawFind = true;
  bool sun = true;
  bool sunShadow = true;
  bool reprojectSky = true;    ///< the sky's SH and the tone mapping estimated for this frame's light
  bool reuseShadowMap = true;  ///< the renderer may keep the last frame's shadow map (gl::Renderer::setReuseShadowMap)
  std::vector<std::string> leftOut;  ///< the names of what this frame leaves out (log and status)
};
[[nodiscard]] BackPlan planBack(const BackFacts& facts, const ScenePolicySettings& settings);

struct FrontFacts {
  std::optional<double> turnRate_dps;  ///< the unit's, between this frame and the last (nullopt: not known)
  bool faceTracked = false;            ///< the last frame had a face
};

struct FrontPlan {
  int detectEvery = 10;
  std::vector<std::string> leftOut;
};
[[nodiscard]] FrontPlan planFront(const FrontFacts& facts, const ScenePolicySettings& settings);

/// The settings' own check: finite thresholds, still_dps < fast_dps, cadences ≥ 1. Empty: fine.
[[nodiscard]] std::optional<std::string> validate(const ScenePolicySettings& s);

}  // namespace facelight::scene
