// UTC from POSIX time and back (Hinnant's civil algorithms) against Python's datetime for fixed instants, across
// leap days, century years, before 1970, and the monotonic↔UTC anchor.
#include "facelight/daemon/wall_clock.hpp"

#include <gtest/gtest.h>

using namespace facelight;
using namespace facelight::daemon;

namespace {
struct Case {
  const char* iso;
  double unix;
};
// python3: datetime.fromisoformat(s).replace(tzinfo=timezone.utc).timestamp()
constexpr Case kCases[] = {{"1970-01-01T00:00:00Z", 0.0},         {"2026-12-14T16:45:20Z", 1797266720.0},
                           {"2000-02-29T12:00:00Z", 951825600.0}, {"1900-03-01T00:00:00Z", -2203891200.0},
                           {"1969-12-31T23:59:59Z", -1.0},        {"2100-12-31T23:59:59.500Z", 4133980799.5}};
}  // namespace

TEST(WallClock, CivilFromUnixMatchesTheReference) {
  for (const Case& c : kCases) {
    const geo::CivilTime t = civilFromUnix(c.unix);
    EXPECT_EQ(geo::formatIso8601(t).substr(0, 19), std::string(c.iso).substr(0, 19)) << c.iso;
    auto expected = geo::parseIso8601(c.iso);
    ASSERT_TRUE(expected.ok());
    EXPECT_NEAR(t.second, expected->second, 1e-6) << c.iso;
    auto back = unixFromCivil(*expected);
    ASSERT_TRUE(back.ok()) << c.iso;
    EXPECT_DOUBLE_EQ(*back, c.unix) << c.iso;
  }
}

TEST(WallClock, RoundTripsEveryDayForFourHundredYears) {
  for (double day = -80000; day < 80000; day += 1) {  // 1751 … 2189, through the Gregorian 400-year cycle
    const double u = day * 86400.0 + 43210.25;
    auto back = unixFromCivil(civilFromUnix(u));
    ASSERT_TRUE(back.ok());
    ASSERT_DOUBLE_EQ(*back, u) << day;
  }
}

TEST(WallClock, AnInvalidCivilTimeIsRefused) {
  geo::CivilTime t;
  t.month = 13;
  EXPECT_FALSE(unixFromCivil(t).ok());
}

TEST(WallClock, ALeapSecondIsHeldAtTheNextMidnightAndTimeNeverRunsBack) {
  // 2016-12-31T23:59:60.5 (a real leap second) lies between 23:59:59.9 and the next day's 00:00:00.2.
  const auto at = [](int y, int mo, int d, int h, int mi, double s) {
    geo::CivilTime t;
    t.year = y;
    t.month = mo;
    t.day = d;
    t.hour = h;
    t.minute = mi;
    t.second = s;
    auto u = unixFromCivil(t);
    EXPECT_TRUE(u.ok()) << u.error().message;
    return u.ok() ? *u : 0.0;
  };
  const double before = at(2016, 12, 31, 23, 59, 59.9), leap = at(2016, 12, 31, 23, 59, 60.5),
               after = at(2017, 1, 1, 0, 0, 0.2);
  EXPECT_LE(before, leap);
  EXPECT_LE(leap, after);
  EXPECT_EQ(leap, at(2017, 1, 1, 0, 0, 0.0));  // held at midnight: POSIX time has no 61st second
}

TEST(WallClock, TheAnchorMapsMonotonicStampsToUtc) {
  const WallClock c(Timestamp{std::chrono::seconds(1000)}, 1797266720.0);
  EXPECT_EQ(geo::formatIso8601(c.utcAt(Timestamp{std::chrono::seconds(1000)})), "2026-12-14T16:45:20.000Z");
  EXPECT_EQ(geo::formatIso8601(c.utcAt(Timestamp{std::chrono::milliseconds(1'000'250)})), "2026-12-14T16:45:20.250Z");
  EXPECT_EQ(geo::formatIso8601(c.utcAt(Timestamp{std::chrono::seconds(940)})), "2026-12-14T16:44:20.000Z");
}
