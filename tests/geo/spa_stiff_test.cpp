// SPA at its stiff and extreme inputs (numerics.md §5.1 / §5.2): invalid inputs, poles, the date line, midnight
// sun and polar night, refraction at and below the horizon, the sun at the zenith, a high-parallax case, the
// years 1900 and 2100, and the cheap algorithm's error against SPA.
#include <gtest/gtest.h>

#include <cmath>

#include "facelight/geo/solar.hpp"
#include "facelight/geo/spa.hpp"

namespace facelight::geo {
namespace {

SpaInput site(double lat, double lon, CivilTime t) {
  SpaInput in;
  in.utc = t;
  in.latitude_deg = lat;
  in.longitude_deg = lon;
  in.deltaT_s = estimateDeltaT_s(t.year, t.month);
  return in;
}

SpaResult spa(const SpaInput& in) {
  Result<SpaResult> r = computeSpa(in);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? *r : SpaResult{};
}

/// Minutes after 00:00 UTC on the given day, as a civil time.
CivilTime atMinute(int y, int mo, int d, int minuteOfDay) {
  return CivilTime{y, mo, d, minuteOfDay / 60, minuteOfDay % 60, 0.0};
}

TEST(SpaInputs, RejectedWithTheFieldNamed) {
  const SpaInput good = site(39.742476, -105.1786, CivilTime{2003, 10, 17, 19, 30, 30});
  ASSERT_TRUE(computeSpa(good).ok());
  struct Case {
    SpaInput in;
    const char* field;
  };
  std::vector<Case> cases;
  auto with = [&](auto edit, const char* field) {
    SpaInput in = good;
    edit(in);
    cases.push_back({in, field});
  };
  with([](SpaInput& in) { in.latitude_deg = 90.0000001; }, "latitude_deg");
  with([](SpaInput& in) { in.latitude_deg = -91; }, "latitude_deg");
  with([](SpaInput& in) { in.latitude_deg = std::nan(""); }, "latitude_deg");
  with([](SpaInput& in) { in.longitude_deg = 180.5; }, "longitude_deg");
  with([](SpaInput& in) { in.longitude_deg = INFINITY; }, "longitude_deg");
  with([](SpaInput& in) { in.pressure_mbar = 0; }, "pressure_mbar");
  with([](SpaInput& in) { in.temperature_C = -300; }, "temperature_C");
  with([](SpaInput& in) { in.deltaUt1_s = 1.0; }, "deltaUt1_s");
  with([](SpaInput& in) { in.deltaT_s = 90000; }, "deltaT_s");  // beyond a day (kMaxDeltaT_s)
  with([](SpaInput& in) { in.elevation_m = -7e6; }, "elevation_m");
  with([](SpaInput& in) { in.atmosRefract_deg = 6; }, "atmosRefract_deg");
  with([](SpaInput& in) { in.utc.month = 0; }, "month");
  with([](SpaInput& in) { in.utc.day = 32; }, "day");
  with([](SpaInput& in) { in.utc.hour = 24; }, "hour");
  with([](SpaInput& in) { in.utc.second = -1; }, "second");
  with([](SpaInput& in) { in.utc.year = -2001; }, "year");
  with([](SpaInput& in) { in.surface = SpaSurface{400, 0}; }, "slope_deg");
  for (const auto& c : cases) {
    Result<SpaResult> r = computeSpa(c.in);
    ASSERT_FALSE(r.ok()) << c.field << " accepted";
    EXPECT_NE(r.error().message.find(c.field), std::string::npos) << r.error().message;
    EXPECT_FALSE(solarPosition(c.in, SolarAlgorithm::Fast).ok()) << c.field << " accepted by the fast path";
  }
  // The limits themselves are valid.
  for (double lat : {-90.0, 90.0})
    for (double lon : {-180.0, 180.0}) EXPECT_TRUE(computeSpa(site(lat, lon, good.utc)).ok());
}

TEST(SpaStiff, DateLineBothSidesAgree) {
  // Longitude +180 and −180 are the same meridian: identical sun (H differs by exactly 360°).
  for (int hour : {0, 6, 11, 18, 23}) {
    const CivilTime t{2026, 3, 20, hour, 17, 0};
    const SpaResult east = spa(site(-17.7, 180.0, t));
    const SpaResult west = spa(site(-17.7, -180.0, t));
    EXPECT_NEAR(east.zenith_deg, west.zenith_deg, 1e-9) << hour;
    EXPECT_NEAR(east.azimuth_deg, west.azimuth_deg, 1e-9) << hour;
    // And a hair either side of it is continuous (0.0001° of longitude moves the sun by about that much).
    const SpaResult justEast = spa(site(-17.7, 179.9999, t));
    EXPECT_NEAR(justEast.zenith_deg, east.zenith_deg, 2e-4);
  }
}

TEST(SpaStiff, PolesElevationEqualsDeclination) {
  // At the geographic poles every hour angle gives the same elevation: e0 = ±δ′ (eq. 41 with φ = ±90°).
  for (int month : {3, 6, 9, 12}) {
    for (int hour : {0, 7, 13, 21}) {
      const CivilTime t{2026, month, 15, hour, 0, 0};
      const SpaResult north = spa(site(90.0, 0.0, t));
      EXPECT_NEAR(north.e0_deg, north.deltaPrime_deg, 1e-9);
      const SpaResult south = spa(site(-90.0, 0.0, t));
      EXPECT_NEAR(south.e0_deg, -south.deltaPrime_deg, 1e-9);
      for (const SpaResult* r : {&north, &south}) {
        EXPECT_TRUE(std::isfinite(r->azimuth_deg));
        EXPECT_GE(r->azimuth_deg, 0.0);
        EXPECT_LT(r->azimuth_deg, 360.0);
      }
      // From the north pole every direction is south: the sun's azimuth is 180° + the hour angle (mod 360).
      const double expected = std::fmod(north.hPrime_deg + 180.0 + 720.0, 360.0);
      EXPECT_NEAR(std::remainder(north.azimuth_deg - expected, 360.0), 0.0, 1e-6);
    }
  }
}

TEST(SpaStiff, MidnightSunAtLongyearbyen) {
  // 78.22 N, 15.65 E at the June solstice: the sun never sets; at its lowest (lower culmination, H′ = 180°)
  // eq. 41 reduces to e0 = φ + δ′ − 90°.
  const double lat = 78.22;
  double minE = 90;
  SpaResult atMin;
  for (int minute = 0; minute < 24 * 60; ++minute) {
    const SpaResult r = spa(site(lat, 15.65, atMinute(2026, 6, 21, minute)));
    if (r.e0_deg < minE) {
      minE = r.e0_deg;
      atMin = r;
    }
    Result<SunPosition> sun = solarPosition(site(lat, 15.65, atMinute(2026, 6, 21, minute)));
    ASSERT_TRUE(sun.ok());
    EXPECT_TRUE(sun->aboveHorizon) << "minute " << minute;
  }
  EXPECT_GT(minE, 10.0);
  EXPECT_NEAR(std::remainder(atMin.hPrime_deg - 180.0, 360.0), 0.0, 0.26);  // sampled every minute = 0.25°
  EXPECT_NEAR(atMin.e0_deg, lat + atMin.deltaPrime_deg - 90.0, 2e-4);
}

TEST(SpaStiff, PolarNightHasNoSunAndNoRefraction) {
  // Same site at the December solstice: the sun never rises; at its highest e0 = 90° − φ + δ′ (δ′ < 0).
  const double lat = 78.22;
  double maxE = -90;
  SpaResult atMax;
  for (int minute = 0; minute < 24 * 60; minute += 2) {
    const SpaInput in = site(lat, 15.65, atMinute(2026, 12, 21, minute));
    const SpaResult r = spa(in);
    if (r.e0_deg > maxE) {
      maxE = r.e0_deg;
      atMax = r;
    }
    // Below −(0.26667 + 0.5667)° SPA applies no refraction: the apparent and geometric positions coincide.
    EXPECT_EQ(r.deltaE_deg, 0.0);
    EXPECT_EQ(r.zenith_deg, r.zenith0_deg);
    Result<SunPosition> sun = solarPosition(in);
    ASSERT_TRUE(sun.ok());
    EXPECT_FALSE(sun->aboveHorizon);
  }
  EXPECT_LT(maxE, -10.0);
  EXPECT_NEAR(atMax.e0_deg, 90.0 - lat + atMax.deltaPrime_deg, 1e-3);
}

TEST(SunTimes, RiseAndSetAreWhereTheGeometricElevationIsMinus0833) {
  // Independent check of Appendix A.2's interpolation: evaluate the full SPA at the returned instants; the
  // geometric elevation there must be h0' = −0.8333° (to 0.005°, a second or two of time), and at transit the
  // sun must be on the meridian (H′ = 0) at the reported elevation.
  struct Site {
    double lat, lon, tz;
    CivilTime day;
  };
  const Site sites[] = {{39.742476, -105.1786, -7, {2003, 10, 17, 0, 0, 0}},
                        {-33.9, 18.4, 2, {2026, 6, 21, 0, 0, 0}},
                        {64.1, -21.9, 0, {2026, 3, 20, 0, 0, 0}},
                        {1.3, 103.8, 8, {2024, 2, 29, 0, 0, 0}},
                        {-17.7, 178.0, 12, {2026, 12, 31, 0, 0, 0}}};
  for (const auto& s : sites) {
    SpaInput in = site(s.lat, s.lon, s.day);
    Result<SunTimes> t = computeSunTimes(in, s.tz);
    ASSERT_TRUE(t.ok()) << t.error().message;
    ASSERT_TRUE(t->sunrise_h && t->sunset_h);
    for (const auto& [which, hours] :
         {std::pair{"rise", *t->sunrise_h}, std::pair{"set", *t->sunset_h}, std::pair{"transit", t->transit_h}}) {
      // Local hours back to a UTC instant on the same UT date as the algorithm's 0 h UT.
      const double utcHours = hours - s.tz;
      SpaInput at = in;
      Result<double> jd = julianDay(s.day);
      ASSERT_TRUE(jd.ok());
      const double jd0 = *jd;
      // Find the instant within ±1 day of 0 h UT whose local time is `hours` and which is closest to the event:
      // the algorithm reports the event of the UT date, possibly before 0 h UT or after 24 h UT in local terms.
      double best = 1e9;
      SpaResult atBest;
      for (int dayShift = -1; dayShift <= 1; ++dayShift) {
        const double jdEvent = jd0 + (utcHours + 24.0 * dayShift) / 24.0;
        // Convert the JD to a civil UTC time (Meeus ch. 7, Gregorian).
        const double z = std::floor(jdEvent + 0.5);
        const double f = jdEvent + 0.5 - z;
        const double alpha = std::floor((z - 1867216.25) / 36524.25);
        const double a = z + 1 + alpha - std::floor(alpha / 4);
        const double b = a + 1524;
        const double c = std::floor((b - 122.1) / 365.25);
        const double d = std::floor(365.25 * c);
        const double e = std::floor((b - d) / 30.6001);
        const double dayFrac = b - d - std::floor(30.6001 * e) + f;
        at.utc.month = static_cast<int>(e < 14 ? e - 1 : e - 13);
        at.utc.year = static_cast<int>(at.utc.month > 2 ? c - 4716 : c - 4715);
        at.utc.day = static_cast<int>(std::floor(dayFrac));
        const double secs = (dayFrac - at.utc.day) * 86400.0;
        at.utc.hour = static_cast<int>(secs / 3600);
        at.utc.minute = static_cast<int>((secs - at.utc.hour * 3600) / 60);
        at.utc.second = secs - at.utc.hour * 3600 - at.utc.minute * 60;
        const SpaResult r = spa(at);
        const double err = std::string(which) == "transit" ? std::abs(std::remainder(r.hPrime_deg, 360.0))
                                                           : std::abs(r.e0_deg + 0.8333);
        if (err < best) {
          best = err;
          atBest = r;
        }
      }
      EXPECT_LT(best, 0.005) << s.lat << " " << which;
      if (std::string(which) == "transit") {
        EXPECT_NEAR(atBest.e0_deg, t->transitElevation_deg, 0.01) << s.lat;
      }
    }
  }
}

TEST(SunTimes, PolarDayAndNight) {
  Result<SunTimes> june = computeSunTimes(site(78.22, 15.65, CivilTime{2026, 6, 21, 0, 0, 0}), 2);
  ASSERT_TRUE(june.ok());
  EXPECT_TRUE(june->polarDay);
  EXPECT_FALSE(june->sunrise_h.has_value());
  EXPECT_GT(june->transitElevation_deg, 30);
  Result<SunTimes> december = computeSunTimes(site(78.22, 15.65, CivilTime{2026, 12, 21, 0, 0, 0}), 1);
  ASSERT_TRUE(december.ok());
  EXPECT_TRUE(december->polarNight);
  EXPECT_FALSE(december->sunset_h.has_value());
  EXPECT_LT(december->transitElevation_deg, -10);
  EXPECT_FALSE(computeSunTimes(site(10, 10, CivilTime{2026, 1, 1, 0, 0, 0}), 25).ok());
}

TEST(SpaStiff, RefractionAtAndBelowTheHorizon) {
  // Eq. 42 by hand: at e0 = 0, P = 1010 mbar, T = 10 °C, Δe = 1.02 / (60 tan(10.3/5.11 °)) = 0.4830321230741662°.
  EXPECT_NEAR(spaRefractionCorrection_deg(0.0, 1010, 10, 0.5667), 0.4830321230741662, 1e-12);
  EXPECT_NEAR(spaRefractionCorrection_deg(10.0, 1010, 10, 0.5667), 0.09012801338558873, 1e-12);
  // Just above the cut-off −(0.26667 + 0.5667) = −0.83337° refraction applies, just below it does not.
  EXPECT_NEAR(spaRefractionCorrection_deg(-0.83, 1010, 10, 0.5667), 0.6176698021857621, 1e-12);
  EXPECT_EQ(spaRefractionCorrection_deg(-0.8334, 1010, 10, 0.5667), 0.0);
  EXPECT_EQ(spaRefractionCorrection_deg(-30.0, 1010, 10, 0.5667), 0.0);
  // The cut-off moves with atmos_refract.
  EXPECT_GT(spaRefractionCorrection_deg(-0.9, 1010, 10, 0.7), 0.0);
  // Linear in pressure, ∝ 1/(273 + T).
  EXPECT_NEAR(spaRefractionCorrection_deg(0.0, 505, 10, 0.5667), 0.4830321230741662 / 2, 1e-12);
  EXPECT_NEAR(spaRefractionCorrection_deg(0.0, 1010, -10, 0.5667), 0.4830321230741662 * 283.0 / 263.0, 1e-12);

  // Through the full algorithm at sunrise in Golden, CO: as e0 crosses the cut-off, e jumps from e0 to e0 + Δe
  // and is monotone in time on both sides of the jump.
  double previousE = -90;
  bool sawUnrefracted = false;
  bool sawRefracted = false;
  for (int second = 0; second < 40 * 60; second += 20) {
    SpaInput in = site(39.742476, -105.1786, CivilTime{2003, 10, 17, 12, 50, 0});
    const int total = 50 * 60 + second;
    in.utc.hour = 12 + total / 3600;
    in.utc.minute = (total / 60) % 60;
    in.utc.second = total % 60;
    const SpaResult r = spa(in);
    if (r.e0_deg < -0.83337) {
      sawUnrefracted = true;
      EXPECT_EQ(r.e_deg, r.e0_deg);
    } else {
      sawRefracted = true;
      EXPECT_NEAR(r.deltaE_deg, spaRefractionCorrection_deg(r.e0_deg, in.pressure_mbar, in.temperature_C, 0.5667), 0);
      if (r.e0_deg < 0.5) {
        EXPECT_GT(r.deltaE_deg, 0.35);  // about half a degree at the horizon
      }
    }
    EXPECT_GT(r.e_deg, previousE);
    previousE = r.e_deg;
  }
  EXPECT_TRUE(sawUnrefracted);
  EXPECT_TRUE(sawRefracted);
}

TEST(SpaStiff, SunAtTheZenith) {
  // Put the observer at the sub-solar point: latitude δ, longitude where H = 0. Zenith ≈ 0 (up to the
  // topocentric parallax, < 0.0025°), and the azimuth stays finite.
  const CivilTime t{2026, 5, 1, 10, 0, 0};
  const SpaResult g = spa(site(0.0, 0.0, t));
  const double lon = std::remainder(g.alpha_deg - g.nu_deg, 360.0);
  const SpaResult r = spa(site(g.delta_deg, lon, t));
  EXPECT_LT(r.zenith0_deg, 0.003);
  EXPECT_TRUE(std::isfinite(r.azimuth_deg));
  Result<SunPosition> sun = solarPosition(site(g.delta_deg, lon, t));
  ASSERT_TRUE(sun.ok());
  EXPECT_NEAR(sun->directionEnu.z(), 1.0, 1e-8);
  EXPECT_NEAR(sun->directionEnu.norm(), 1.0, 1e-12);
}

TEST(SpaStiff, HighParallaxCaseChecksDeltaAlphaUnits) {
  // numerics.md §5.1: an old spa.c took cos(Δα) with Δα in degrees, invisible in the reference case. At 8 km
  // elevation and H near 90° the parallax in right ascension is largest; check it against the first-order
  // closed form Δα ≈ −x sin ξ sin H / cos δ (Meeus eq. 40.2 to first order) and δ′ likewise.
  SpaInput in = site(10.0, 0.0, CivilTime{2026, 3, 20, 18, 0, 0});
  in.elevation_m = 8000;
  const SpaResult r = spa(in);
  const double x = r.observerX;  // the observer's geocentric terms (eqs. 35–37) are not what is under test here
  const double y = r.observerY;
  EXPECT_NEAR(std::hypot(x, y), 1.0 + in.elevation_m / 6378140.0, 4e-3);  // ρ ≈ 1 + h/a (flattening 1/298)
  const double xi = degToRad(r.xi_deg);
  const double h = degToRad(r.h_deg);
  const double d = degToRad(r.delta_deg);
  const double dAlphaFirstOrder = -x * std::sin(xi) * std::sin(h) / std::cos(d);
  EXPECT_GT(std::abs(r.deltaAlpha_deg), 0.002);
  EXPECT_NEAR(degToRad(r.deltaAlpha_deg), dAlphaFirstOrder, 1e-9);
  const double dDeltaFirstOrder = -(y * std::cos(d) - x * std::cos(h) * std::sin(d)) * std::sin(xi);
  EXPECT_NEAR(degToRad(r.deltaPrime_deg - r.delta_deg), dDeltaFirstOrder, 1e-9);
}

TEST(SpaStiff, Years1900And2100AgreeWithTheIndependentSeries) {
  // The Meeus low-accuracy series shares no code with SPA's VSOP87/nutation tables; at 1900 and 2100 (both
  // non-leap century years) the two must agree to the series' accuracy (a few 0.01°, ΔT the same for both).
  for (int year : {1900, 2100}) {
    for (int month : {2, 3, 6, 12}) {
      const int day = month == 2 ? 28 : 21;
      for (int hour = 0; hour < 24; hour += 3) {
        SpaInput in = site(45.0, 7.0, CivilTime{year, month, day, hour, 0, 0});
        const SpaResult a = spa(in);
        Result<FastSolarResult> b = computeFastSolar(in);
        ASSERT_TRUE(b.ok());
        EXPECT_NEAR(a.zenith0_deg, b->zenith0_deg, 0.03) << year << "-" << month << " " << hour;
        EXPECT_NEAR(std::remainder(a.azimuth_deg - b->azimuth_deg, 360.0), 0.0, 0.05) << year << "-" << month;
        EXPECT_NEAR(a.delta_deg, b->declination_deg, 0.01);
      }
    }
  }
}

TEST(FastSolar, WithinItsClaimedErrorOverAYear) {
  // Every 7 h over 2026 at five latitudes, sun above the horizon: geometric zenith and azimuth·sin(zenith)
  // (the angular size of an azimuth error on the sky) within 0.02° of SPA. The full table (1-minute steps) is
  // produced by `facelight-sun accuracy`.
  double worst = 0;
  for (double lat : {-60.0, -23.0, 0.0, 40.0, 66.0}) {
    for (int hour = 0; hour < 365 * 24; hour += 7) {
      const int dayOfYear = hour / 24;
      int month = 1;
      int day = dayOfYear + 1;
      while (day > daysInMonth(2026, month)) day -= daysInMonth(2026, month++);
      SpaInput in = site(lat, 12.5, CivilTime{2026, month, day, hour % 24, 0, 0});
      const SpaResult a = spa(in);
      if (a.e0_deg < 0) continue;
      Result<SunPosition> fast = solarPosition(in, SolarAlgorithm::Fast);
      ASSERT_TRUE(fast.ok());
      const double angle = radToDeg(angleBetween(sunPositionFromSpa(a).directionEnu, fast->directionEnu));
      worst = std::max(worst, angle);
    }
  }
  EXPECT_LT(worst, 0.02);
  EXPECT_GT(worst, 1e-4);  // it *is* a different algorithm: identical output would mean the test compares SPA to SPA
}

}  // namespace
}  // namespace facelight::geo
