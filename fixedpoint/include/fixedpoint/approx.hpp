#pragma once
// Reciprocal and reciprocal square root in integer arithmetic: normalise the input to a mantissa
// m and a power of two, take a seed from a small constexpr table, refine it with two
// Newton-Raphson steps in uint64, then shift and round into the result format.
//
// Accuracy contract (checked against double by tests/fixedpoint/approx_test.cpp):
//   |result - clamp(exact)| <= 0.5 LSB(R) + 2^-28 * |exact|
// where clamp() is R's range. The 2^-28 term is the mantissa error (seed error ~2^-8 squared twice,
// plus the 2^-31 truncations); the 0.5 LSB is the final round-to-nearest.
// Special inputs follow what converting the double result to R would give:
//   reciprocal(0) = +inf -> R::max();  rsqrt(0) = +inf -> R::max();  rsqrt(x < 0) = NaN -> 0.
//   reciprocal(x < 0) = -reciprocal(|x|), saturating at R::min().
#include <array>
#include <bit>
#include <cstdint>

#include "fixedpoint/fixed.hpp"

namespace sf::fx {
namespace detail {

// Seeds for 1/m, m in [1, 2) as Q1.31: entry i covers [1 + i/128, 1 + (i+1)/128) and holds
// 2^31 / (its midpoint), so the seed's relative error is below 2^-8.
constexpr std::array<std::uint32_t, 128> make_recip_seeds() {
  std::array<std::uint32_t, 128> t{};
  for (std::uint64_t i = 0; i < t.size(); ++i) t[i] = static_cast<std::uint32_t>((std::uint64_t{1} << 39) / (257 + 2 * i));
  return t;
}
inline constexpr std::array<std::uint32_t, 128> kRecipSeeds = make_recip_seeds();

constexpr double sqrt_newton(double x) {  // x > 0; converges to within an ulp for the table range
  double r = x > 1.0 ? x : 1.0;
  for (int i = 0; i < 64; ++i) r = 0.5 * (r + x / r);
  return r;
}

// Seeds for 1/sqrt(m), m in [1, 4) as Q2.30: entry i covers [(64 + i)/64, (65 + i)/64) and holds
// 2^31 / sqrt(its midpoint) rounded, relative error below 2^-8.
constexpr std::array<std::uint32_t, 192> make_rsqrt_seeds() {
  std::array<std::uint32_t, 192> t{};
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double mid = (static_cast<double>(2 * (64 + i) + 1)) / 128.0;
    t[i] = static_cast<std::uint32_t>(2147483648.0 / sqrt_newton(mid) + 0.5);
  }
  return t;
}
inline constexpr std::array<std::uint32_t, 192> kRsqrtSeeds = make_rsqrt_seeds();

// 1/m as Q1.31, for m in [2^31, 2^32) (Q1.31, value [1, 2)). Result in (2^30, 2^31].
// Overflow behaviour: m < 2^32 and y <= 2^31, so m*y < 2^63; 2 - m*y is in (0, 2] because a
// Newton step from any y in (0, 2/m) lands at or below 1/m; y * (2 - m*y) < 2^63.
constexpr std::uint64_t recip_mantissa(std::uint64_t m) {
  std::uint64_t y = kRecipSeeds[(m >> 24) & 0x7F];
  for (int i = 0; i < 2; ++i) {
    const std::uint64_t two_minus_my = (std::uint64_t{1} << 63) - m * y;  // Q2.62
    y = (y * (two_minus_my >> 31)) >> 31;
  }
  return y;
}

// 1/sqrt(m) as Q1.31, for m in [2^30, 2^32) (Q2.30, value [1, 4)). Result in (2^30, ~2^31].
// Overflow behaviour: y <= 2^31 + a few units, so y*y < 2^63 and m * (y*y >> 31) < 2^63; the
// Newton step keeps m*y^2 near 1 (< 3), so 3 - m*y^2 >= 0; y * ((3 - m*y^2) >> 30) < 3 * 2^62.
constexpr std::uint64_t rsqrt_mantissa(std::uint64_t m) {
  std::uint64_t y = kRsqrtSeeds[(m >> 24) - 64];
  constexpr std::uint64_t kThree = std::uint64_t{3} << 61;  // Q3.61
  for (int i = 0; i < 2; ++i) {
    const std::uint64_t y2 = (y * y) >> 31;         // Q1.31
    const std::uint64_t three_minus = kThree - m * y2;  // Q3.61
    y = (y * (three_minus >> 30)) >> 32;            // y * (3 - m y^2) / 2, Q1.31
  }
  return y;
}

// y * 2^s rounded (ties up: y is a magnitude), capped at cap.
// Overflow behaviour: the left shift only happens when y <= cap >> s; the right shift adds the
// rounding bit after shifting, so neither can wrap.
constexpr std::uint64_t scale_magnitude(std::uint64_t y, int s, std::uint64_t cap) {
  if (s >= 0) return (s >= 64 || y > (cap >> s)) ? cap : (y << s);
  const int r = -s;
  if (r > 64) return 0;
  if (r == 64) return y >> 63;
  return (y >> r) + ((y >> (r - 1)) & 1u);
}

// Result of magnitude mag with the given sign, saturating to R.
template <FixedPoint R>
constexpr R signed_from_magnitude(std::uint64_t mag, bool negative) {
  // mag is capped at 2^63, so it fits Int128 with its sign.
  const Int128 v = negative ? -static_cast<Int128>(mag) : static_cast<Int128>(mag);
  return R::saturate_from(v);
}

template <int I, int F>
constexpr std::uint64_t magnitude(Fixed<I, F> x) {  // |raw|; |min| = 2^(I+F) <= 2^63 fits
  const auto raw = static_cast<std::int64_t>(x.raw());
  return raw < 0 ? std::uint64_t{0} - static_cast<std::uint64_t>(raw) : static_cast<std::uint64_t>(raw);
}

}  // namespace detail

