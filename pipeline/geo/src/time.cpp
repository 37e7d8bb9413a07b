#include "facelight/geo/time.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace facelight::geo {
namespace {

// Gregorian reform: 1582-10-04 (Julian) was followed by 1582-10-15 (Gregorian).
bool isGregorian(int year, int month, int day) {
  if (year != 1582) return year > 1582;
  if (month != 10) return month > 10;
  return day >= 15;
}

// Days since 1970-01-01 in the proleptic Gregorian calendar (H. Hinnant, "chrono-Compatible Low-Level Date
// Algorithms", days_from_civil). Used only to move a time by an offset of whole minutes.
std::int64_t daysFromCivil(std::int64_t y, int m, int d) {
  y -= m <= 2 ? 1 : 0;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

void civilFromDays(std::int64_t z, int& year, int& month, int& day) {
  z += 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const std::int64_t doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  day = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  month = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  year = static_cast<int>(yoe + era * 400 + (month <= 2 ? 1 : 0));
}

Error fieldError(const char* field, double value, const char* rule) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "time: %s = %g is out of range (%s)", field, value, rule);
  return makeError(buf);
}

// A tiny cursor over the ISO-8601 text; every failure names the column.
struct Cursor {
  std::string_view s;
  std::size_t pos = 0;
  bool atEnd() const { return pos >= s.size(); }
  char peek() const { return atEnd() ? '\0' : s[pos]; }
  bool digits(int n, int& out) {
    int v = 0;
    for (int i = 0; i < n; ++i) {
      if (pos >= s.size() || s[pos] < '0' || s[pos] > '9') return false;
      v = v * 10 + (s[pos++] - '0');
    }
    out = v;
    return true;
  }
  bool expect(char c) {
    if (peek() != c) return false;
    ++pos;
    return true;
  }
};

Error parseError(std::string_view text, std::size_t col, const char* what) {
  return makeError("time: cannot parse \"" + std::string(text) + "\" as ISO 8601 at column " + std::to_string(col + 1) +
                   ": " + what + " (expected YYYY-MM-DDThh:mm[:ss[.fff]] followed by Z or ±hh:mm)");
}

}  // namespace

bool isLeapYear(int year) {
  if (year <= 1582) return year % 4 == 0;  // Julian calendar (also for negative, astronomical years)
  return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
}

int daysInMonth(int year, int month) {
  static constexpr int kDays[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  if (month < 1 || month > 12) return 0;
  return month == 2 && isLeapYear(year) ? 29 : kDays[month - 1];
}

Status validateCivilTime(const CivilTime& t) {
  // SPA's validity range (Reda & Andreas 2008, §3.1: −2000 to 6000).
  if (t.year < -2000 || t.year > 6000) return fieldError("year", t.year, "-2000..6000, SPA's range");
  if (t.month < 1 || t.month > 12) return fieldError("month", t.month, "1..12");
  const int dim = daysInMonth(t.year, t.month);
  if (t.day < 1 || t.day > dim) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "time: day = %d does not exist in %04d-%02d (it has %d days)", t.day, t.year,
                  t.month, dim);
    return makeError(buf);
  }
  if (t.year == 1582 && t.month == 10 && t.day > 4 && t.day < 15)
    return fieldError("day", t.day, "1582-10-05..14 do not exist: the Gregorian reform skipped them");
  if (t.hour < 0 || t.hour > 23) return fieldError("hour", t.hour, "0..23");
  if (t.minute < 0 || t.minute > 59) return fieldError("minute", t.minute, "0..59");
  if (!std::isfinite(t.second) || t.second < 0) return fieldError("second", t.second, "finite, >= 0");
  const bool leapSecondSlot = t.hour == 23 && t.minute == 59;
  if (t.second >= (leapSecondSlot ? 61.0 : 60.0))
    return fieldError("second", t.second, leapSecondSlot ? "[0, 61) at 23:59 (leap second)" : "[0, 60)");
  return {};
}

