// Civil time, Julian days (Meeus ch. 7 / SPA Table A4.1), leap years, ISO-8601 at the edge, ΔT polynomials.
#include "facelight/geo/time.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace facelight::geo {
namespace {

CivilTime civil(int y, int mo, int d, int h = 0, int mi = 0, double s = 0) { return CivilTime{y, mo, d, h, mi, s}; }

double jdOf(const CivilTime& t) {
  Result<double> r = julianDay(t);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? *r : 0.0;
}

TEST(JulianDay, MeeusTableA41) {
  // Meeus, Astronomical Algorithms 2nd ed., ch. 7 examples and table; repeated as SPA Table A4.1.
  struct Case {
    CivilTime t;
    double jd;
  };
  const Case cases[] = {{civil(2000, 1, 1, 12), 2451545.0},       {civil(1999, 1, 1), 2451179.5},
                        {civil(1987, 1, 27), 2446822.5},          {civil(1987, 6, 19, 12), 2446966.0},
                        {civil(1988, 1, 27), 2447187.5},          {civil(1988, 6, 19, 12), 2447332.0},
                        {civil(1900, 1, 1), 2415020.5},           {civil(1600, 1, 1), 2305447.5},
                        {civil(1600, 12, 31), 2305812.5},         {civil(837, 4, 10, 7, 12), 2026871.8},
                        {civil(-123, 12, 31), 1676496.5},         {civil(-122, 1, 1), 1676497.5},
                        {civil(-1000, 7, 12, 12), 1356001.0},     {civil(-1000, 2, 29), 1355866.5},
                        {civil(-1001, 8, 17, 21, 36), 1355671.4}, {civil(1957, 10, 4, 19, 26, 24), 2436116.31}};
  for (const auto& c : cases) EXPECT_NEAR(jdOf(c.t), c.jd, 1e-6) << c.t.year << "-" << c.t.month << "-" << c.t.day;
}

TEST(JulianDay, GregorianReformIsContinuous) {
  // 1582-10-04 (Julian) is followed by 1582-10-15 (Gregorian): one day apart.
  EXPECT_NEAR(jdOf(civil(1582, 10, 15)) - jdOf(civil(1582, 10, 4)), 1.0, 1e-9);
  EXPECT_FALSE(validateCivilTime(civil(1582, 10, 10)).ok());
}

TEST(CivilTime, LeapYears) {
  EXPECT_TRUE(isLeapYear(2000));
  EXPECT_TRUE(isLeapYear(2024));
  EXPECT_FALSE(isLeapYear(1900));
  EXPECT_FALSE(isLeapYear(2100));
  EXPECT_FALSE(isLeapYear(2023));
  EXPECT_TRUE(isLeapYear(1500));  // Julian calendar: every 4th year
  EXPECT_TRUE(validateCivilTime(civil(2024, 2, 29)).ok());
  EXPECT_TRUE(validateCivilTime(civil(2000, 2, 29)).ok());
  EXPECT_FALSE(validateCivilTime(civil(1900, 2, 29)).ok());
  EXPECT_FALSE(validateCivilTime(civil(2100, 2, 29)).ok());
  EXPECT_FALSE(validateCivilTime(civil(2023, 2, 29)).ok());
  // Day counts across February agree with the calendar: 2 days in 2024 (29th exists), 1 in 1900 and 2100.
  EXPECT_NEAR(jdOf(civil(2024, 3, 1)) - jdOf(civil(2024, 2, 28)), 2.0, 1e-9);
  EXPECT_NEAR(jdOf(civil(1900, 3, 1)) - jdOf(civil(1900, 2, 28)), 1.0, 1e-9);
  EXPECT_NEAR(jdOf(civil(2100, 3, 1)) - jdOf(civil(2100, 2, 28)), 1.0, 1e-9);
  // Whole years: 365 or 366 days.
  EXPECT_NEAR(jdOf(civil(2101, 1, 1)) - jdOf(civil(2100, 1, 1)), 365.0, 1e-9);
  EXPECT_NEAR(jdOf(civil(2001, 1, 1)) - jdOf(civil(2000, 1, 1)), 366.0, 1e-9);
}

TEST(CivilTime, RejectsBadFieldsWithTheirNames) {
  auto message = [](const CivilTime& t) {
    Status s = validateCivilTime(t);
    EXPECT_FALSE(s.ok());
    return s.ok() ? std::string() : s.error().message;
  };
  EXPECT_NE(message(civil(2026, 13, 1)).find("month"), std::string::npos);
  EXPECT_NE(message(civil(2026, 4, 31)).find("day"), std::string::npos);
  EXPECT_NE(message(civil(2026, 4, 1, 24)).find("hour"), std::string::npos);
  EXPECT_NE(message(civil(2026, 4, 1, 1, 60)).find("minute"), std::string::npos);
  EXPECT_NE(message(civil(2026, 4, 1, 1, 1, 60)).find("second"), std::string::npos);
  EXPECT_NE(message(civil(2026, 4, 1, 1, 1, std::nan(""))).find("second"), std::string::npos);
  EXPECT_NE(message(civil(6001, 1, 1)).find("year"), std::string::npos);
  EXPECT_TRUE(validateCivilTime(civil(2016, 12, 31, 23, 59, 60.5)).ok());  // leap second
}

TEST(Iso8601, ParsesZonesAndNormalisesToUtc) {
  struct Case {
    const char* text;
    CivilTime utc;
  };
  const Case cases[] = {
      {"2003-10-17T12:30:30-07:00", civil(2003, 10, 17, 19, 30, 30)},
      {"2003-10-17T19:30:30Z", civil(2003, 10, 17, 19, 30, 30)},
      {"2003-10-17 19:30:30.250z", civil(2003, 10, 17, 19, 30, 30.25)},
      {"2026-01-01T00:30+01:00", civil(2025, 12, 31, 23, 30, 0)},   // back across a year
      {"2024-02-28T23:00:00-02:00", civil(2024, 2, 29, 1, 0, 0)},   // into a leap day
      {"2100-02-28T23:00:00-02:00", civil(2100, 3, 1, 1, 0, 0)},    // 2100 has no 29 February
      {"2026-06-21T05:45:00+0545", civil(2026, 6, 21, 0, 0, 0)},    // basic offset, Nepal
      {"2026-06-21T12:00:00+14:00", civil(2026, 6, 20, 22, 0, 0)},  // Kiribati, across the date line
      {"2026-06-21T12:00:00-12:00", civil(2026, 6, 22, 0, 0, 0)},
      {"2016-12-31T23:59:60Z", civil(2016, 12, 31, 23, 59, 60)},       // a real leap second
      {"2017-01-01T00:59:60+01:00", civil(2016, 12, 31, 23, 59, 60)},  // the same one in CET
  };
  for (const auto& c : cases) {
    Result<CivilTime> r = parseIso8601(c.text);
    ASSERT_TRUE(r.ok()) << c.text << ": " << r.error().message;
    EXPECT_EQ(r->year, c.utc.year) << c.text;
    EXPECT_EQ(r->month, c.utc.month) << c.text;
    EXPECT_EQ(r->day, c.utc.day) << c.text;
    EXPECT_EQ(r->hour, c.utc.hour) << c.text;
    EXPECT_EQ(r->minute, c.utc.minute) << c.text;
    EXPECT_NEAR(r->second, c.utc.second, 1e-12) << c.text;
  }
}

TEST(Iso8601, RoundTripsThroughFormat) {
  Result<CivilTime> r = parseIso8601("2031-07-04T08:09:10.125Z");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(formatIso8601(*r), "2031-07-04T08:09:10.125Z");
}

TEST(Iso8601, RejectsWithClearErrors) {
  struct Case {
    const char* text;
    const char* mentions;
  };
  const Case cases[] = {
      {"2026-06-21T12:00:00", "time zone"}, {"2026-13-01T00:00Z", "month"},     {"2026-02-30T00:00Z", "day"},
      {"2023-02-29T00:00Z", "day"},         {"2026-06-21T25:00Z", "hour"},      {"2026-06-21T12:60Z", "minute"},
      {"2026-06-21T12:00:61Z", "second"},   {"2026-06-21T12:00:60Z", "second"},  // not a leap-second slot
      {"26-06-21T12:00Z", "column"},        {"2026-06-21", "column"},           {"2026-06-21T12:00+15:00", "offset"},
      {"2026-06-21T12:00Zjunk", "column"},  {"1500-01-01T00:00Z", "1583"},      {"", "column"},
      {"2026-06-21T12:00:00.Z", "decimal"},
  };
  for (const auto& c : cases) {
    Result<CivilTime> r = parseIso8601(c.text);
    ASSERT_FALSE(r.ok()) << c.text << " was accepted";
    EXPECT_NE(r.error().message.find(c.mentions), std::string::npos) << c.text << " → " << r.error().message;
  }
}

TEST(DeltaT, EspenakMeeusPolynomials) {
  // pvlib test value (numerics.md §5.1): 1985, February → 54.413442486 s.
  EXPECT_NEAR(estimateDeltaT_s(1985, 2), 54.413442486, 1e-6);
  // Observed ΔT at 2000.0 was 63.83 s (IERS); the 1986–2005 polynomial is fitted to such observations.
  EXPECT_NEAR(estimateDeltaT_s(2000, 1), 63.83, 0.2);
  // Neighbouring segments meet within a few seconds at their breakpoints (Espenak & Meeus fit them so).
  for (int year : {1600, 1700, 1800, 1860, 1900, 1920, 1941, 1961, 1986, 2005, 2050, 2150}) {
    const double before = estimateDeltaT_s(year - 1, 12);
    const double after = estimateDeltaT_s(year, 1);
    EXPECT_NEAR(before, after, 3.0) << year;
  }
}

}  // namespace
}  // namespace facelight::geo
