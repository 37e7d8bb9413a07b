// NREL SPA, Reda & Andreas 2008 (NREL/TP-560-34302). Equation numbers are the report's.
#include "facelight/geo/spa.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "spa_tables.hpp"

namespace facelight::geo {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

double rad(double deg) { return deg * kRadPerDeg; }
double deg(double r) { return r * kDegPerRad; }

/// Limits an angle to [0, 360) degrees (the report's "limit to the range 0–360°").
double limit360(double a) {
  double r = std::fmod(a, 360.0);
  if (r < 0) r += 360.0;
  if (r >= 360.0) r = 0.0;
  return r;
}

/// Eq. 9–10: Σ_i L_i · JME^i over the series, each L_i = Σ A cos(B + C·JME).
template <std::size_t N>
double seriesSum(const std::array<std::span<const spa_tables::PeriodicTerm>, N>& series, double jme) {
  double sum = 0;
  double power = 1;
  for (const auto& terms : series) {
    double li = 0;
    for (const auto& t : terms) li += t.a * std::cos(t.b + t.c * jme);
    sum += li * power;
    power *= jme;
  }
  return sum / 1e8;
}

double poly3(double x, double a0, double a1, double a2, double a3) { return a0 + x * (a1 + x * (a2 + x * a3)); }

Error rangeError(const char* field, double value, const char* rule) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "solar position: %s = %g is out of range (%s)", field, value, rule);
  return makeError(buf);
}

}  // namespace

double spaRefractionCorrection_deg(double e0_deg, double pressure_mbar, double temperature_C, double atmosRefract_deg) {
  // Eq. 42 (Bennett's formula with Sæmundsson's pressure/temperature scaling). The sun's radius is 0.26667°:
  // below e0 = −(0.26667 + atmosRefract) even the upper limb is below the refracted horizon, so no correction.
  constexpr double kSunRadius_deg = 0.26667;
  if (e0_deg < -(kSunRadius_deg + atmosRefract_deg)) return 0.0;
  return (pressure_mbar / 1010.0) * (283.0 / (273.0 + temperature_C)) * 1.02 /
         (60.0 * std::tan(rad(e0_deg + 10.3 / (e0_deg + 5.11))));
}

Status validateSpaInput(const SpaInput& in) {
  if (Status s = validateCivilTime(in.utc); !s) return s;
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(in.latitude_deg) || std::abs(in.latitude_deg) > 90)
    return rangeError("latitude_deg", in.latitude_deg, "[-90, 90], north positive");
  if (!finite(in.longitude_deg) || std::abs(in.longitude_deg) > 180)
    return rangeError("longitude_deg", in.longitude_deg, "[-180, 180], east positive");
  if (!finite(in.elevation_m) || in.elevation_m < -6500000)
    return rangeError("elevation_m", in.elevation_m, ">= -6500000 m");
  if (!finite(in.pressure_mbar) || in.pressure_mbar <= 0 || in.pressure_mbar > 5000)
    return rangeError("pressure_mbar", in.pressure_mbar, "(0, 5000] mbar");
  if (!finite(in.temperature_C) || in.temperature_C <= -273 || in.temperature_C > 6000)
    return rangeError("temperature_C", in.temperature_C, "(-273, 6000] degrees C");
  if (!finite(in.deltaUt1_s) || in.deltaUt1_s <= -1 || in.deltaUt1_s >= 1)
    return rangeError("deltaUt1_s", in.deltaUt1_s, "(-1, 1) s");
  // NREL's spa.c allows |ΔT| <= 8000 s, which refuses its own years −2000..≈400 and ≈3400..6000 (ΔT there is
  // 9000 to 56000 s, estimateDeltaT_s); any ΔT within a day is only a shift of the ephemeris time.
  if (!finite(in.deltaT_s) || std::abs(in.deltaT_s) > kMaxDeltaT_s)
    return rangeError("deltaT_s", in.deltaT_s, "[-86400, 86400] s");
  if (!finite(in.atmosRefract_deg) || std::abs(in.atmosRefract_deg) > 5)
    return rangeError("atmosRefract_deg", in.atmosRefract_deg, "[-5, 5] degrees");
  if (in.surface) {
    if (!finite(in.surface->slope_deg) || std::abs(in.surface->slope_deg) > 360)
      return rangeError("surface.slope_deg", in.surface->slope_deg, "[-360, 360] degrees");
    if (!finite(in.surface->azimuthRotation_deg) || std::abs(in.surface->azimuthRotation_deg) > 360)
      return rangeError("surface.azimuthRotation_deg", in.surface->azimuthRotation_deg, "[-360, 360] degrees");
  }
  return {};
}

