#include "facelight/photometry/daylight.hpp"

#include <cmath>
#include <string>

namespace facelight::photometry {
namespace {
constexpr double kKyMinElevation_deg = -6.07995 + 0.5;
}

Result<double> airMassKastenYoung(double elevation_rad) {
  if (!std::isfinite(elevation_rad)) return makeError("solar elevation is not finite");
  const double h = radToDeg(elevation_rad);
  if (h < kKyMinElevation_deg || h > 90 + 1e-9)
    return makeError("Kasten–Young air mass: elevation " + std::to_string(h) + "° is outside [" +
                     std::to_string(kKyMinElevation_deg) + "°, 90°]");
  return 1.0 / (std::sin(elevation_rad) + 0.50572 * std::pow(h + 6.07995, -1.6364));
}

Result<ClearSkyIlluminance> clearSkyIlluminance(double elevation_rad, int dayOfYear, double extinction) {
  if (!std::isfinite(elevation_rad)) return makeError("solar elevation is not finite");
  if (dayOfYear < 0 || dayOfYear > 366)
    return makeError("day of year " + std::to_string(dayOfYear) + " is outside 0..366 (0: mean distance)");
  if (!std::isfinite(extinction) || extinction < 0 || extinction > 5)
    return makeError("extinction coefficient " + std::to_string(extinction) + " is outside [0, 5]");
  if (elevation_rad > kPi / 2 + 1e-12) return makeError("solar elevation above 90°");
  ClearSkyIlluminance out;
  auto m = airMassKastenYoung(std::max(0.0, elevation_rad));
  if (!m) return m.error();
  out.airMass = *m;
  if (elevation_rad <= 0) return out;
  const double ext =
      kSolarIlluminanceConstant_lux *
      (dayOfYear == 0 ? 1.0 : 1 + 0.034 * std::cos(2 * kPi * (static_cast<double>(dayOfYear) - 2) / 365));
  const double s = std::sin(elevation_rad);
  out.directNormal_lux = ext * std::exp(-extinction * out.airMass);
  out.directHorizontal_lux = out.directNormal_lux * s;
  out.skyHorizontal_lux = 800 + 15500 * std::sqrt(s);
  out.globalHorizontal_lux = out.directHorizontal_lux + out.skyHorizontal_lux;
  return out;
}

Sh9 shBasis9(const Vec3& n) {
  const double x = n.x(), y = n.y(), z = n.z();
  constexpr double c0 = 0.28209479177387814, c1 = 0.48860251190291992, c2 = 1.0925484305920791,
                   c3 = 0.31539156525252001, c4 = 0.54627421529603954;
  return {
      c0, -c1 * y, c1 * z, -c1 * x, c2 * x * y, -c2 * y * z, c3 * (3 * z * z - 1), -c2 * x * z, c4 * (x * x - y * y)};
}

Result<double> illuminanceFromSh_lux(const Sh9& l, const Vec3& n) {
  for (double v : l)
    if (!std::isfinite(v)) return makeError("SH coefficient is not finite");
  if (!n.allFinite() || !(n.norm() > 0)) return makeError("plane normal is zero or not finite");
  const Sh9 y = shBasis9(n.normalized());
  const double a[3] = {kPi, 2 * kPi / 3, kPi / 4};
  double e = 0;
  for (int j = 0; j < 9; ++j)
    e += a[j == 0 ? 0 : (j < 4 ? 1 : 2)] * l[static_cast<std::size_t>(j)] * y[static_cast<std::size_t>(j)];
  return e;
}

Result<double> shadowDarkeningRatio(double sun_lux, double elevation_rad, double sky_lux) {
  if (!std::isfinite(sun_lux) || sun_lux < 0) return makeError("sun illuminance must be finite and ≥ 0");
  if (!std::isfinite(sky_lux) || sky_lux < 0) return makeError("sky illuminance must be finite and ≥ 0");
  if (!std::isfinite(elevation_rad)) return makeError("solar elevation is not finite");
  const double direct = elevation_rad > 0 ? sun_lux * std::sin(elevation_rad) : 0.0;
  const double total = sky_lux + direct;
  if (!(total > 0)) return makeError("neither the sun nor the sky lights the ground: no shadow ratio");
  return sky_lux / total;
}

Result<double> shadowDarkeningRatioSh(double sun_lux, double elevation_rad, const Sh9& sky, const Vec3& up) {
  auto e = illuminanceFromSh_lux(sky, up);
  if (!e) return e.error();
  // Band-limited SH can ring below zero; a sky never lights the ground negatively.
  return shadowDarkeningRatio(sun_lux, elevation_rad, std::max(0.0, *e));
}

}  // namespace facelight::photometry
