#pragma once
// Checked arithmetic for numbers that come from outside: stamps and sizes read from a recording or a device, sizes
// and durations given as options or in a request. Signed overflow is undefined behaviour, and a double converted to
// an integer it does not fit is too; a crafted file must get neither. Each helper either saturates (clamps to the
// type's range, for stamps and waits, where "as far as it goes" is the right answer) or says it does not fit
// (std::nullopt, for sizes, where the caller refuses with an error). Tested in tests/core/checked_test.cpp.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "facelight/core/conventions.hpp"

namespace facelight::checked {

inline constexpr std::int64_t kMinI64 = std::numeric_limits<std::int64_t>::min();
inline constexpr std::int64_t kMaxI64 = std::numeric_limits<std::int64_t>::max();

/// a + b, clamped to [INT64_MIN, INT64_MAX].
[[nodiscard]] constexpr std::int64_t addSat(std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (!__builtin_add_overflow(a, b, &r)) return r;
  return b > 0 ? kMaxI64 : kMinI64;
}

/// a − b, clamped to [INT64_MIN, INT64_MAX].
[[nodiscard]] constexpr std::int64_t subSat(std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (!__builtin_sub_overflow(a, b, &r)) return r;
  return b < 0 ? kMaxI64 : kMinI64;
}

/// a × b, clamped to [INT64_MIN, INT64_MAX].
[[nodiscard]] constexpr std::int64_t mulSat(std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (!__builtin_mul_overflow(a, b, &r)) return r;
  return (a < 0) == (b < 0) ? kMaxI64 : kMinI64;
}

/// a + b and a × b of sizes, or nothing if the result does not fit in 64 bits.
[[nodiscard]] constexpr std::optional<std::uint64_t> add(std::uint64_t a, std::uint64_t b) {
  std::uint64_t r = 0;
  if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
  return r;
}
[[nodiscard]] constexpr std::optional<std::uint64_t> mul(std::uint64_t a, std::uint64_t b) {
  std::uint64_t r = 0;
  if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
  return r;
}

/// The stamps' difference a − b and a stamp moved by d, saturating.
[[nodiscard]] constexpr Duration diffSat(Timestamp a, Timestamp b) {
  return Duration{subSat(a.sinceEpoch.count(), b.sinceEpoch.count())};
}
[[nodiscard]] constexpr Timestamp plusSat(Timestamp t, Duration d) {
  return Timestamp{Duration{addSat(t.sinceEpoch.count(), d.count())}};
}
[[nodiscard]] constexpr Duration plusSat(Duration a, Duration b) { return Duration{addSat(a.count(), b.count())}; }
[[nodiscard]] constexpr Duration timesSat(Duration d, std::int64_t k) { return Duration{mulSat(d.count(), k)}; }

/// A double converted to int64, clamped to its range (NaN: nothing). static_cast of a double outside the range is
/// undefined behaviour; 2^63 itself is the first double that does not fit, so the comparison is against it.
[[nodiscard]] inline std::optional<std::int64_t> toI64Sat(double v) {
  if (std::isnan(v)) return std::nullopt;
  constexpr double kTwo63 = 9223372036854775808.0;
  if (v >= kTwo63) return kMaxI64;
  if (v < -kTwo63) return kMinI64;
  return static_cast<std::int64_t>(v);
}

/// A double converted to uint64, or nothing if it is NaN, negative or does not fit.
[[nodiscard]] inline std::optional<std::uint64_t> toU64(double v) {
  constexpr double kTwo64 = 18446744073709551616.0;
  if (!(v >= 0) || v >= kTwo64) return std::nullopt;
  return static_cast<std::uint64_t>(v);
}

/// `ns` nanoseconds (a double: seconds × 1e9, a difference over a speed) as a Duration, saturating; NaN is 0.
[[nodiscard]] inline Duration durationSat(double ns) { return Duration{toI64Sat(ns).value_or(0)}; }

/// `s` seconds as a Duration, saturating (1e300 s is "forever", not undefined behaviour); NaN is nothing.
[[nodiscard]] inline std::optional<Duration> secondsSat(double s) {
  if (std::isnan(s)) return std::nullopt;
  return durationSat(s * 1e9);
}

}  // namespace facelight::checked
