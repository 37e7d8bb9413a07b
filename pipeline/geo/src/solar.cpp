#include "facelight/geo/solar.hpp"

#include <algorithm>
#include <cmath>

namespace facelight::geo {
namespace {

constexpr double kSunRadius_deg = 0.26667;

double limit360(double a) {
  double r = std::fmod(a, 360.0);
  if (r < 0) r += 360.0;
  if (r >= 360.0) r = 0.0;
  return r;
}

SunPosition makeSun(double zenith_deg, double zenith0_deg, double azimuth_deg) {
  SunPosition s;
  s.zenith = degToRad(zenith_deg);
  s.zenithNoRefraction = degToRad(zenith0_deg);
  s.azimuth = degToRad(azimuth_deg);
  s.directionEnu = enuFromAzimuthZenith(s.azimuth, s.zenith);
  s.aboveHorizon = 90.0 - zenith_deg > -kSunRadius_deg;
  return s;
}

}  // namespace

const char* solarAlgorithmName(SolarAlgorithm a) {
  switch (a) {
    case SolarAlgorithm::Spa: return "spa";
    case SolarAlgorithm::Fast: return "fast";
  }
  return "?";
}

SunPosition sunPositionFromSpa(const SpaResult& r) { return makeSun(r.zenith_deg, r.zenith0_deg, r.azimuth_deg); }

Result<FastSolarResult> computeFastSolar(const SpaInput& in) {
  if (Status s = validateSpaInput(in); !s) return s.error();
  Result<double> jdUtc = julianDay(in.utc);
  if (!jdUtc) return jdUtc.error();
  const double jd = *jdUtc + in.deltaUt1_s / 86400.0;
  const double jde = jd + in.deltaT_s / 86400.0;
  const double t = (jde - 2451545.0) / 36525.0;  // Julian centuries (TT)
  // Meeus eqs. 25.2–25.4: geometric mean longitude, mean anomaly, eccentricity; 25.5-ish equation of centre.
  const double l0 = 280.46646 + t * (36000.76983 + t * 0.0003032);
  const double m = degToRad(357.52911 + t * (35999.05029 - t * 0.0001537));
  const double c = std::sin(m) * (1.914602 - t * (0.004817 + t * 0.000014)) +
                   std::sin(2 * m) * (0.019993 - t * 0.000101) + std::sin(3 * m) * 0.000289;
  const double omega = degToRad(125.04 - 1934.136 * t);
  // Apparent longitude (aberration −0.00569°, nutation −0.00478° sin Ω) and corrected obliquity (eqs. 22.2, 25.8).
  const double lambda = degToRad(l0 + c - 0.00569 - 0.00478 * std::sin(omega));
  const double eps0 = 23.0 + (26.0 + (21.448 - t * (46.8150 + t * (0.00059 - t * 0.001813))) / 60.0) / 60.0;
  const double eps = degToRad(eps0 + 0.00256 * std::cos(omega));
  const double alpha = std::atan2(std::cos(eps) * std::sin(lambda), std::cos(lambda));  // eq. 25.6
  const double delta = std::asin(std::sin(eps) * std::sin(lambda));                     // eq. 25.7
  // Greenwich sidereal time (eq. 12.4, UT) plus the nutation in right ascension, local hour angle (westward).
  const double jc = (jd - 2451545.0) / 36525.0;
  const double gmst = 280.46061837 + 360.98564736629 * (jd - 2451545.0) + jc * jc * 0.000387933;
  const double gast = gmst - 0.00478 * std::sin(omega) * std::cos(eps);
  const double h = degToRad(limit360(gast + in.longitude_deg) - radToDeg(alpha));
  const double phi = degToRad(in.latitude_deg);
  // Horizontal coordinates (eqs. 13.5–13.6), then the elevation part of the parallax (8.794″ · cos e).
  const double sinE = std::sin(phi) * std::sin(delta) + std::cos(phi) * std::cos(delta) * std::cos(h);
  const double eGeo = std::asin(std::clamp(sinE, -1.0, 1.0));
  const double e0_deg = radToDeg(eGeo) - 8.794 / 3600.0 * std::cos(eGeo);
  const double az = std::atan2(std::sin(h), std::cos(h) * std::sin(phi) - std::tan(delta) * std::cos(phi));
  FastSolarResult r;
  r.zenith0_deg = 90.0 - e0_deg;
  r.zenith_deg =
      90.0 - (e0_deg + spaRefractionCorrection_deg(e0_deg, in.pressure_mbar, in.temperature_C, in.atmosRefract_deg));
  r.azimuth_deg = limit360(radToDeg(az) + 180.0);
  r.declination_deg = radToDeg(delta);
  return r;
}

Result<SunPosition> solarPosition(const SpaInput& in, SolarAlgorithm algorithm) {
  if (algorithm == SolarAlgorithm::Fast) {
    Result<FastSolarResult> f = computeFastSolar(in);
    if (!f) return f.error();
    return makeSun(f->zenith_deg, f->zenith0_deg, f->azimuth_deg);
  }
  Result<SpaResult> r = computeSpa(in);
  if (!r) return r.error();
  return sunPositionFromSpa(*r);
}

}  // namespace facelight::geo