namespace {

// Every step of §3 from a UT1 Julian day; inputs already validated.
SpaResult computeFromJd(double jdUt1, const SpaInput& in) {
  SpaResult r;
  // 3.1 ephemeris day/century/millennium (eqs. 5–7).
  r.jd = jdUt1;
  r.jde = r.jd + in.deltaT_s / 86400.0;
  r.jc = (r.jd - 2451545.0) / 36525.0;
  r.jce = (r.jde - 2451545.0) / 36525.0;
  r.jme = r.jce / 10.0;

  // 3.2 Earth heliocentric longitude, latitude, radius (eqs. 8–11).
  r.l_deg = limit360(deg(seriesSum(spa_tables::kL, r.jme)));
  r.b_deg = deg(seriesSum(spa_tables::kB, r.jme));
  r.r_au = seriesSum(spa_tables::kR, r.jme);

  // 3.3 geocentric longitude and latitude (eqs. 12–13).
  r.theta_deg = limit360(r.l_deg + 180.0);
  r.beta_deg = -r.b_deg;

  // 3.4 nutation (eqs. 15–23). X_i in degrees.
  const double t = r.jce;
  r.x0_deg = poly3(t, 297.85036, 445267.111480, -0.0019142, 1.0 / 189474.0);
  r.x1_deg = poly3(t, 357.52772, 35999.050340, -0.0001603, -1.0 / 300000.0);
  r.x2_deg = poly3(t, 134.96298, 477198.867398, 0.0086972, 1.0 / 56250.0);
  r.x3_deg = poly3(t, 93.27191, 483202.017538, -0.0036825, 1.0 / 327270.0);
  r.x4_deg = poly3(t, 125.04452, -1934.136261, 0.0020708, 1.0 / 450000.0);
  double sumPsi = 0;
  double sumEps = 0;
  for (const auto& n : spa_tables::kNutation) {
    const double arg = rad(n.y0 * r.x0_deg + n.y1 * r.x1_deg + n.y2 * r.x2_deg + n.y3 * r.x3_deg + n.y4 * r.x4_deg);
    sumPsi += (n.a + n.b * t) * std::sin(arg);
    sumEps += (n.c + n.d * t) * std::cos(arg);
  }
  r.deltaPsi_deg = sumPsi / 36000000.0;  // 0.0001″ → degrees
  r.deltaEpsilon_deg = sumEps / 36000000.0;

  // 3.5 true obliquity of the ecliptic (eqs. 24–25, Laskar 1986 polynomial in U = JME/10).
  const double u = r.jme / 10.0;
  r.epsilon0_arcsec =
      84381.448 +
      u * (-4680.93 +
           u * (-1.55 +
                u * (1999.25 +
                     u * (-51.38 + u * (-249.67 + u * (-39.05 + u * (7.12 + u * (27.87 + u * (5.79 + u * 2.45)))))))));
  r.epsilon_deg = r.epsilon0_arcsec / 3600.0 + r.deltaEpsilon_deg;

  // 3.6 aberration (eq. 26), 3.7 apparent sun longitude (eq. 27).
  r.deltaTau_deg = -20.4898 / (3600.0 * r.r_au);
  r.lambda_deg = r.theta_deg + r.deltaPsi_deg + r.deltaTau_deg;

  // 3.8 apparent sidereal time at Greenwich (eqs. 28–29).
  r.nu0_deg =
      limit360(280.46061837 + 360.98564736629 * (r.jd - 2451545.0) + r.jc * r.jc * (0.000387933 - r.jc / 38710000.0));
  r.nu_deg = r.nu0_deg + r.deltaPsi_deg * std::cos(rad(r.epsilon_deg));

  // 3.9–3.10 geocentric right ascension and declination (eqs. 30–31).
  const double lambda = rad(r.lambda_deg);
  const double eps = rad(r.epsilon_deg);
  const double beta = rad(r.beta_deg);
  r.alpha_deg =
      limit360(deg(std::atan2(std::sin(lambda) * std::cos(eps) - std::tan(beta) * std::sin(eps), std::cos(lambda))));
  r.delta_deg = deg(std::asin(std::sin(beta) * std::cos(eps) + std::cos(beta) * std::sin(eps) * std::sin(lambda)));

  // 3.11 observer local hour angle (eq. 32), westward from south.
  r.h_deg = limit360(r.nu_deg + in.longitude_deg - r.alpha_deg);

  // 3.12 topocentric right ascension and declination (eqs. 33–40).
  r.xi_deg = 8.794 / (3600.0 * r.r_au);
  const double phi = rad(in.latitude_deg);
  const double uu = std::atan(0.99664719 * std::tan(phi));
  const double x = std::cos(uu) + in.elevation_m / 6378140.0 * std::cos(phi);
  const double y = 0.99664719 * std::sin(uu) + in.elevation_m / 6378140.0 * std::sin(phi);
  r.observerX = x;
  r.observerY = y;
  const double xi = rad(r.xi_deg);
  const double hRad = rad(r.h_deg);
  const double delta = rad(r.delta_deg);
  const double denom = std::cos(delta) - x * std::sin(xi) * std::cos(hRad);
  const double dAlpha = std::atan2(-x * std::sin(xi) * std::sin(hRad), denom);  // radians (see numerics.md §5.1)
  r.deltaAlpha_deg = deg(dAlpha);
  r.alphaPrime_deg = r.alpha_deg + r.deltaAlpha_deg;
  const double deltaPrime = std::atan2((std::sin(delta) - y * std::sin(xi)) * std::cos(dAlpha), denom);
  r.deltaPrime_deg = deg(deltaPrime);
  r.hPrime_deg = r.h_deg - r.deltaAlpha_deg;

  // 3.13 topocentric elevation without refraction (eq. 41), 3.14 refraction (eqs. 42–43).
  const double hPrime = rad(r.hPrime_deg);
  r.e0_deg =
      deg(std::asin(std::sin(phi) * std::sin(deltaPrime) + std::cos(phi) * std::cos(deltaPrime) * std::cos(hPrime)));
  r.deltaE_deg = spaRefractionCorrection_deg(r.e0_deg, in.pressure_mbar, in.temperature_C, in.atmosRefract_deg);
  r.e_deg = r.e0_deg + r.deltaE_deg;

  // 3.15 zenith (eq. 44) and azimuth (eqs. 45–46).
  r.zenith_deg = 90.0 - r.e_deg;
  r.zenith0_deg = 90.0 - r.e0_deg;
  r.astronomersAzimuth_deg = limit360(
      deg(std::atan2(std::sin(hPrime), std::cos(hPrime) * std::sin(phi) - std::tan(deltaPrime) * std::cos(phi))));
  r.azimuth_deg = limit360(r.astronomersAzimuth_deg + 180.0);

  // 3.16 incidence angle on a surface (eq. 47).
  if (in.surface) {
    const double zen = rad(r.zenith_deg);
    const double omega = rad(in.surface->slope_deg);
    const double cosI =
        std::cos(zen) * std::cos(omega) +
        std::sin(omega) * std::sin(zen) * std::cos(rad(r.astronomersAzimuth_deg - in.surface->azimuthRotation_deg));
    r.incidence_deg = deg(std::acos(std::clamp(cosI, -1.0, 1.0)));
  }

  // A.1 equation of time (eqs. A.1–A.2), minutes, limited to ±20 min by wrapping a whole day.
  const double jme = r.jme;
  const double m =
      280.4664567 +
      jme * (360007.6982779 + jme * (0.03032028 + jme * (1.0 / 49931.0 + jme * (-1.0 / 15300.0 - jme / 2000000.0))));
  double eot = 4.0 * limit360(m - 0.0057183 - r.alpha_deg + r.deltaPsi_deg * std::cos(eps));
  if (eot > 20.0) eot -= 1440.0;
  if (eot < -20.0) eot += 1440.0;
  r.equationOfTime_min = eot;
  return r;
}

}  // namespace

