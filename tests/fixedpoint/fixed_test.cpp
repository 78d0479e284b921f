#include "fixedpoint/fixed.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <type_traits>

#include <gtest/gtest.h>

namespace sf::fx {
namespace {

// ---- compile-time facts: storage derivation, constexpr conversions and arithmetic ----
static_assert(std::is_same_v<Q1_7::Storage, std::int8_t>);
static_assert(std::is_same_v<Q1_15::Storage, std::int16_t>);
static_assert(std::is_same_v<Q3_12::Storage, std::int16_t>);
static_assert(std::is_same_v<Q8_8::Storage, std::int16_t>);
static_assert(std::is_same_v<Q16_16::Storage, std::int32_t>);
static_assert(std::is_same_v<Q1_31::Storage, std::int32_t>);
static_assert(std::is_same_v<Q32_32::Storage, std::int64_t>);
static_assert(std::is_same_v<Fixed<16, 0>::Storage, std::int32_t>);
static_assert(Q1_15::kMaxRaw == 32767 && Q1_15::kMinRaw == -32768);
static_assert(Q3_12::kMaxRaw == 16383 && Q3_12::kMinRaw == -16384, "Q3_12 never uses its spare bit");
static_assert(Q1_15(0.5).raw() == 16384);
static_assert(Q1_15(-1.0) == Q1_15::min());
static_assert(Q1_15(1.0) == Q1_15::max(), "1.0 is just out of Q1_15 range and saturates");
static_assert(Q1_15(0.5f).raw() == 16384);
static_assert(static_cast<double>(Q8_8(1.25)) == 1.25);
static_assert(Q16_16(1.5) * Q16_16(-2.0) == Q16_16(-3.0));
static_assert(Q1_15::max() + Q1_15::lsb() == Q1_15::max());
static_assert(-Q1_15::min() == Q1_15::max());
static_assert(Q8_8(3) == Q8_8(3.0));
static_assert(fixed_cast<Q8_8>(Q16_16(2.5)) == Q8_8(2.5));
static_assert(mul<Q16_16>(Q1_15(0.5), Q8_8(6.0)) == Q16_16(3.0));
static_assert(Q16_16::from_raw(std::int64_t{1} << 40) == Q16_16::max());
static_assert(FixedPoint<Q16_16> && !FixedPoint<int>);

template <class T>
double lsb() {
  return std::ldexp(1.0, -T::kFracBits);
}
template <class T>
double clamp_to_range(double v) {
  return std::clamp(v, T::min().to_double(), T::max().to_double());
}
template <class T>
T random_fixed(std::mt19937_64& rng) {
  std::uniform_int_distribution<std::int64_t> dist(T::kMinRaw, T::kMaxRaw);
  return T::from_raw(dist(rng));
}
// A raw value with at most 26 significant bits (at any position), so products of two are exact
// in double even for 64-bit formats.
template <class T>
T sparse_fixed(std::mt19937_64& rng) {
  constexpr int kMaxShift = T::kBits - 1 - 26 > 0 ? T::kBits - 1 - 26 : 0;
  constexpr int kMagBits = T::kBits - 1 < 25 ? T::kBits - 1 : 25;
  std::uniform_int_distribution<std::int64_t> k_dist(-(std::int64_t{1} << kMagBits), (std::int64_t{1} << kMagBits) - 1);
  std::uniform_int_distribution<int> shift_dist(0, kMaxShift);
  return T::from_raw(k_dist(rng) * (std::int64_t{1} << shift_dist(rng)));
}

template <class T>
class FixedFormat : public ::testing::Test {};
using Formats = ::testing::Types<Q1_7, Q1_15, Q3_12, Q8_8, Q16_16, Q1_31, Q32_32>;
TYPED_TEST_SUITE(FixedFormat, Formats);

TYPED_TEST(FixedFormat, ConversionRoundsHalfLsbTiesAwayFromZero) {
  using T = TypeParam;
  for (int k = -6; k <= 5; ++k) {
    const double v = (k + 0.5) * lsb<T>();
    const auto expected = static_cast<std::int64_t>(std::round(k + 0.5));  // std::round: ties away
    EXPECT_EQ(T(v).raw(), expected) << "value " << k << ".5 LSB";
    EXPECT_EQ(T(static_cast<float>(v)).raw(), expected) << "float value " << k << ".5 LSB";
  }
  // The contract spelt out: not round-half-even, not round-half-up.
  EXPECT_EQ(T(0.5 * lsb<T>()).raw(), 1);
  EXPECT_EQ(T(-0.5 * lsb<T>()).raw(), -1);
  EXPECT_EQ(T(2.5 * lsb<T>()).raw(), 3);
  EXPECT_EQ(T(-2.5 * lsb<T>()).raw(), -3);
  EXPECT_EQ(T(0.4999 * lsb<T>()).raw(), 0);
  EXPECT_EQ(T(-0.4999 * lsb<T>()).raw(), 0);
}

TYPED_TEST(FixedFormat, ConversionRoundsToNearestOverRandomSweep) {
  using T = TypeParam;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> dist(T::min().to_double(), T::max().to_double());
  for (int i = 0; i < 2000; ++i) {
    const double v = dist(rng);
    const T f(v);
    ASSERT_LE(std::abs(f.to_double() - v), 0.5 * lsb<T>() * (1.0 + 1e-9)) << v;
    if constexpr (T::kBits <= 53) {
      ASSERT_EQ(static_cast<double>(f.raw()), std::round(std::ldexp(v, T::kFracBits))) << v;
    }
  }
}

TYPED_TEST(FixedFormat, ConversionSaturatesOutOfRangeAndInfinities) {
  using T = TypeParam;
  const double max = T::max().to_double();
  const double min = T::min().to_double();
  EXPECT_EQ(T(max + lsb<T>()), T::max());
  EXPECT_EQ(T(max + 0.5 * lsb<T>()), T::max());
  EXPECT_EQ(T(min - lsb<T>()), T::min());
  EXPECT_EQ(T(min - 0.5 * lsb<T>()), T::min());
  EXPECT_EQ(T(1e300), T::max());
  EXPECT_EQ(T(-1e300), T::min());
  EXPECT_EQ(T(std::numeric_limits<double>::infinity()), T::max());
  EXPECT_EQ(T(-std::numeric_limits<double>::infinity()), T::min());
  EXPECT_EQ(T(std::numeric_limits<float>::infinity()), T::max());
  EXPECT_EQ(T(std::numeric_limits<double>::max()), T::max());
  EXPECT_EQ(T(min), T::min());
}

TYPED_TEST(FixedFormat, NanConvertsToZero) {
  using T = TypeParam;
  EXPECT_EQ(T(std::numeric_limits<double>::quiet_NaN()).raw(), 0);
  EXPECT_EQ(T(-std::numeric_limits<double>::quiet_NaN()).raw(), 0);
  EXPECT_EQ(T(std::numeric_limits<float>::quiet_NaN()).raw(), 0);
}

TYPED_TEST(FixedFormat, RepresentableValuesRoundTripThroughDoubleAndFloat) {
  using T = TypeParam;
  std::mt19937_64 rng(11);
  for (int i = 0; i < 4000; ++i) {
    const T f = i < 2 ? (i == 0 ? T::min() : T::max()) : (T::kBits <= 53 ? random_fixed<T>(rng) : sparse_fixed<T>(rng));
    if (T::kBits > 53 && i < 2) continue;  // +-2^63 LSB ends are not exact in double
    ASSERT_EQ(T(f.to_double()), f) << "raw " << static_cast<std::int64_t>(f.raw());
    if constexpr (T::kBits <= 24) {
      ASSERT_EQ(T(f.to_float()), f) << "raw " << static_cast<std::int64_t>(f.raw());
    }
  }
}

TYPED_TEST(FixedFormat, FromIntegerIsExactInRangeAndSaturatesOutside) {
  using T = TypeParam;
  constexpr std::int64_t kTop = (std::int64_t{1} << (T::kIntBits)) - 1;  // largest whole value
  EXPECT_EQ(T(std::int64_t{0}).raw(), 0);
  EXPECT_EQ(T(kTop).to_double(), static_cast<double>(kTop));
  EXPECT_EQ(T(-kTop - 1), T::min());
  EXPECT_EQ(T(kTop + 1), T::max());
  EXPECT_EQ(T(-kTop - 2), T::min());
  EXPECT_EQ(T(std::numeric_limits<std::uint64_t>::max()), T::max());
  EXPECT_EQ(T(std::numeric_limits<std::int64_t>::min()), T::min());
}

TYPED_TEST(FixedFormat, FromRawSaturatesOutsideTheFormatRange) {
  using T = TypeParam;
  EXPECT_EQ(T::from_raw(static_cast<std::uint64_t>(T::kMaxRaw) + 1), T::max());
  if constexpr (T::kBits < 64) {
    EXPECT_EQ(T::from_raw(std::int64_t{T::kMinRaw} - 1), T::min());
  }
  EXPECT_EQ(T::from_raw(std::numeric_limits<std::uint64_t>::max()), T::max());
  EXPECT_EQ(T(kFromRaw, -5).raw(), -5);
  EXPECT_EQ(T::from_raw(7).raw(), 7);
}

TYPED_TEST(FixedFormat, AddAndSubMatchExactResultThenSaturate) {
  using T = TypeParam;
  std::mt19937_64 rng(13);
  // Wider formats: both operands are k * 2^s with |k| < 2^51 and a shared s, so the sum still has
  // <= 52 significant bits and can still reach the limits.
  constexpr int kMaxShift = T::kBits > 52 ? T::kBits - 52 : 0;
  std::uniform_int_distribution<std::int64_t> k_dist(-(std::int64_t{1} << 50), (std::int64_t{1} << 50));
  std::uniform_int_distribution<int> shift_dist(0, kMaxShift);
  for (int i = 0; i < 4000; ++i) {
    T a = random_fixed<T>(rng);
    T b = random_fixed<T>(rng);
    if constexpr (T::kBits > 52) {
      const std::int64_t scale = std::int64_t{1} << shift_dist(rng);
      a = T::from_raw(k_dist(rng) * scale);
      b = T::from_raw(k_dist(rng) * scale);
    }
    // With <= 52 significant bits the double sum is exact, so conversion gives the saturated answer.
    ASSERT_EQ(a + b, T(a.to_double() + b.to_double())) << a.to_double() << " + " << b.to_double();
    ASSERT_EQ(a - b, T(a.to_double() - b.to_double())) << a.to_double() << " - " << b.to_double();
  }
  EXPECT_EQ(T::max() + T::lsb(), T::max());
  EXPECT_EQ(T::max() + T::max(), T::max());
  EXPECT_EQ(T::min() - T::lsb(), T::min());
  EXPECT_EQ(T::min() + T::min(), T::min());
  EXPECT_EQ(T::max() - T::min(), T::max());
  EXPECT_EQ(T::min() - T::max(), T::min());
  EXPECT_EQ(T::max() + T::min(), T::from_raw(-1));
  EXPECT_EQ(-T::min(), T::max());
  EXPECT_EQ(-T::max(), T::from_raw(T::kMinRaw + 1));
  T acc = T::max();
  acc += T::lsb();
  EXPECT_EQ(acc, T::max());
  acc = T::min();
  acc -= T::lsb();
  EXPECT_EQ(acc, T::min());
}

TYPED_TEST(FixedFormat, MulIsWithinHalfLsbOfDoubleProduct) {
  using T = TypeParam;
  std::mt19937_64 rng(17);
  for (int i = 0; i < 4000; ++i) {
    const T a = random_fixed<T>(rng);
    const T b = random_fixed<T>(rng);
    const double exact = a.to_double() * b.to_double();
    // The double reference itself is off by up to 2^-53 relative once products pass 53 bits.
    const double tol = 0.5 * lsb<T>() + std::abs(exact) * 0x1p-52;
    ASSERT_LE(std::abs((a * b).to_double() - clamp_to_range<T>(exact)), tol) << a.to_double() << " * " << b.to_double();
  }
}

TYPED_TEST(FixedFormat, MulOfSparseOperandsEqualsRoundedDoubleProductExactly) {
  using T = TypeParam;
  std::mt19937_64 rng(19);
  for (int i = 0; i < 4000; ++i) {
    const T a = sparse_fixed<T>(rng);
    const T b = sparse_fixed<T>(rng);
    // <= 26 significant bits each: the double product is exact, so its conversion is the truth.
    ASSERT_EQ(a * b, T(a.to_double() * b.to_double())) << a.to_double() << " * " << b.to_double();
  }
}

TYPED_TEST(FixedFormat, MulSaturatesAtBothLimits) {
  using T = TypeParam;
  const double max = T::max().to_double();
  const double min = T::min().to_double();
  EXPECT_EQ(T::max() * T::max(), T(max * max));
  EXPECT_EQ(T::min() * T::min(), T::max()) << "min*min is 2^(2*IntBits) >= max";
  EXPECT_EQ(T::min() * T::max(), T(min * max));
  if constexpr (T::kIntBits >= 1) {
    EXPECT_EQ(T::min() * T(-1.0), T::max());
    EXPECT_EQ(T::max() * T(-1.0), T::from_raw(T::kMinRaw + 1));
    EXPECT_EQ(T::max() * T::max(), T::max());
    EXPECT_EQ(T::min() * T::max(), T::min());
  } else {
    EXPECT_EQ(T(-1.0), T::min()) << "-1 is min in a pure-fraction format";
  }
  T acc = T::min();
  acc *= T::min();
  EXPECT_EQ(acc, T::max());
}

TYPED_TEST(FixedFormat, MulRoundsHalfLsbTiesAwayFromZero) {
  using T = TypeParam;
  const T half = T(0.5);  // raw 2^(FracBits-1): a * half is exactly raw(a) / 2 LSB
  for (int k = -9; k <= 9; ++k) {
    const T a = T::from_raw(k);
    EXPECT_EQ((a * half).raw(), static_cast<std::int64_t>(std::round(k / 2.0))) << k << " * 0.5 LSB";
  }
  EXPECT_EQ((T::from_raw(1) * half).raw(), 1);
  EXPECT_EQ((T::from_raw(-1) * half).raw(), -1);
  EXPECT_EQ((T::from_raw(5) * half).raw(), 3);
  EXPECT_EQ((T::from_raw(-5) * half).raw(), -3);
}

TYPED_TEST(FixedFormat, MulIsSignSymmetric) {
  using T = TypeParam;
  std::mt19937_64 rng(23);
  for (int i = 0; i < 2000; ++i) {
    const T a = random_fixed<T>(rng);
    const T b = random_fixed<T>(rng);
    const double exact = a.to_double() * b.to_double();
    // Away from the limits; there the range is asymmetric (-min saturates to max).
    if (a == T::min() || b == T::min() || std::abs(exact) >= T::max().to_double() - lsb<T>()) continue;
    ASSERT_EQ((-a) * b, -(a * b));
    ASSERT_EQ(a * (-b), -(a * b));
  }
}

TYPED_TEST(FixedFormat, ComparisonsOrderLikeDoubles) {
  using T = TypeParam;
  std::mt19937_64 rng(29);
  for (int i = 0; i < 2000; ++i) {
    const T a = random_fixed<T>(rng);
    const T b = i % 7 == 0 ? a : random_fixed<T>(rng);
    // Doubles keep every value distinct up to 53 bits; past that compare the raw integers.
    const bool less = T::kBits <= 53 ? a.to_double() < b.to_double() : a.raw() < b.raw();
    const bool equal = T::kBits <= 53 ? a.to_double() == b.to_double() : a.raw() == b.raw();
    ASSERT_EQ(a < b, less);
    ASSERT_EQ(a == b, equal);
    ASSERT_EQ(a >= b, !less);
    ASSERT_EQ(a != b, !equal);
  }
}

TEST(FixedCast, DroppingFractionBitsRoundsAndSaturatesLikeDoubleConversion) {
  std::mt19937_64 rng(31);
  for (int i = 0; i < 4000; ++i) {
    const Q16_16 x = random_fixed<Q16_16>(rng);
    ASSERT_EQ(fixed_cast<Q8_8>(x), Q8_8(x.to_double())) << x.to_double();
    ASSERT_EQ(fixed_cast<Q1_15>(x), Q1_15(x.to_double())) << x.to_double();
    using Whole = Fixed<20, 0>;
    ASSERT_EQ(fixed_cast<Whole>(x), Whole(x.to_double())) << x.to_double();
    const Q32_32 w = sparse_fixed<Q32_32>(rng);
    ASSERT_EQ(fixed_cast<Q16_16>(w), Q16_16(w.to_double())) << w.to_double();
  }
  EXPECT_EQ(fixed_cast<Q8_8>(Q16_16::from_raw(128)).raw(), 1) << "half an LSB of Q8_8 rounds away";
  EXPECT_EQ(fixed_cast<Q8_8>(Q16_16::from_raw(-128)).raw(), -1);
  EXPECT_EQ(fixed_cast<Q1_15>(Q16_16::max()), Q1_15::max());
  EXPECT_EQ(fixed_cast<Q1_15>(Q16_16::min()), Q1_15::min());
}

TEST(FixedCast, GainingFractionBitsIsExact) {
  std::mt19937_64 rng(37);
  for (int i = 0; i < 2000; ++i) {
    const Q1_15 x = random_fixed<Q1_15>(rng);
    ASSERT_EQ(fixed_cast<Q16_16>(x).to_double(), x.to_double());
    ASSERT_EQ(fixed_cast<Q32_32>(x).to_double(), x.to_double());
    ASSERT_EQ(fixed_cast<Q1_31>(x).to_double(), x.to_double());
  }
  EXPECT_EQ(fixed_cast<Q1_15>(Q16_16(3.0)), Q1_15::max());
}

TEST(FixedMixedMul, MatchesRoundedDoubleProduct) {
  std::mt19937_64 rng(41);
  for (int i = 0; i < 4000; ++i) {
    const Q1_15 w = random_fixed<Q1_15>(rng);
    const Q8_8 x = random_fixed<Q8_8>(rng);
    const double exact = w.to_double() * x.to_double();  // 30 significant bits: exact
    ASSERT_EQ(mul<Q16_16>(w, x), Q16_16(exact));
    ASSERT_EQ(mul<Q8_8>(w, x), Q8_8(exact));
    ASSERT_EQ(mul<Q1_15>(w, x), Q1_15(exact));
  }
  EXPECT_EQ(mul<Q1_15>(Q1_15(0.75), Q1_15(0.5)), Q1_15(0.75) * Q1_15(0.5));
  EXPECT_EQ(mul<Q1_15>(Q8_8(100.0), Q8_8(100.0)), Q1_15::max());
  EXPECT_EQ(mul<Q1_15>(Q8_8(-100.0), Q8_8(100.0)), Q1_15::min());
}

TEST(FixedMixedMul, WeightTimesDepthGivesRoundedIntegerMillimetres) {
  using Depth = Fixed<16, 0>;
  using Product = Fixed<31, 0>;
  std::mt19937_64 rng(43);
  std::uniform_int_distribution<int> depth_dist(0, 65535);
  for (int i = 0; i < 4000; ++i) {
    const Q1_15 w = random_fixed<Q1_15>(rng);
    const int depth_mm = depth_dist(rng);
    const double exact = w.to_double() * depth_mm;
    ASSERT_EQ(static_cast<double>(mul<Product>(w, Depth(depth_mm)).raw()), std::round(exact));
  }
}

TEST(Fixed64, Q32_32MulSaturatesWithoutOverflowInTheIntermediate) {
  // These products need ~126 bits; a 64-bit intermediate would wrap (and be UB).
  EXPECT_EQ(Q32_32::max() * Q32_32::max(), Q32_32::max());
  EXPECT_EQ(Q32_32::min() * Q32_32::min(), Q32_32::max());
  EXPECT_EQ(Q32_32::min() * Q32_32(-1.0), Q32_32::max());
  EXPECT_EQ(Q32_32::min() * Q32_32::max(), Q32_32::min());
  EXPECT_EQ(Q32_32(65536.0) * Q32_32(32768.0), Q32_32::max());
  const Q32_32 a(65536.0);
  const Q32_32 b(16384.0 - 1.0 / 65536.0);
  EXPECT_EQ(a * b, Q32_32(65536.0 * (16384.0 - 1.0 / 65536.0))) << "just below 2^30: no saturation";
}

}  // namespace
}  // namespace sf::fx
