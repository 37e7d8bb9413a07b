#pragma once
// The sun as the rest of the pipeline sees it: radians and an ENU unit vector (conventions.hpp), from either
// NREL SPA (±0.0003°) or a cheap low-accuracy algorithm (~0.01°), selectable because the daemon needs about 0.01°
// (the face estimate is good to degrees) while field staff and tests want SPA. Error and cost of both are
// measured by `facelight-sun accuracy` and tests/geo/bench_solar.
#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/geo/spa.hpp"

namespace facelight::geo {

enum class SolarAlgorithm {
  Spa,   ///< Reda & Andreas 2008, every term
  Fast,  ///< Meeus 1998 ch. 25 low-accuracy series (the NOAA solar calculator's algorithm) + SPA's refraction
};

[[nodiscard]] const char* solarAlgorithmName(SolarAlgorithm a);

/// The sun's apparent, topocentric position; all angles radians.
struct SunPosition {
  double zenith = 0;              ///< apparent (refraction-corrected) zenith angle, [0, π]
  double zenithNoRefraction = 0;  ///< geometric topocentric zenith angle
  double azimuth = 0;             ///< clockwise from true north, [0, 2π)
  Vec3 directionEnu{0, 0, 1};     ///< unit vector towards the sun (apparent), ENU
  /// True while the sun's upper limb is above the (refracted) horizon: apparent elevation > −0.26667°.
  /// Midnight sun keeps it true all day; polar night keeps it false.
  bool aboveHorizon = false;
};

/// Solar position with the chosen algorithm. Inputs are validated as for computeSpa (both algorithms).
[[nodiscard]] Result<SunPosition> solarPosition(const SpaInput& in, SolarAlgorithm algorithm = SolarAlgorithm::Spa);

/// The low-accuracy algorithm on its own (degrees, as SpaResult's subset): apparent zenith, geometric zenith,
/// azimuth. Meeus, "Astronomical Algorithms" 2nd ed. (1998) eqs. 25.2–25.9, 12.4 and 13.5–13.6.
struct FastSolarResult {
  double zenith_deg = 0;
  double zenith0_deg = 0;
  double azimuth_deg = 0;
  double declination_deg = 0;
};
[[nodiscard]] Result<FastSolarResult> computeFastSolar(const SpaInput& in);

/// SunPosition from a full SPA result.
[[nodiscard]] SunPosition sunPositionFromSpa(const SpaResult& r);

}  // namespace facelight::geo
