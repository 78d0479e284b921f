#include "fixedpoint/saturate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include <gtest/gtest.h>

namespace sf::fx {
namespace {

static_assert(std::is_same_v<IntFor<1>, std::int8_t>);
static_assert(std::is_same_v<IntFor<9>, std::int16_t>);
static_assert(std::is_same_v<IntFor<17>, std::int32_t>);
static_assert(std::is_same_v<IntFor<33>, std::int64_t>);
static_assert(std::is_same_v<IntFor<65>, Int128>);
static_assert(max_of_bits<std::int64_t>(64) == std::numeric_limits<std::int64_t>::max());
static_assert(min_of_bits<std::int64_t>(64) == std::numeric_limits<std::int64_t>::min());
static_assert(max_of_bits<std::int16_t>(15) == 16383 && min_of_bits<std::int16_t>(15) == -16384);
static_assert(add_sat<std::int8_t>(100, 100) == 127, "add_sat is usable in constant expressions");

template <class T>
void expect_add_sub_saturate_at_limits() {
  constexpr T kMax = std::numeric_limits<T>::max();
  constexpr T kMin = std::numeric_limits<T>::min();
  EXPECT_EQ(add_sat<T>(kMax, T{1}), kMax);
  EXPECT_EQ(add_sat<T>(kMax, kMax), kMax);
  EXPECT_EQ(add_sat<T>(kMin, T{-1}), kMin);
  EXPECT_EQ(add_sat<T>(kMin, kMin), kMin);
  EXPECT_EQ(add_sat<T>(kMax, kMin), T{-1});
  EXPECT_EQ(sub_sat<T>(kMin, T{1}), kMin);
  EXPECT_EQ(sub_sat<T>(T{0}, kMin), kMax);
  EXPECT_EQ(sub_sat<T>(kMax, T{-1}), kMax);
  EXPECT_EQ(sub_sat<T>(kMax, kMax), T{0});
}

TEST(Saturate, AddAndSubClampAtBothLimitsForEveryWidth) {
  expect_add_sub_saturate_at_limits<std::int8_t>();
  expect_add_sub_saturate_at_limits<std::int16_t>();
  expect_add_sub_saturate_at_limits<std::int32_t>();
  expect_add_sub_saturate_at_limits<std::int64_t>();
}

TEST(Saturate, Int8AddAndSubMatchClampedExactResultForAllPairs) {
  for (int a = -128; a <= 127; ++a) {
    for (int b = -128; b <= 127; ++b) {
      const auto a8 = static_cast<std::int8_t>(a);
      const auto b8 = static_cast<std::int8_t>(b);
      ASSERT_EQ(add_sat(a8, b8), std::clamp(a + b, -128, 127)) << a << " + " << b;
      ASSERT_EQ(sub_sat(a8, b8), std::clamp(a - b, -128, 127)) << a << " - " << b;
    }
  }
}

TEST(Saturate, CastFromInt128ClampsToTargetRange) {
  const Int128 big = Int128{1} << 100;
  EXPECT_EQ(saturate_cast<std::int64_t>(big), std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(saturate_cast<std::int64_t>(-big), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(saturate_cast<std::int16_t>(Int128{-1234}), std::int16_t{-1234});
  EXPECT_EQ(saturate_cast<std::int16_t>(std::uint64_t{70000}), std::int16_t{32767});
  EXPECT_EQ(saturate_cast<std::int32_t>(std::numeric_limits<std::uint64_t>::max()),
            std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(saturate_cast<std::int8_t>(-129), std::int8_t{-128});
}

TEST(Saturate, RoundShiftRightRoundsTiesAwayFromZeroLikeStdRound) {
  for (int shift = 0; shift <= 6; ++shift) {
    const double scale = std::ldexp(1.0, -shift);
    for (std::int32_t v = -1000; v <= 1000; ++v) {
      const auto expected = static_cast<std::int32_t>(std::round(static_cast<double>(v) * scale));
      ASSERT_EQ(round_shift_right(v, shift), expected) << v << " >> " << shift;
    }
  }
  // Ties stated directly: 3/2 -> 2, -3/2 -> -2, 5/2 -> 3 (not to even).
  EXPECT_EQ(round_shift_right(3, 1), 2);
  EXPECT_EQ(round_shift_right(-3, 1), -2);
  EXPECT_EQ(round_shift_right(5, 1), 3);
  EXPECT_EQ(round_shift_right(-5, 1), -3);
}

TEST(Saturate, RoundShiftRightWorksOnInt128) {
  const Int128 v = (Int128{3} << 80) + (Int128{1} << 69);  // 3 * 2^10 + 0.5 after >> 70
  EXPECT_TRUE(round_shift_right(v, 70) == Int128{3 * 1024 + 1});
  EXPECT_TRUE(round_shift_right(-v, 70) == -Int128{3 * 1024 + 1});
}

}  // namespace
}  // namespace sf::fx
