#pragma once
// The sun needs UTC; frames carry CLOCK_MONOTONIC. A WallClock maps one to the other with a single anchor pair
// (monotonic t₀ ↔ UTC u₀): live, the anchor is read once at start (CLOCK_MONOTONIC and CLOCK_REALTIME back to
// back); in a replay, the recording's start is given on the command line. A later NTP step of the realtime clock
// does not move frames already stamped — the sun moves 0.004°/s, so minutes of drift are harmless.
//
// Pure; copyable value.
#include "facelight/core/conventions.hpp"
#include "facelight/core/result.hpp"
#include "facelight/geo/time.hpp"

namespace facelight::daemon {

/// Civil UTC of a POSIX time (seconds since 1970-01-01T00:00Z, no leap seconds), proleptic Gregorian, by
/// Hinnant's days→civil algorithm ("chrono-Compatible Low-Level Date Algorithms", civil_from_days).
[[nodiscard]] geo::CivilTime civilFromUnix(double unixSeconds);
/// The inverse for a valid civil time (a leap second 23:59:60.x maps onto the next day's first second).
[[nodiscard]] Result<double> unixFromCivil(const geo::CivilTime& t);

class WallClock {
 public:
  WallClock(Timestamp anchor, double anchorUnix_s) : anchor_(anchor), unix_(anchorUnix_s) {}
  /// Anchored now: CLOCK_MONOTONIC and CLOCK_REALTIME read back to back.
  [[nodiscard]] static WallClock system();
  [[nodiscard]] geo::CivilTime utcAt(Timestamp t) const;

 private:
  Timestamp anchor_;
  double unix_;
};

}  // namespace facelight::daemon
