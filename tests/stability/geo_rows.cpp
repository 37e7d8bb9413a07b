// Time and solar position (pipeline/geo) at their extremes: ΔT over SPA's years −2000…6000, SPA there, a leap
// second, the Meeus/SPA Julian-day table, the official SPA test vector. Double only.
#include <gtest/gtest.h>

#include "facelight/geo/spa.hpp"
#include "facelight/geo/time.hpp"
#include "table.hpp"

namespace facelight::geo {
namespace {

using stability::kNone;
using stability::record;
using stability::sci;

TEST(StabilityGeo, SpaAcrossItsYearsWithTheEstimatedDeltaT) {
  // Before the fix SPA refused |ΔT| > 8000 s (NREL spa.c's limit), i.e. its own years before ≈400 and after ≈3400.
  for (const int year : {-2000, -500, 0, 400, 3000, 3500, 6000}) {
    SpaInput in;
    in.utc = CivilTime{year, 6, 21, 12, 0, 0};
    in.latitude_deg = 37.97;
    in.longitude_deg = 23.72;
    in.deltaT_s = estimateDeltaT_s(year, 6);
    const auto r = computeSpa(in);
    // Espenak & Meeus: before −500 and after 2150 (away from the 2050–2150 blend) ΔT is −20 + 32u², u = (y−1820)/100.
    const double y = year + 5.5 / 12.0, u = (y - 1820) / 100;
    const bool parabola = year < -500 || year > 2150;
    const double err = parabola ? std::abs(in.deltaT_s - (-20 + 32 * u * u)) : 0;
    record({"geo/spa", "year " + std::to_string(year) + ", ΔT estimated", "Athens, 21 June 12:00 UTC",
            parabola ? "ΔT: the long-term parabola (closed form)" : "SPA accepts; ΔT from the −500…2150 polynomials",
            r ? "ΔT " + sci(in.deltaT_s) + " s (err " + sci(err) + "), zenith " + sci(r->zenith_deg) + "°"
              : "refused: " + r.error().message,
            kNone, "accepted, finite, ΔT err < 1e-9 s", r.ok() && std::isfinite(r->zenith_deg) && err < 1e-9});
  }
}

TEST(StabilityGeo, DeltaTAgainstPvlib) {
  // pvlib's test values (numerics.md §5.1; pvlib implements the same Espenak & Meeus polynomials independently).
  const int years[] = {-499, 500, 1000, 1500, 1800, 1860, 1900, 1950, 1970, 1985, 1990, 2000, 2005, 2050, 2150};
  const double expect[] = {17184.831, 5708.8051, 1573.0419, 198.01820, 13.596506, 7.8316585, -2.1171894, 29.289261,
                           40.824887, 54.724581, 57.426651, 64.108015, 65.038015, 94.952955, 330.50693};
  const int months[] = {1, 2, 3, 4, 5, 6, 6, 7, 8, 9, 10, 11, 12, 12, 12};  // pvlib's test months
  double worst = 0;
  for (std::size_t i = 0; i < std::size(years); ++i)
    worst = std::max(worst,
                     std::abs(estimateDeltaT_s(years[i], months[i]) - expect[i]) / std::max(1.0, std::abs(expect[i])));
  const double feb1985 = std::abs(estimateDeltaT_s(1985, 2) - 54.413442486);
  record({"geo/time", "ΔT at pvlib's 15 years and 1985-02", "years −499 … 2150 (pvlib's months), 1985 February",
          "pvlib test values", sci(worst) + " relative (1985-02: " + sci(feb1985) + " s)", kNone,
          "relative < 1e-6, 1985-02 < 1e-6 s", worst < 1e-6 && feb1985 < 1e-6});
}

TEST(StabilityGeo, LeapSecondNeverRunsTimeBackwards) {
  // Before the fix 23:59:60.5 was 0.5 s after the next 00:00:00 (up to 1 s at 60.999): time ran backwards.
  const CivilTime seq[] = {{2016, 12, 31, 23, 59, 59.0}, {2016, 12, 31, 23, 59, 59.9},   {2016, 12, 31, 23, 59, 60.0},
                           {2016, 12, 31, 23, 59, 60.5}, {2016, 12, 31, 23, 59, 60.999}, {2017, 1, 1, 0, 0, 0.0},
                           {2017, 1, 1, 0, 0, 0.5}};
  double worstBack = 0, prev = -1e300;
  bool ok = true;
  for (const CivilTime& t : seq) {
    const auto jd = julianDay(t);
    ok = ok && jd.ok();
    if (!jd) break;
    worstBack = std::max(worstBack, (prev - *jd) * 86400.0);
    prev = *jd;
  }
  const auto mid = julianDay(CivilTime{2017, 1, 1, 0, 0, 0}), leap = julianDay(CivilTime{2016, 12, 31, 23, 59, 60.5});
  const double held = mid && leap ? std::abs(*leap - *mid) * 86400.0 : NAN;
  record({"geo/time", "leap second 2016-12-31 23:59:60.x",
          "59.0, 59.9, 60.0, 60.5, 60.999, then 00:00:00.0, 00:00:00.5", "monotone UT; 60.x held at the next midnight",
          "largest step back " + sci(worstBack) + " s; 60.5 − midnight " + sci(held) + " s", kNone,
          "no step back, 60.5 at midnight (< 1e-4 s: JD's rounding)", ok && worstBack <= 0 && held < 1e-4});
}

TEST(StabilityGeo, JulianDaysOfMeeusTable) {
  struct Case {
    CivilTime t;
    double jd;
  };
  const Case cases[] = {{{2000, 1, 1, 12, 0, 0}, 2451545.0},   {{1999, 1, 1, 0, 0, 0}, 2451179.5},
                        {{1987, 1, 27, 0, 0, 0}, 2446822.5},   {{1987, 6, 19, 12, 0, 0}, 2446966.0},
                        {{1988, 1, 27, 0, 0, 0}, 2447187.5},   {{1988, 6, 19, 12, 0, 0}, 2447332.0},
                        {{1900, 1, 1, 0, 0, 0}, 2415020.5},    {{1600, 1, 1, 0, 0, 0}, 2305447.5},
                        {{1600, 12, 31, 0, 0, 0}, 2305812.5},  {{837, 4, 10, 7, 12, 0}, 2026871.8},
                        {{-123, 12, 31, 0, 0, 0}, 1676496.5},  {{-122, 1, 1, 0, 0, 0}, 1676497.5},
                        {{-1000, 7, 12, 12, 0, 0}, 1356001.0}, {{-1000, 2, 29, 0, 0, 0}, 1355866.5},
                        {{-1001, 8, 17, 21, 36, 0}, 1355671.4}};
  double worst = 0;
  for (const Case& c : cases) {
    const auto jd = julianDay(c.t);
    worst = jd ? std::max(worst, std::abs(*jd - c.jd)) : NAN;
    if (!jd) break;
  }
  record({"geo/time", "Julian days, Meeus ch. 7 / SPA Table A4.1", "15 dates, −1001-08-17 … 2000-01-01",
          "the published Julian days", sci(worst * 86400) + " s", kNone, "< 1e-3 s", worst * 86400 < 1e-3});
}

TEST(StabilityGeo, SpaOfficialTestVector) {
  const SpaInput in = spaTestVector();
  const auto r = computeSpa(in);
  const double err =
      r ? std::max(std::abs(r->zenith_deg - 50.1116220240297), std::abs(r->azimuth_deg - 194.340240510192)) : NAN;
  record({"geo/spa", "the official test vector (spa_tester.c)", "2003-10-17 19:30:30 UT, Golden CO",
          "NREL's zenith 50.1116220240297°, azimuth 194.340240510192° (a C# port's doubles)", sci(err) + "°", kNone,
          "< 1e-6°", err < 1e-6});
}

}  // namespace
}  // namespace facelight::geo
