#include "fixedpoint/approx.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

namespace sf::fx {
namespace {

// The documented contract (approx.hpp): |result - clamp(exact)| <= 0.5 LSB + 2^-28 |exact|.
constexpr double kRelBound = 0x1p-28;

static_assert(reciprocal(Q16_16(4.0)) == Q16_16(0.25), "reciprocal is usable in constant expressions");
static_assert(rsqrt(Q16_16(4.0)) == Q16_16(0.5), "rsqrt is usable in constant expressions");
static_assert(reciprocal(Q16_16(0.0)) == Q16_16::max());

template <class T>
double lsb() {
  return std::ldexp(1.0, -T::kFracBits);
}

// Every raw value up to 2048, then steps of ~1% up to the format's max.
template <class X>
std::vector<X> positive_sweep() {
  std::vector<X> xs;
  const auto max_raw = static_cast<double>(X::kMaxRaw);
  for (double r = 1.0; r < max_raw; r = r < 2048.0 ? r + 1.0 : std::floor(r * 1.01)) {
    xs.push_back(X::from_raw(static_cast<std::int64_t>(r)));
  }
  xs.push_back(X::max());
  return xs;
}

template <class R>
::testing::AssertionResult within_contract(double got, double exact) {
  const double expected = std::clamp(exact, R::min().to_double(), R::max().to_double());
  // Last term: to_double() of a 64-bit format rounds (2^-53 relative).
  const double tol = 0.5 * lsb<R>() + kRelBound * std::abs(exact) + std::abs(expected) * 0x1p-52;
  if (std::abs(got - expected) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "got " << got << ", exact " << exact << ", error "
                                       << std::abs(got - expected) / lsb<R>() << " LSB, allowed "
                                       << tol / lsb<R>() << " LSB";
}

template <class R, class X>
void expect_reciprocal_contract_over_sweep() {
  for (const X x : positive_sweep<X>()) {
    const double v = x.to_double();
    ASSERT_TRUE(within_contract<R>(reciprocal<R>(x).to_double(), 1.0 / v)) << "1 / " << v;
    ASSERT_TRUE(within_contract<R>(reciprocal<R>(-x).to_double(), -1.0 / v)) << "1 / -" << v;
  }
  ASSERT_TRUE(within_contract<R>(reciprocal<R>(X::min()).to_double(), 1.0 / X::min().to_double()));
}

template <class R, class X>
void expect_rsqrt_contract_over_sweep() {
  for (const X x : positive_sweep<X>()) {
    const double v = x.to_double();
    ASSERT_TRUE(within_contract<R>(rsqrt<R>(x).to_double(), 1.0 / std::sqrt(v))) << "rsqrt " << v;
  }
}

TEST(Reciprocal, MeetsErrorContractOverSweepOfFormats) {
  expect_reciprocal_contract_over_sweep<Q16_16, Q16_16>();
  expect_reciprocal_contract_over_sweep<Q16_16, Q1_15>();
  expect_reciprocal_contract_over_sweep<Q8_8, Q8_8>();
  expect_reciprocal_contract_over_sweep<Q1_15, Q1_15>();
  expect_reciprocal_contract_over_sweep<Q1_31, Q16_16>();
  expect_reciprocal_contract_over_sweep<Q32_32, Q32_32>();
  expect_reciprocal_contract_over_sweep<Q1_31, Fixed<31, 0>>();  // 1 / (sum of weights)
}

TEST(Reciprocal, MantissaRelativeErrorIsBelow2PowMinus28) {
  // x in [1, 2) with a 62-bit fraction output: the final rounding is negligible, so this measures
  // the Newton-Raphson mantissa itself.
  using R = Fixed<1, 62>;
  double worst = 0.0;
  for (std::int32_t raw = 1 << 16; raw < (2 << 16); ++raw) {
    const Q16_16 x = Q16_16::from_raw(raw);
    const double exact = 1.0 / x.to_double();
    worst = std::max(worst, std::abs(reciprocal<R>(x).to_double() - exact) / exact);
  }
  EXPECT_LE(worst, kRelBound);
  RecordProperty("worst_relative_error_log2", std::to_string(std::log2(worst)));
}

TEST(Reciprocal, ZeroGivesMaxAndTinyInputsSaturateWithSign) {
  EXPECT_EQ(reciprocal(Q16_16(0.0)), Q16_16::max());
  EXPECT_EQ(reciprocal<Q1_15>(Q8_8(0.0)), Q1_15::max());
  EXPECT_EQ(reciprocal(Q16_16::lsb()), Q16_16::max());
  EXPECT_EQ(reciprocal(-Q16_16::lsb()), Q16_16::min());
  EXPECT_EQ(reciprocal(Q32_32::lsb()), Q32_32::max());
  EXPECT_EQ(reciprocal(Q32_32::min()), Q32_32(1.0 / Q32_32::min().to_double()));
  EXPECT_EQ(reciprocal(Q1_15(-1.0)), Q1_15(-1.0)) << "1/-1 = -1 is representable in Q1_15";
}

TEST(Reciprocal, NegativeInputMirrorsPositive) {
  for (const Q16_16 x : positive_sweep<Q16_16>()) {
    const Q16_16 r = reciprocal(x);
    if (r == Q16_16::max()) continue;  // the range is asymmetric at the limit
    ASSERT_EQ(reciprocal(-x), -r) << x.to_double();
  }
}

TEST(Rsqrt, MeetsErrorContractOverSweepOfFormats) {
  expect_rsqrt_contract_over_sweep<Q16_16, Q16_16>();
  expect_rsqrt_contract_over_sweep<Q8_8, Q8_8>();
  expect_rsqrt_contract_over_sweep<Q1_15, Q1_15>();
  expect_rsqrt_contract_over_sweep<Q1_31, Q16_16>();
  expect_rsqrt_contract_over_sweep<Q32_32, Q32_32>();
  expect_rsqrt_contract_over_sweep<Q1_31, Fixed<31, 0>>();  // 1 / |n| from a squared length
  expect_rsqrt_contract_over_sweep<Q16_16, Q1_7>();
}

TEST(Rsqrt, MantissaRelativeErrorIsBelow2PowMinus28) {
  // x in [1, 4) covers both mantissa halves (even and odd exponents).
  using R = Fixed<1, 62>;
  double worst = 0.0;
  for (std::int32_t raw = 1 << 16; raw < (4 << 16); ++raw) {
    const Q16_16 x = Q16_16::from_raw(raw);
    const double exact = 1.0 / std::sqrt(x.to_double());
    worst = std::max(worst, std::abs(rsqrt<R>(x).to_double() - exact) / exact);
  }
  EXPECT_LE(worst, kRelBound);
  RecordProperty("worst_relative_error_log2", std::to_string(std::log2(worst)));
}

TEST(Rsqrt, ZeroGivesMaxAndNegativeGivesZero) {
  EXPECT_EQ(rsqrt(Q16_16(0.0)), Q16_16::max());
  EXPECT_EQ(rsqrt<Q1_31>(Fixed<31, 0>(0)), Q1_31::max());
  EXPECT_EQ(rsqrt(Q16_16(-1.0)).raw(), 0);
  EXPECT_EQ(rsqrt(-Q16_16::lsb()).raw(), 0);
  EXPECT_EQ(rsqrt(Q16_16::min()).raw(), 0);
  EXPECT_EQ(rsqrt(Q32_32::min()).raw(), 0);
  EXPECT_EQ(rsqrt(Q16_16::lsb()), Q16_16(256.0)) << "1/sqrt(2^-16) = 2^8 exactly";
}

}  // namespace
}  // namespace sf::fx
