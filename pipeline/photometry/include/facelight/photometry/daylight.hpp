#pragma once
// The clear-sky sun and sky illuminance at a solar elevation (the check of the face's absolute sun against the
// ephemeris), and the shadow catcher's darkening ratio. docs/photometry.md §4, §5.
//
//   air mass       Kasten & Young 1989 ("Revised optical air mass tables and approximation formula", Appl. Opt.
//                  28(22):4735): m = 1 / (sin h + 0.50572 (h + 6.07995°)^−1.6364), h the elevation in degrees.
//   direct normal  IES (RP-21, "Calculation of daylight availability", J. IES 13(4):381, 1984; IESNA Lighting
//                  Handbook, daylighting chapter): E_dn = E_xt · exp(−c·m), c = 0.21 (clear), E_xt = 127.5 klux ·
//                  (1 + 0.034 cos(2π(J − 2)/365)) (J the day of the year, 0: the mean distance). The handbook uses
//                  m = 1/sin h; Kasten–Young's m is the same above ~20° and finite at the horizon.
//   sky horizontal IES clear sky: E_kh = A + B · sin^C h, A = 0.8 klux, B = 15.5 klux, C = 0.5.
#include "facelight/core/conventions.hpp"
#include "facelight/core/light_estimate.hpp"
#include "facelight/core/result.hpp"

namespace facelight::photometry {

inline constexpr double kSolarIlluminanceConstant_lux = 127500;  ///< IES extraterrestrial solar illuminance
inline constexpr double kClearSkyExtinction = 0.21;              ///< IES clear-sky extinction coefficient c

/// Kasten–Young relative optical air mass. Errors: non-finite, or the elevation below −6.07995° + 0.5° (where the
/// formula's base goes to 0) — callers treat the sun below the horizon as absent before asking.
[[nodiscard]] Result<double> airMassKastenYoung(double elevation_rad);

struct ClearSkyIlluminance {
  double directNormal_lux = 0;      ///< on a plane facing the sun
  double directHorizontal_lux = 0;  ///< E_dn · sin h
  double skyHorizontal_lux = 0;     ///< the sky's diffuse light on a horizontal plane
  double globalHorizontal_lux = 0;  ///< the sum
  double airMass = 0;
};
/// The IES clear-sky model at solar elevation h (radians). The sun at or below the horizon gives zeros (not an
/// error). Errors: non-finite h, day of year outside 0..366, extinction not in [0, 5].
[[nodiscard]] Result<ClearSkyIlluminance> clearSkyIlluminance(double elevation_rad, int dayOfYear = 0,
                                                              double extinction = kClearSkyExtinction);

/// Illuminance (lux) on a plane with unit normal `n` from incident luminance given as real SH (bands 0..2,
/// conventions.hpp's CS phase, cd/m²): E(n) = Σ A_l L_lm Y_lm(n), A = (π, 2π/3, π/4) (Ramamoorthi & Hanrahan 2001).
/// Errors: non-finite coefficients or a zero/non-finite n.
[[nodiscard]] Result<double> illuminanceFromSh_lux(const Sh9& luminance_cdm2, const Vec3& n);

/// The shadow catcher: a horizontal ground point in the find's shadow keeps the sky and loses the sun, so it is
/// darkened by  ratio = E_sky / (E_sky + E_dn · sin h)  (the occluder small against the sky: its own blocking of the
/// sky is not counted). In [0, 1]; 1 when the sun is at or below the horizon or has no illuminance. Errors: NaN or
/// negative illuminances, NaN elevation, or both illuminances zero (nothing lights the ground: no ratio).
[[nodiscard]] Result<double> shadowDarkeningRatio(double sunNormalIlluminance_lux, double sunElevation_rad,
                                                  double skyHorizontalIlluminance_lux);
/// The same with the sky as SH of incident luminance (cd/m²) in a frame whose up is `up` (ENU: +z).
[[nodiscard]] Result<double> shadowDarkeningRatioSh(double sunNormalIlluminance_lux, double sunElevation_rad,
                                                    const Sh9& skyLuminance_cdm2, const Vec3& up = Vec3(0, 0, 1));

/// Real SH basis bands 0..2 at unit n (conventions.hpp: CS phase included), 9 values.
[[nodiscard]] Sh9 shBasis9(const Vec3& n);

}  // namespace facelight::photometry