// 1 / x in format R (default: x's own format). See the accuracy contract above.
// Overflow behaviour: the mantissa work is in uint64 (detail::recip_mantissa); the final scaling
// caps at 2^63 before the signed result saturates to R, so tiny |x| gives R::max() / R::min().
template <FixedPoint R, int I, int F>
constexpr R reciprocal(Fixed<I, F> x) {
  const std::uint64_t a = detail::magnitude(x);
  if (a == 0) return R::max();
  const int len = static_cast<int>(std::bit_width(a));  // x = m * 2^(len - 1 - F), m in [1, 2)
  const std::uint64_t m = len <= 32 ? (a << (32 - len)) : (a >> (len - 32));  // Q1.31
  const std::uint64_t y = detail::recip_mantissa(m);  // (1/m) * 2^31
  // 1/x = (1/m) * 2^(F + 1 - len); in R's raw units that is y * 2^(R::F + F + 1 - len - 31).
  const int s = R::kFracBits + F - len - 30;
  return detail::signed_from_magnitude<R>(detail::scale_magnitude(y, s, std::uint64_t{1} << 63), x.raw() < 0);
}
template <int I, int F>
constexpr Fixed<I, F> reciprocal(Fixed<I, F> x) {
  return reciprocal<Fixed<I, F>>(x);
}

// 1 / sqrt(x) in format R (default: x's own format). See the accuracy contract above.
// Overflow behaviour: as for reciprocal; the result magnitude is capped at 2^63 before R saturates.
template <FixedPoint R, int I, int F>
constexpr R rsqrt(Fixed<I, F> x) {
  if (x.raw() < 0) return R{};
  const auto a = static_cast<std::uint64_t>(x.raw());
  if (a == 0) return R::max();
  const int len = static_cast<int>(std::bit_width(a));
  // x = m * 2^e with m in [1, 4) and e = p - F even; p is the bit position m's integer part starts.
  const int q = len - 1 - F;
  const int p = ((q % 2) == 0) ? len - 1 : len - 2;
  const std::uint64_t m = p <= 30 ? (a << (30 - p)) : (a >> (p - 30));  // Q2.30
  const std::uint64_t y = detail::rsqrt_mantissa(m);  // m^-1/2 * 2^31
  // 1/sqrt(x) = m^-1/2 * 2^(-(p - F)/2); in R's raw units y * 2^(R::F - 31 - (p - F)/2).
  const int s = R::kFracBits - 31 - (p - F) / 2;
  return detail::signed_from_magnitude<R>(detail::scale_magnitude(y, s, std::uint64_t{1} << 63), false);
}
template <int I, int F>
constexpr Fixed<I, F> rsqrt(Fixed<I, F> x) {
  return rsqrt<Fixed<I, F>>(x);
}

}  // namespace sf::fx
