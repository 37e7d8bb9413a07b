#pragma once
// The sky as lighting for the renderer: the sun disk as a directional light, everything else projected to SH,
// and the per-scene choice of what to keep ("leave out what the scene does not need").
//
// Why the sun stays out of the SH: a delta light in L2 rings to −20% of its peak in radiance and −3.7% in
// irradiance (numerics.md §1.5), and the sun carries most of a clear day's irradiance, so the SH would make
// negative light on the side facing away from it. The sun is a directional light (with a shadow); only the
// smooth sky (and the ground below the horizon) goes to SH.
#include <string>

#include "facelight/render/sh_coeffs.hpp"
#include "facelight/render/sky.hpp"

namespace facelight::sky {

/// What a scene needs from the sky (policy from issue 3, "Leave out what the scene does not need"):
/// clear day: the sun as a directional light with its shadow + bands 0..2 of sky; overcast: bands 0..2 of ambient
/// (the issue said 0..1: measured 5.7 % RMS irradiance error against 0.2 %, see sky_lighting.cpp), no sun, no sun
/// shadow; twilight and night: bands 0..1 of ambient, no sun.
struct LightingPlan {
  int skyBand = 2;        ///< SH bands 0..skyBand of sky radiance ((skyBand+1)² coefficients per channel)
  bool sun = true;        ///< the sun is drawn as a directional light
  bool sunShadow = true;  ///< and casts a shadow
  std::string reason;     ///< a sentence for diagnostics
};
[[nodiscard]] LightingPlan planLighting(const Sky& sky);
/// A plan that keeps everything (the reference the cheap plans are measured against).
[[nodiscard]] LightingPlan fullPlan(const Sky& sky, int skyBand);

struct SkyLighting {
  sh::CoeffsRgb skyRadiance;  ///< radiance SH of the sky + ground, ENU frame, sun disk excluded; kcd/m²
  bool hasSun = false;
  Vec3 sunDirection{0, 0, 1};    ///< ENU, towards the sun
  Vec3 sunIlluminance{0, 0, 0};  ///< RGB klux on a plane facing the sun
  LightingPlan plan;
};

/// Projects the sky by Gauss–Legendre quadrature split at the horizon (so the sky/ground discontinuity costs
/// nothing): `nodesPerHemisphere` nodes in z on each of [−1, 0] and [0, 1], 2·nodes φ samples. Default 24
/// (2304 radiance evaluations).
[[nodiscard]] SkyLighting projectSky(const Sky& sky, const LightingPlan& plan, int nodesPerHemisphere = 24);

/// Irradiance (RGB klux) on a surface with unit normal n from a SkyLighting: SH irradiance of the sky plus
/// max(n·sun, 0) times the sun (no visibility): the CPU reference for the renderer's unshadowed Lambert term.
[[nodiscard]] Vec3 irradiance(const SkyLighting& l, const Vec3& unitNormal);

}  // namespace facelight::sky
