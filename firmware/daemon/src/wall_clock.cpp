#include "facelight/daemon/wall_clock.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>

#include "facelight/drivers/frame_source.hpp"  // monotonicNow

namespace facelight::daemon {

geo::CivilTime civilFromUnix(double unixSeconds) {
  const double daysF = std::floor(unixSeconds / 86400.0);
  double sod = unixSeconds - daysF * 86400.0;  // [0, 86400)
  if (sod >= 86400.0) sod = std::nextafter(86400.0, 0.0);
  // civil_from_days (H. Hinnant): era of 400 years, day of era, year of era, day of year, month from March.
  const std::int64_t z = static_cast<std::int64_t>(daysF) + 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const std::int64_t doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  geo::CivilTime t;
  t.day = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  t.month = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  t.year = static_cast<int>(yoe + era * 400 + (t.month <= 2 ? 1 : 0));
  t.hour = static_cast<int>(sod / 3600.0);
  t.minute = static_cast<int>((sod - t.hour * 3600.0) / 60.0);
  t.second = sod - t.hour * 3600.0 - t.minute * 60.0;
  return t;
}

Result<double> unixFromCivil(const geo::CivilTime& t) {
  if (Status s = geo::validateCivilTime(t); !s) return s.error();
  // days_from_civil (H. Hinnant), the inverse of the above.
  const std::int64_t y = t.year - (t.month <= 2 ? 1 : 0);
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t mp = t.month > 2 ? t.month - 3 : t.month + 9;
  const std::int64_t doy = (153 * mp + 2) / 5 + t.day - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const std::int64_t days = era * 146097 + doe - 719468;
  // A leap second (23:59:60.x) is held at the next midnight, as geo::julianDay holds it (POSIX time has no such
  // second; counting on would run the clock past midnight and back): time never runs backwards, off by < 1 s.
  return static_cast<double>(days) * 86400.0 + t.hour * 3600.0 + t.minute * 60.0 + std::min(t.second, 60.0);
}

WallClock WallClock::system() {
  const Timestamp mono = drivers::monotonicNow();
  timespec real{};
  ::clock_gettime(CLOCK_REALTIME, &real);
  return WallClock(mono, static_cast<double>(real.tv_sec) + real.tv_nsec * 1e-9);
}

geo::CivilTime WallClock::utcAt(Timestamp t) const {
  return civilFromUnix(unix_ + std::chrono::duration<double>(t - anchor_).count());
}

}  // namespace facelight::daemon