Result<SpaResult> computeSpa(const SpaInput& in) {
  if (Status s = validateSpaInput(in); !s) return s.error();
  // 3.1 Julian day (eq. 4) on the UT1 scale: UT1 = UTC + ΔUT1.
  Result<double> jdUtc = julianDay(in.utc);
  if (!jdUtc) return jdUtc.error();
  return computeFromJd(*jdUtc + in.deltaUt1_s / 86400.0, in);
}

Result<SunTimes> computeSunTimes(const SpaInput& in, double timezone_h) {
  if (Status s = validateSpaInput(in); !s) return s.error();
  if (!std::isfinite(timezone_h) || std::abs(timezone_h) > 18)
    return rangeError("timezone_h", timezone_h, "[-18, 18] hours");
  // Report Appendix A.2. All fractions of a day are relative to 0 h UT of in.utc's date.
  CivilTime day0 = in.utc;
  day0.hour = 0;
  day0.minute = 0;
  day0.second = 0;
  Result<double> jd0 = julianDay(day0);
  if (!jd0) return jd0.error();
  // A.2.1: apparent sidereal time at Greenwich at 0 UT; A.2.2: α, δ at 0 TT of the day before, the day and the
  // day after (a JD on the UT scale that is 0 h TT: subtract ΔT).
  const double nu = computeFromJd(*jd0, in).nu_deg;
  double alpha[3];
  double delta[3];
  for (int i = 0; i < 3; ++i) {
    const SpaResult r = computeFromJd(*jd0 + (i - 1) - in.deltaT_s / 86400.0, in);
    alpha[i] = r.alpha_deg;
    delta[i] = r.delta_deg;
  }
  const double sigma = in.longitude_deg;
  const double phi = rad(in.latitude_deg);
  constexpr double kH0Prime = -0.8333;  // sun's radius + standard refraction at the horizon
  SunTimes out;
  // A.2.3: approximate transit time m0 (fraction of day).
  const double m0 = (alpha[1] - sigma - nu) / 360.0;
  // A.2.4: local hour angle at sunrise/sunset H0; |argument| > 1 means no rise or set that day.
  const double arg =
      (std::sin(rad(kH0Prime)) - std::sin(phi) * std::sin(rad(delta[1]))) / (std::cos(phi) * std::cos(rad(delta[1])));
  out.polarNight = arg > 1.0;
  out.polarDay = arg < -1.0;
  const double h0 = out.polarNight || out.polarDay ? 0.0 : std::fmod(deg(std::acos(arg)), 180.0);
  auto limit01 = [](double v) { return v - std::floor(v); };
  // A.2.5–A.2.6: fractions of day, limited to [0, 1), and their sidereal times.
  const double m[3] = {limit01(m0), limit01(m0 - h0 / 360.0), limit01(m0 + h0 / 360.0)};
  double a = alpha[1] - alpha[0];
  double b = alpha[2] - alpha[1];
  double ap = delta[1] - delta[0];
  double bp = delta[2] - delta[1];
  // A.2.8: differences across the 0/360 wrap are reduced to [0, 1) as the report prescribes.
  if (std::abs(a) >= 2) a = limit01(a);
  if (std::abs(b) >= 2) b = limit01(b);
  if (std::abs(ap) >= 2) ap = limit01(ap);
  if (std::abs(bp) >= 2) bp = limit01(bp);
  const double c = b - a;
  const double cp = bp - ap;
  double hPrime[3];
  double h[3];
  double deltaPrime[3];
  for (int i = 0; i < 3; ++i) {
    const double nuI = nu + 360.985647 * m[i];      // A.2.7
    const double n = m[i] + in.deltaT_s / 86400.0;  // A.2.8
    const double alphaPrime = alpha[1] + n * (a + b + c * n) / 2.0;
    deltaPrime[i] = delta[1] + n * (ap + bp + cp * n) / 2.0;
    double hp = std::fmod(nuI + sigma - alphaPrime, 360.0);  // A.2.9, limited to [−180, 180]
    if (hp > 180) hp -= 360;
    if (hp < -180) hp += 360;
    hPrime[i] = hp;
    h[i] = deg(std::asin(std::sin(phi) * std::sin(rad(deltaPrime[i])) +
                         std::cos(phi) * std::cos(rad(deltaPrime[i])) * std::cos(rad(hp))));  // A.2.10
  }
  auto toLocalHours = [&](double dayFraction) { return 24.0 * limit01(dayFraction + timezone_h / 24.0); };
  const double transit = m[0] - hPrime[0] / 360.0;  // A.2.11
  out.transit_h = toLocalHours(transit);
  out.transitElevation_deg = h[0];
  if (!out.polarDay && !out.polarNight) {
    // A.2.12–A.2.13: one Newton step on the elevation from the interpolated positions.
    const double rise =
        m[1] + (h[1] - kH0Prime) / (360.0 * std::cos(rad(deltaPrime[1])) * std::cos(phi) * std::sin(rad(hPrime[1])));
    const double set =
        m[2] + (h[2] - kH0Prime) / (360.0 * std::cos(rad(deltaPrime[2])) * std::cos(phi) * std::sin(rad(hPrime[2])));
    out.sunrise_h = toLocalHours(rise);
    out.sunset_h = toLocalHours(set);
  }
  return out;
}

}  // namespace facelight::geo