Result<double> julianDay(const CivilTime& t) {
  if (Status s = validateCivilTime(t); !s) return s.error();
  // Reda & Andreas 2008 eq. 4 (Meeus eq. 7.1): INT is truncation towards zero of the paper's formula.
  int y = t.year;
  int m = t.month;
  // A leap second (23:59:60.x, validated above) is held at the next midnight (time.hpp): 60.x counted on would
  // come after the next day's 00:00:00.
  const double second = std::min(t.second, 60.0);
  const double dayFraction = t.day + (t.hour + (t.minute + second / 60.0) / 60.0) / 24.0;
  if (m < 3) {
    y -= 1;
    m += 12;
  }
  double b = 0;
  if (isGregorian(t.year, t.month, t.day)) {
    const int a = y / 100;  // positive for every Gregorian year, so truncation == floor
    b = 2 - a + a / 4;
  }
  // Both INT arguments are positive for SPA's years (≥ −2000), so floor equals the paper's truncation.
  return std::floor(365.25 * (y + 4716)) + std::floor(30.6001 * (m + 1)) + dayFraction + b - 1524.5;
}

Result<CivilTime> parseIso8601(std::string_view text) {
  Cursor c{text};
  CivilTime t;
  int offsetMin = 0;
  if (!c.digits(4, t.year)) return parseError(text, c.pos, "a 4-digit year");
  if (!c.expect('-')) return parseError(text, c.pos, "'-' after the year");
  if (!c.digits(2, t.month)) return parseError(text, c.pos, "a 2-digit month");
  if (!c.expect('-')) return parseError(text, c.pos, "'-' after the month");
  if (!c.digits(2, t.day)) return parseError(text, c.pos, "a 2-digit day");
  if (!c.expect('T') && !c.expect('t') && !c.expect(' ')) return parseError(text, c.pos, "'T' before the time");
  if (!c.digits(2, t.hour)) return parseError(text, c.pos, "a 2-digit hour");
  if (!c.expect(':')) return parseError(text, c.pos, "':' after the hour");
  if (!c.digits(2, t.minute)) return parseError(text, c.pos, "2-digit minutes");
  if (c.expect(':')) {
    int sec = 0;
    if (!c.digits(2, sec)) return parseError(text, c.pos, "2-digit seconds");
    t.second = sec;
    if (c.expect('.') || c.expect(',')) {
      double scale = 0.1;
      const std::size_t start = c.pos;
      while (!c.atEnd() && c.peek() >= '0' && c.peek() <= '9') {
        t.second += scale * (c.peek() - '0');
        scale *= 0.1;
        ++c.pos;
      }
      if (c.pos == start) return parseError(text, c.pos, "digits after the decimal mark");
    }
  }
  if (c.expect('Z') || c.expect('z')) {
    offsetMin = 0;
  } else if (c.peek() == '+' || c.peek() == '-') {
    const int sign = c.peek() == '-' ? -1 : 1;
    ++c.pos;
    int oh = 0;
    int om = 0;
    if (!c.digits(2, oh)) return parseError(text, c.pos, "a 2-digit offset hour");
    if (c.expect(':')) {
      if (!c.digits(2, om)) return parseError(text, c.pos, "2-digit offset minutes");
    } else if (!c.atEnd()) {
      if (!c.digits(2, om)) return parseError(text, c.pos, "2-digit offset minutes");
    }
    if (oh > 14 || om > 59) return parseError(text, c.pos, "an offset within ±14:00");
    offsetMin = sign * (oh * 60 + om);
  } else if (c.atEnd()) {
    return makeError("time: \"" + std::string(text) +
                     "\" has no time zone; append Z (UTC) or an offset such as +02:00 or -07:00");
  } else {
    return parseError(text, c.pos, "Z or an offset ±hh:mm");
  }
  if (!c.atEnd()) return parseError(text, c.pos, "the end of the text");
  if (t.year < 1583)
    return makeError("time: \"" + std::string(text) +
                     "\": ISO 8601 years before 1583 need a calendar agreement (ISO 8601 §3.2.1); give a later date");
  // Validate the local fields as written (the leap second only where it may fall in UTC, checked below).
  CivilTime local = t;
  if (local.second >= 60) local.second = 0;
  if (Status s = validateCivilTime(local); !s)
    return makeError(s.error().message + " in \"" + std::string(text) + "\"");
  if (t.second >= 61) return makeError("time: second >= 61 in \"" + std::string(text) + "\"");
  // Move to UTC in whole minutes; seconds are untouched by an offset.
  const std::int64_t minutes = daysFromCivil(t.year, t.month, t.day) * 1440 + t.hour * 60 + t.minute - offsetMin;
  const std::int64_t days = minutes >= 0 ? minutes / 1440 : -((-minutes + 1439) / 1440);
  const std::int64_t minuteOfDay = minutes - days * 1440;
  CivilTime utc;
  civilFromDays(days, utc.year, utc.month, utc.day);
  utc.hour = static_cast<int>(minuteOfDay / 60);
  utc.minute = static_cast<int>(minuteOfDay % 60);
  utc.second = t.second;
  if (Status s = validateCivilTime(utc); !s)
    return makeError(s.error().message + " (UTC form of \"" + std::string(text) + "\"; a leap second is 23:59:60 UTC)");
  return utc;
}

