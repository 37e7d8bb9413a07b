#pragma once
// NREL Solar Position Algorithm: I. Reda & A. Andreas, "Solar Position Algorithm for Solar Radiation
// Applications", NREL/TP-560-34302 (2004, revised January 2008); Solar Energy 76(5) 577–589 (2004), corrigendum
// Solar Energy 81(6) 838 (2007). Uncertainty ±0.0003° for years −2000..6000 given the true ΔT and ΔUT1.
//
// Equation numbers below (eq. N) are those of the 2008 report. Angles carry their unit in the name: this is the
// I/O-edge representation the paper tabulates (degrees); `sunPositionFromSpa` converts to the radians the
// rest of the pipeline uses.
#include <optional>

#include "facelight/core/result.hpp"
#include "facelight/geo/time.hpp"

namespace facelight::geo {

struct SpaSurface {
  double slope_deg = 0;            ///< ω, tilt from horizontal
  double azimuthRotation_deg = 0;  ///< γ, measured from south, eastward negative (SPA's convention)
};

/// The largest |ΔT| SPA accepts: a day. NREL's spa.c stops at 8000 s, short of ΔT over its own years −2000..6000
/// (≈47000 s at −2000, ≈56000 s at 6000 by estimateDeltaT_s).
inline constexpr double kMaxDeltaT_s = 86400.0;

struct SpaInput {
  CivilTime utc;                      ///< UTC civil time of the observation
  double deltaUt1_s = 0;              ///< UT1 − UTC, (−1, 1) s (IERS Bulletin A)
  double deltaT_s = 69.0;             ///< ΔT = TT − UT1, s, |ΔT| <= kMaxDeltaT_s; see estimateDeltaT_s()
  double latitude_deg = 0;            ///< geodetic, north positive, [−90, 90]
  double longitude_deg = 0;           ///< east positive, [−180, 180]
  double elevation_m = 0;             ///< above mean sea level, ≥ −6 500 000
  double pressure_mbar = 1013.25;     ///< annual average local pressure, (0, 5000]
  double temperature_C = 15;          ///< annual average local temperature, (−273, 6000]
  double atmosRefract_deg = 0.5667;   ///< refraction at sunrise/sunset, |.| ≤ 5 (sets the horizon test of eq. 42)
  std::optional<SpaSurface> surface;  ///< when set, the incidence angle on that surface is computed (eq. 47)
};

/// Every intermediate the report lists, so each step can be checked against Table A5 / spa_tester.
struct SpaResult {
  // 3.1 time scales (eqs. 4–7)
  double jd = 0, jde = 0, jc = 0, jce = 0, jme = 0;
  // 3.2 heliocentric position (eqs. 8–11, Table A4.2)
  double l_deg = 0, b_deg = 0, r_au = 0;
  // 3.3 geocentric (eqs. 12–13)
  double theta_deg = 0, beta_deg = 0;
  // 3.4 nutation (eqs. 15–23, Table A4.3)
  double x0_deg = 0, x1_deg = 0, x2_deg = 0, x3_deg = 0, x4_deg = 0;
  double deltaPsi_deg = 0, deltaEpsilon_deg = 0;
  // 3.5 obliquity (eqs. 24–25)
  double epsilon0_arcsec = 0, epsilon_deg = 0;
  // 3.6–3.8 aberration, apparent longitude, sidereal time (eqs. 26–29)
  double deltaTau_deg = 0, lambda_deg = 0, nu0_deg = 0, nu_deg = 0;
  // 3.9–3.11 geocentric right ascension, declination, local hour angle (eqs. 30–32)
  double alpha_deg = 0, delta_deg = 0, h_deg = 0;
  // 3.12 topocentric (eqs. 33–40)
  double xi_deg = 0, deltaAlpha_deg = 0, alphaPrime_deg = 0, deltaPrime_deg = 0, hPrime_deg = 0;
  double observerX = 0, observerY = 0;  ///< eqs. 36–37: ρcosφ′ and ρsinφ′ of the observer, Earth radii
  // 3.13–3.15 elevation, refraction, zenith and azimuth (eqs. 41–46)
  double e0_deg = 0;                  ///< topocentric elevation without refraction
  double deltaE_deg = 0;              ///< refraction correction; 0 when the sun is below the horizon (eq. 42 rule)
  double e_deg = 0;                   ///< apparent (refracted) elevation
  double zenith_deg = 0;              ///< θ = 90 − e, topocentric, refraction-corrected
  double zenith0_deg = 0;             ///< 90 − e0, without refraction
  double astronomersAzimuth_deg = 0;  ///< Γ, from south, westward positive
  double azimuth_deg = 0;             ///< Φ, from north, eastward positive, [0, 360)
  // 3.16 incidence (eq. 47), only when SpaInput::surface is set
  std::optional<double> incidence_deg;
  // A.1 equation of time, minutes
  double equationOfTime_min = 0;
};

/// Checks every input against SPA's stated ranges; the message names the field and its value.
[[nodiscard]] Status validateSpaInput(const SpaInput& in);

/// Full SPA evaluation (report §3). Pure, allocation-free after validation.
[[nodiscard]] Result<SpaResult> computeSpa(const SpaInput& in);

/// NREL's test case (spa_tester.c; Reda & Andreas 2008, Table A5.1): Golden, Colorado, 2003-10-17 12:30:30 local
/// = 19:30:30 UT, ΔUT1 0, ΔT 67 s, 1830.14 m, 820 mbar, 11 °C, a 30° slope rotated −10°. SPA gives zenith
/// 50.111622°, azimuth 194.340241°, incidence 25.187000°.
[[nodiscard]] inline SpaInput spaTestVector() {
  SpaInput in;
  in.utc = CivilTime{2003, 10, 17, 19, 30, 30};
  in.deltaUt1_s = 0;
  in.deltaT_s = 67;
  in.latitude_deg = 39.742476;
  in.longitude_deg = -105.1786;
  in.elevation_m = 1830.14;
  in.pressure_mbar = 820;
  in.temperature_C = 11;
  in.atmosRefract_deg = 0.5667;
  in.surface = SpaSurface{30, -10};
  return in;
}

/// Sun transit, sunrise and sunset of in.utc's date (Appendix A.2; the time of day in in.utc is ignored), as
/// local hours in [0, 24) for the given time zone (hours east of UTC, e.g. −7 for MST). Sunrise/sunset are the
/// instants the apparent upper limb touches the horizon (h0′ = −0.8333°). Polar day/night leave them empty.
struct SunTimes {
  double transit_h = 0;
  double transitElevation_deg = 0;  ///< geometric elevation at transit
  std::optional<double> sunrise_h;
  std::optional<double> sunset_h;
  bool polarDay = false;    ///< the sun does not set that day (midnight sun)
  bool polarNight = false;  ///< the sun does not rise that day
};
[[nodiscard]] Result<SunTimes> computeSunTimes(const SpaInput& in, double timezone_h);

/// Eq. 42 on its own: the refraction correction Δe in degrees for topocentric elevation e0 (no refraction),
/// applied only while the sun's upper limb can be above the horizon, e0 ≥ −(0.26667° + atmosRefract).
[[nodiscard]] double spaRefractionCorrection_deg(double e0_deg, double pressure_mbar, double temperature_C,
                                                 double atmosRefract_deg);

}  // namespace facelight::geo
