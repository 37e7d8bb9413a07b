// The checked arithmetic for numbers from outside (facelight/core/checked.hpp): every helper at and past the edges
// of its type, where the plain operator would be undefined behaviour (the sanitizer job runs this too).
#include "facelight/core/checked.hpp"

#include <gtest/gtest.h>

namespace facelight {
namespace {

using namespace facelight::checked;

TEST(Checked, SignedArithmeticSaturatesAtTheEdges) {
  EXPECT_EQ(addSat(1, 2), 3);
  EXPECT_EQ(addSat(kMaxI64, 1), kMaxI64);
  EXPECT_EQ(addSat(kMinI64, -1), kMinI64);
  EXPECT_EQ(addSat(kMinI64, kMaxI64), -1);
  EXPECT_EQ(subSat(5, 7), -2);
  EXPECT_EQ(subSat(0, kMinI64), kMaxI64);  // the overflow of break 1: 0 − INT64_MIN
  EXPECT_EQ(subSat(kMaxI64, kMinI64), kMaxI64);
  EXPECT_EQ(subSat(kMinI64, 1), kMinI64);
  EXPECT_EQ(subSat(kMinI64, kMinI64), 0);
  EXPECT_EQ(mulSat(-3, 4), -12);
  EXPECT_EQ(mulSat(kMaxI64, 2), kMaxI64);
  EXPECT_EQ(mulSat(kMinI64, -1), kMaxI64);
  EXPECT_EQ(mulSat(kMinI64, 2), kMinI64);
  EXPECT_EQ(mulSat(-kMaxI64, 3), kMinI64);
  static_assert(subSat(0, kMinI64) == kMaxI64, "usable in constant expressions");
}

TEST(Checked, SizesThatDoNotFitAreNothing) {
  EXPECT_EQ(add(1, 2), 3u);
  EXPECT_FALSE(add(~std::uint64_t{0}, 1));
  EXPECT_EQ(mul(std::uint64_t{1} << 31, 4), std::uint64_t{1} << 33);
  EXPECT_FALSE(mul(std::uint64_t{1} << 32, std::uint64_t{1} << 32));
  EXPECT_EQ(mul(0, ~std::uint64_t{0}), 0u);
}

TEST(Checked, StampsAndDurationsSaturate) {
  const Timestamp lowest{Duration{kMinI64}}, late{Duration{1'000'000'000}};
  EXPECT_EQ(diffSat(late, lowest), Duration{kMaxI64});
  EXPECT_EQ(diffSat(lowest, late), Duration{kMinI64});
  EXPECT_EQ(diffSat(late, Timestamp{}), Duration{1'000'000'000});
  EXPECT_EQ(plusSat(Timestamp{Duration{kMaxI64 - 1}}, Duration{10}).sinceEpoch, Duration{kMaxI64});
  EXPECT_EQ(plusSat(Duration{kMinI64}, Duration{-1}), Duration{kMinI64});
  EXPECT_EQ(timesSat(Duration{kMaxI64 / 2}, 3), Duration{kMaxI64});
  EXPECT_EQ(timesSat(Duration{7}, 3), Duration{21});
}

TEST(Checked, DoublesConvertWithoutUndefinedBehaviour) {
  EXPECT_EQ(toI64Sat(1.9), 1);
  EXPECT_EQ(toI64Sat(-1.9), -1);
  EXPECT_EQ(toI64Sat(1e300), kMaxI64);
  EXPECT_EQ(toI64Sat(9223372036854775808.0), kMaxI64);   // 2^63: the first double past INT64_MAX
  EXPECT_EQ(toI64Sat(-9223372036854775808.0), kMinI64);  // -2^63 is INT64_MIN exactly
  EXPECT_EQ(toI64Sat(-1e300), kMinI64);
  EXPECT_EQ(toI64Sat(HUGE_VAL), kMaxI64);
  EXPECT_FALSE(toI64Sat(std::nan("")));
  EXPECT_EQ(toU64(3.5), 3u);
  EXPECT_FALSE(toU64(-1));
  EXPECT_FALSE(toU64(1e20));  // above 2^64
  EXPECT_FALSE(toU64(std::nan("")));
  EXPECT_EQ(durationSat(1e300), Duration{kMaxI64});
  EXPECT_EQ(durationSat(std::nan("")), Duration{0});
  EXPECT_EQ(secondsSat(1.5), Duration{1'500'000'000});
  EXPECT_EQ(secondsSat(1e300), Duration{kMaxI64});  // `--replay-speed 1e-300`'s wait: forever, not UB
  EXPECT_FALSE(secondsSat(std::nan("")));
}

}  // namespace
}  // namespace facelight
