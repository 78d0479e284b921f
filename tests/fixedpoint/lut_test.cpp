#include "fixedpoint/lut.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>

#include <gtest/gtest.h>

namespace sf::fx {
namespace {

constexpr double kLsb = 1.0 / 32768.0;

// A compile-time table: sigma 10 mm, 1 mm steps, 64 entries.
constexpr RangeWeightLut<64> kConstLut(10.0, 1.0);
static_assert(kConstLut.valid());
static_assert(kConstLut.weight(0) == Q1_15::max(), "w(0) = 1 saturates to Q1_15 max");
static_assert(kConstLut.weight_raw(64) == 0, "past the table the weight is 0");
static_assert(kConstLut.weight_raw(-5) == kConstLut.weight_raw(5));
static_assert(kConstLut.max_diff() == 63);
static_assert(detail::exp_neg(0.0) == 1.0);
static_assert(RangeWeightLut<8>::check(0.0, 1.0).size() > 0);

double exact_weight(double d, double sigma) {
  return std::min(std::exp(-d * d / (2.0 * sigma * sigma)), Q1_15::max().to_double());
}

TEST(ExpNeg, MatchesStdExpToNearDoublePrecision) {
  for (double t = 0.0; t < 700.0; t += 0.37) {
    const double exact = std::exp(-t);
    ASSERT_LE(std::abs(detail::exp_neg(t) - exact), 1e-13 * exact) << "t = " << t;
  }
  EXPECT_EQ(detail::exp_neg(800.0), 0.0);
  EXPECT_EQ(detail::exp_neg(std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_EQ(detail::exp_neg(std::numeric_limits<double>::quiet_NaN()), 0.0);
}

TEST(RangeWeightLut, ConstexprTableMatchesStdExpWithinHalfLsb) {
  for (std::int32_t d = 0; d < 64; ++d) {
    EXPECT_LE(std::abs(kConstLut.weight(d).to_double() - exact_weight(d, 10.0)), 0.5 * kLsb + 1e-12) << d;
  }
}

TEST(RangeWeightLut, RuntimeTableMatchesStdExpWithinHalfLsbForSeveralSigmas) {
  for (const double sigma_mm : {3.0, 12.5, 30.0, 45.0}) {
    const RangeWeightLut<128> lut(sigma_mm, 1.0);
    ASSERT_TRUE(lut.valid());
    for (std::int32_t d = 0; d < 128; ++d) {
      ASSERT_LE(std::abs(lut.weight(d).to_double() - exact_weight(d, sigma_mm)), 0.5 * kLsb + 1e-12)
          << "sigma " << sigma_mm << " d " << d;
    }
  }
}

TEST(RangeWeightLut, WeightsNeverIncreaseWithDistance) {
  const RangeWeightLut<256> lut(30.0, 0.75);
  for (std::size_t i = 1; i < lut.size(); ++i) ASSERT_LE(lut.entry_raw(i), lut.entry_raw(i - 1)) << i;
  EXPECT_GT(lut.entry_raw(0), lut.entry_raw(lut.size() - 1));
}

TEST(RangeWeightLut, IsSymmetricInTheSignOfTheDifference) {
  const RangeWeightLut<128> lut(30.0, 1.0);
  for (std::int32_t d = 0; d < 200; ++d) ASSERT_EQ(lut.weight_raw(-d), lut.weight_raw(d)) << d;
}

TEST(RangeWeightLut, GivesZeroBeyondTheTable) {
  const RangeWeightLut<128> lut(60.0, 1.0);  // wide sigma: the last entry is far from 0
  ASSERT_EQ(lut.max_diff(), 127u);
  EXPECT_GT(lut.weight_raw(127), 0);
  EXPECT_EQ(lut.weight_raw(128), 0);
  EXPECT_EQ(lut.weight_raw(-128), 0);
  EXPECT_EQ(lut.weight_raw(65535), 0);
  EXPECT_EQ(lut.weight_raw(std::numeric_limits<std::int32_t>::max()), 0);
  EXPECT_EQ(lut.weight_raw(std::numeric_limits<std::int32_t>::min()), 0);
}

TEST(RangeWeightLut, NonUnitStepLooksUpTheNearestEntry) {
  const double step_mm = 2.5;
  const RangeWeightLut<64> lut(30.0, step_mm);
  for (std::int32_t d = 0; d <= static_cast<std::int32_t>(lut.max_diff()); ++d) {
    const double ratio = d / step_mm;
    if (std::abs(ratio - std::floor(ratio) - 0.5) < 1e-6) continue;  // ties may go either way
    const auto i = static_cast<std::size_t>(std::lround(ratio));
    ASSERT_EQ(lut.weight_raw(d), lut.entry_raw(i)) << d;
    ASSERT_LE(std::abs(lut.weight(d).to_double() - exact_weight(static_cast<double>(i) * step_mm, 30.0)),
              0.5 * kLsb + 1e-12);
  }
  // The last entry covers up to half a step past it; the next millimetre is outside.
  EXPECT_EQ(lut.max_diff(), static_cast<std::uint32_t>(std::floor((63 + 0.5) * step_mm - 1e-9)));
  EXPECT_EQ(lut.weight_raw(static_cast<std::int32_t>(lut.max_diff()) + 1), 0);
}

TEST(RangeWeightLut, RejectsBadSigmaAndStepWithAnAllZeroTable) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  using Lut = RangeWeightLut<16>;
  EXPECT_TRUE(Lut::check(30.0, 1.0).empty());
  for (const double sigma : {0.0, -1.0, nan, inf}) {
    EXPECT_NE(Lut::check(sigma, 1.0).find("sigma"), std::string_view::npos) << sigma;
    const Lut lut(sigma, 1.0);
    EXPECT_FALSE(lut.valid());
    EXPECT_EQ(lut.weight_raw(0), 0);
  }
  for (const double step : {0.0, -2.0, nan, inf, 1e-9, 1e9}) {
    EXPECT_NE(Lut::check(30.0, step).find("step"), std::string_view::npos) << step;
    EXPECT_FALSE(Lut(30.0, step).valid());
  }
  const Lut empty;
  EXPECT_FALSE(empty.valid());
  EXPECT_EQ(empty.weight_raw(0), 0);
}

TEST(RangeWeightLut, TinySigmaKeepsOnlyTheZeroDifference) {
  const RangeWeightLut<16> lut(1e-200, 1.0);  // sigma^2 would underflow; the build avoids it
  ASSERT_TRUE(lut.valid());
  EXPECT_EQ(lut.weight(0), Q1_15::max());
  EXPECT_EQ(lut.weight_raw(1), 0);
}

}  // namespace
}  // namespace sf::fx