std::string formatIso8601(const CivilTime& t) {
  char buf[64];
  const double ms = std::floor(t.second * 1000.0 + 0.5);
  const int whole = static_cast<int>(ms / 1000.0);
  const int frac = static_cast<int>(ms - whole * 1000.0);
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", t.year, t.month, t.day, t.hour, t.minute, whole,
                frac);
  return buf;
}

double estimateDeltaT_s(int year, int month) {
  // Espenak & Meeus 2006, "Five Millennium Canon of Solar Eclipses" (NASA/TP-2006-214141), §2.6 polynomials,
  // as published at eclipse.gsfc.nasa.gov/SEcat5/deltatpoly.html.
  const double y = year + (month - 0.5) / 12.0;
  auto longTerm = [](double yy) {
    const double u = (yy - 1820.0) / 100.0;
    return -20.0 + 32.0 * u * u;
  };
  if (year < -500) return longTerm(y);
  if (year < 500) {
    const double u = y / 100.0;
    return 10583.6 +
           u * (-1014.41 + u * (33.78311 + u * (-5.952053 + u * (-0.1798452 + u * (0.022174192 + u * 0.0090316521)))));
  }
  if (year < 1600) {
    const double u = (y - 1000.0) / 100.0;
    return 1574.2 +
           u * (-556.01 + u * (71.23472 + u * (0.319781 + u * (-0.8503463 + u * (-0.005050998 + u * 0.0083572073)))));
  }
  if (year < 1700) {
    const double t = y - 1600.0;
    return 120.0 + t * (-0.9808 + t * (-0.01532 + t / 7129.0));
  }
  if (year < 1800) {
    const double t = y - 1700.0;
    return 8.83 + t * (0.1603 + t * (-0.0059285 + t * (0.00013336 - t / 1174000.0)));
  }
  if (year < 1860) {
    const double t = y - 1800.0;
    return 13.72 +
           t * (-0.332447 +
                t * (0.0068612 + t * (0.0041116 + t * (-0.00037436 + t * (0.0000121272 +
                                                                          t * (-0.0000001699 + t * 0.000000000875))))));
  }
  if (year < 1900) {
    const double t = y - 1860.0;
    return 7.62 + t * (0.5737 + t * (-0.251754 + t * (0.01680668 + t * (-0.0004473624 + t / 233174.0))));
  }
  if (year < 1920) {
    const double t = y - 1900.0;
    return -2.79 + t * (1.494119 + t * (-0.0598939 + t * (0.0061966 - t * 0.000197)));
  }
  if (year < 1941) {
    const double t = y - 1920.0;
    return 21.20 + t * (0.84493 + t * (-0.076100 + t * 0.0020936));
  }
  if (year < 1961) {
    const double t = y - 1950.0;
    return 29.07 + t * (0.407 + t * (-1.0 / 233.0 + t / 2547.0));
  }
  if (year < 1986) {
    const double t = y - 1975.0;
    return 45.45 + t * (1.067 + t * (-1.0 / 260.0 - t / 718.0));
  }
  if (year < 2005) {
    const double t = y - 2000.0;
    return 63.86 + t * (0.3345 + t * (-0.060374 + t * (0.0017275 + t * (0.000651814 + t * 0.00002373599))));
  }
  if (year < 2050) {
    const double t = y - 2000.0;
    return 62.92 + t * (0.32217 + t * 0.005589);
  }
  if (year < 2150) return longTerm(y) - 0.5628 * (2150.0 - y);
  return longTerm(y);
}

}  // namespace facelight::geo
