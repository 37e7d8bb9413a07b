#pragma once
// The value types the light estimators produce and the rest of the pipeline consumes.
#include <array>
#include <string>
#include <vector>

#include "facelight/core/conventions.hpp"

namespace facelight {

/// One directional light, in the frame named by the containing value (front camera for LightEstimate).
struct DirectionalLight {
  Vec3 direction{0, 0, -1};  ///< unit, towards the light
  double intensity = 0;      ///< relative to the face's albedo-normalised brightness (radiance units of the image)
  double spread = 0;         ///< angular spread (1-σ), radians: the uncertainty or physical size of the light
  double confidence = 0;     ///< in [0, 1]
};

/// 2nd-order real SH (bands 0..2, 9 coefficients) per colour channel, conventions in conventions.hpp.
/// The coefficients describe incident radiance L(ω) (not irradiance).
using Sh9 = std::array<double, 9>;
struct ShRgb {
  std::array<Sh9, 3> channel{};  ///< R, G, B; a gray frame fills all three with the same values
};

/// Time one stage of an estimator took, milliseconds of wall time measured by the caller-provided clock.
struct StageTiming {
  std::string stage;
  double ms = 0;
};

struct LightEstimate {
  Timestamp stamp;                       ///< timestamp of the frame the estimate came from
  std::vector<DirectionalLight> lights;  ///< strongest first; empty when no direct light was found
  ShRgb ambient;                         ///< the light that is not in `lights`
  /// Colour frames: the per-channel fits with the geometry fixed, relative (largest channel 1), in the frame's own
  /// white-balanced RGB — the face's colour under each light (skin × light: photometry::lightColourFromFace takes the
  /// skin out). `ambient` stays the luminance fit in all three channels; gray frames leave both at (1, 1, 1).
  Vec3 lightColour{1, 1, 1};    ///< of the strongest light
  Vec3 ambientColour{1, 1, 1};  ///< of the ambient's band 0 (its mean)
  bool colourKnown = false;
  bool overcast = false;   ///< no dominant direct light: the scene is lit diffusely
  double residualRms = 0;  ///< fitting estimators: RMS residual of the final fit (8-bit levels), a quality figure
  /// Fitting estimators: the share of the face's usable samples left out as saturated (the brightest, sunlit ones
  /// first: a face clipped by an exposure that has not caught up reads its light low).
  double saturatedShare = 0;
  bool valid = false;   ///< false when the estimator could not produce an estimate
  std::string failure;  ///< why, when !valid
  std::vector<StageTiming> timings;
};

}  // namespace facelight
