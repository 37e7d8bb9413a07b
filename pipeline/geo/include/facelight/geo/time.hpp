#pragma once
// Civil UTC time for the solar-position code: validation, ISO-8601 parsing (the CLI edge), Julian days and ΔT.
//
// Calendars: `julianDay` follows Reda & Andreas 2008 (NREL/TP-560-34302) eq. 4, which is Meeus, "Astronomical
// Algorithms" (2nd ed.) eq. 7.1: Gregorian from 1582-10-15, Julian calendar before (B = 0), so the Meeus/SPA Table
// A4.1 Julian days hold for historical dates. ISO 8601 is proleptic Gregorian; `parseIso8601` normalises the
// offset with proleptic-Gregorian day arithmetic, which is the same calendar for every date after 1582-10-15.
#include <cstdint>
#include <string>
#include <string_view>

#include "facelight/core/result.hpp"

namespace facelight::geo {

/// A civil date and time of day on the UTC scale. `second` may reach 60.x only as a leap second (23:59:60).
struct CivilTime {
  int year = 2000;
  int month = 1;  ///< 1..12
  int day = 1;    ///< 1..days in month
  int hour = 0;   ///< 0..23
  int minute = 0;
  double second = 0;  ///< [0, 60), or [60, 61) at 23:59
};

/// True for leap years of the calendar julianDay() uses (Gregorian from 1583 on, Julian before).
[[nodiscard]] bool isLeapYear(int year);
[[nodiscard]] int daysInMonth(int year, int month);

/// Checks every field (and that the date exists: 1582-10-05..14 were skipped by the Gregorian reform).
/// The message names the field and its value.
[[nodiscard]] Status validateCivilTime(const CivilTime& t);

/// Julian day (UT) of a civil time, SPA eq. 4 / Meeus eq. 7.1. Rejects invalid times. A leap second
/// (23:59:60.x) gives the Julian day of the next midnight: the UT day has 86400 s, and counting 60.x on would put
/// the leap second after the next day's 00:00:00, so time would run backwards by up to a second when the next day
/// starts. UT stands still for that second instead (within ΔUT1's ±0.9 s; give ΔUT1 for sub-second UT1).
[[nodiscard]] Result<double> julianDay(const CivilTime& t);

/// Parses "YYYY-MM-DDThh:mm[:ss[.fff]](Z|±hh[:mm])" (a space may replace 'T'; basic ±hhmm offsets accepted)
/// and returns the UTC civil time. A missing offset is an error: the local zone is not guessable in pure code.
[[nodiscard]] Result<CivilTime> parseIso8601(std::string_view text);

/// Formats a UTC civil time as ISO 8601 with a 'Z' suffix and millisecond precision.
[[nodiscard]] std::string formatIso8601(const CivilTime& t);

/// ΔT = TT − UT1 in seconds, estimated from the Espenak & Meeus (NASA, 2006) polynomials for decimal year
/// y = year + (month − 0.5)/12. Covers SPA's whole range, years −2000..6000: the polynomials are fitted for
/// −1999..3000 (before −500 and after 2150 their long-term parabola −20 + 32u², u = (y − 1820)/100); beyond 3000
/// the same parabola, an extrapolation. Good to about a second in 1900–2025; the uncertainty grows to minutes by
/// 1000 and 2500 and to hours at −2000 (Espenak & Meeus §2.6; ΔT ≈ 47000 s there, ≈ 56000 s at 6000, all within
/// SPA's kMaxDeltaT_s). Observed values (IERS Bulletin A) are better when known: SPA's accuracy assumes the true ΔT.
[[nodiscard]] double estimateDeltaT_s(int year, int month);

}  // namespace facelight::geo
