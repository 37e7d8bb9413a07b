#include "facelight/scene/scene_policy.hpp"

#include <cmath>

namespace facelight::scene {

BackPlan planBack(const BackFacts& f, const ScenePolicySettings& s) {
  BackPlan p;
  if (!s.enabled) {
    p.reuseShadowMap = false;
    return p;
  }
  if (!f.marker) {
    p.drawFind = false;
    p.sun = p.sunShadow = p.reprojectSky = false;
    p.leftOut = {"find", "sky projection", "shadow pass"};
    return p;
  }
  if (f.light != BackLight::Sun) {
    p.sun = p.sunShadow = false;
    p.leftOut.emplace_back("sun");
    p.leftOut.emplace_back("shadow pass");
  }
  // A NaN angle is never "small": it re-projects.
  const bool small = !f.lightKindChanged && f.light == BackLight::Sun && f.lightMoved_deg <= s.relightAbove_deg;
  const bool same = !f.lightKindChanged && f.light != BackLight::Sun;
  if (small || same) {
    p.reprojectSky = false;
    p.leftOut.emplace_back("sky projection");
  }
  // The find stands still in the marker frame and the drawn sun changes only when re-projected: the map stays.
  if (p.sunShadow && !p.reprojectSky) p.leftOut.emplace_back("shadow map redraw");
  return p;
}

FrontPlan planFront(const FrontFacts& f, const ScenePolicySettings& s) {
  FrontPlan p;
  p.detectEvery = s.detectEvery;
  if (!s.enabled || !f.turnRate_dps || !std::isfinite(*f.turnRate_dps)) return p;
  if (*f.turnRate_dps < s.still_dps && f.faceTracked) {
    p.detectEvery = s.detectEveryStill;
    p.leftOut.emplace_back("face detection (held still: every " + std::to_string(s.detectEveryStill) + ")");
  } else if (*f.turnRate_dps > s.fast_dps) {
    p.detectEvery = s.detectEveryFast;  // more work, not less: the track would be lost
  }
  return p;
}

std::optional<std::string> validate(const ScenePolicySettings& s) {
  if (!(std::isfinite(s.relightAbove_deg) && s.relightAbove_deg >= 0 && s.relightAbove_deg <= 180))
    return "scene policy: relight threshold must be in [0, 180] degrees";
  if (!(std::isfinite(s.still_dps) && std::isfinite(s.fast_dps) && s.still_dps >= 0 && s.still_dps < s.fast_dps))
    return "scene policy: needs 0 <= still_dps < fast_dps, both finite";
  if (s.detectEvery < 1 || s.detectEveryStill < 1 || s.detectEveryFast < 1)
    return "scene policy: detection cadences must be at least 1";
  return std::nullopt;
}

}  // namespace facelight::scene
