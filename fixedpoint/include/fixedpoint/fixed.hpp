#pragma once
// Fixed<IntBits, FracBits>: a signed binary fixed-point number with saturating arithmetic.
//
// Value = raw * 2^-FracBits, raw in [-2^(IntBits+FracBits), 2^(IntBits+FracBits) - 1]. So the
// range is [-2^IntBits, 2^IntBits - 2^-FracBits] and the LSB is 2^-FracBits. IntBits does not
// count the sign bit. Storage is the smallest of int8/16/32/64 that holds IntBits+FracBits+1
// bits; spare storage bits (e.g. Q3_12 in int16) are never used: every op saturates to the range.
//
// Rounding, everywhere (conversions from float, multiplication, dropping fraction bits): to
// nearest, ties AWAY FROM ZERO. It is symmetric, so (-a) * b == -(a * b) and Fixed(-v) == -Fixed(v)
// whenever neither saturates.
// Saturation: out-of-range results clamp to min() / max(); float NaN converts to 0.
// The pipeline's q15 kernels keep raw int16 instead: they round half up, as the SIMD instructions
// they run on do (vqrdmulh, SRSRA, pmulhrsw), where these types round symmetrically.
#include <compare>
#include <concepts>
#include <cstdint>
#include <utility>

#include "fixedpoint/saturate.hpp"

namespace sf::fx {

// Tag for the raw constructor: Fixed(kFromRaw, raw) takes raw as the stored integer.
struct FromRaw {
  explicit FromRaw() = default;
};
inline constexpr FromRaw kFromRaw{};

namespace detail {
// 2^n for 0 <= n <= 64, exact in double.
constexpr double pow2(int n) {
  double r = 1.0;
  for (int i = 0; i < n; ++i) r *= 2.0;
  return r;
}
}  // namespace detail

template <int IntBits, int FracBits>
class Fixed {
  static_assert(IntBits >= 0, "Fixed: IntBits must be >= 0 (the sign bit is counted separately)");
  static_assert(FracBits >= 0, "Fixed: FracBits must be >= 0");
  static_assert(IntBits + FracBits >= 1, "Fixed: needs at least one magnitude bit");
  static_assert(IntBits + FracBits + 1 <= 64, "Fixed: IntBits + FracBits + sign must fit in 64 bits");

 public:
  static constexpr int kIntBits = IntBits;
  static constexpr int kFracBits = FracBits;
  static constexpr int kBits = IntBits + FracBits + 1;  // significant bits, sign included
  using Storage = IntFor<kBits>;
  // Holds the exact sum, difference or product of two raw values plus a rounding term
  // (at least 2 * kBits bits, and never narrower than int32 so promotions stay out of the way).
  using Wide = IntFor<(2 * kBits < 32 ? 32 : 2 * kBits)>;

  static constexpr Storage kMaxRaw = max_of_bits<Storage>(kBits);
  static constexpr Storage kMinRaw = min_of_bits<Storage>(kBits);

  constexpr Fixed() = default;

  // Raw constructor. Overflow behaviour: a raw value outside [kMinRaw, kMaxRaw] saturates (any
  // integer type is accepted and compared exactly, so nothing wraps).
  template <std::integral T>
  requires(!std::same_as<T, bool>) constexpr Fixed(FromRaw, T raw) : raw_(clamp_raw(raw)) {}
  template <std::integral T>
  requires(!std::same_as<T, bool>) static constexpr Fixed from_raw(T raw) { return Fixed(kFromRaw, raw); }

  // From double / float: rounds to nearest, ties away from zero; saturates out-of-range values
  // (and +-inf) to max() / min(); NaN gives 0.
  // Overflow behaviour: range checks happen in double before any integer conversion; the scaling
  // by 2^FracBits is exact in double, and the truncation to int64 only sees |x| < 2^63.
  explicit constexpr Fixed(double v) : raw_(raw_from_double(v)) {}
  explicit constexpr Fixed(float v) : raw_(raw_from_double(static_cast<double>(v))) {}

  // From an integer: exact when in range, else saturates.
  // Overflow behaviour: v is range-checked against +-2^IntBits before scaling; the scaling runs in
  // Wide, which holds 2^IntBits * 2^FracBits.
  template <std::integral T>
  requires(!std::same_as<T, bool>) explicit constexpr Fixed(T v) : raw_(raw_from_int(v)) {}

  static constexpr Fixed max() { return Fixed(kFromRaw, kMaxRaw); }
  static constexpr Fixed min() { return Fixed(kFromRaw, kMinRaw); }
  static constexpr Fixed lsb() { return Fixed(kFromRaw, Storage{1}); }

  constexpr Storage raw() const { return raw_; }

  // Exact for double when kBits <= 53; otherwise one rounding (int -> floating point). The same
  // holds for float with 24 bits.
  explicit constexpr operator double() const { return static_cast<double>(raw_) * kInvScaleD; }
  explicit constexpr operator float() const { return static_cast<float>(raw_) * kInvScaleF; }
  constexpr double to_double() const { return static_cast<double>(*this); }
  constexpr float to_float() const { return static_cast<float>(*this); }

  // Overflow behaviour (+, -, unary -): the exact result is formed in Wide (|a +- b| <= 2^(kBits)),
  // then saturates to [min(), max()]. -min() is max().
  friend constexpr Fixed operator+(Fixed a, Fixed b) {
    return saturate_from(static_cast<Wide>(static_cast<Wide>(a.raw_) + static_cast<Wide>(b.raw_)));
  }
  friend constexpr Fixed operator-(Fixed a, Fixed b) {
    return saturate_from(static_cast<Wide>(static_cast<Wide>(a.raw_) - static_cast<Wide>(b.raw_)));
  }
  friend constexpr Fixed operator-(Fixed a) { return saturate_from(static_cast<Wide>(-static_cast<Wide>(a.raw_))); }
  friend constexpr Fixed operator+(Fixed a) { return a; }

  // Rounds to nearest, ties away from zero; error <= 0.5 LSB unless it saturates.
  // Overflow behaviour: the exact product (|p| <= 2^(2*(kBits-1))) plus the rounding term
  // 2^(FracBits-1) fits Wide (>= 2*kBits bits); the shifted result then saturates. So
  // max*max, min*min and min*-1 all give max().
  friend constexpr Fixed operator*(Fixed a, Fixed b) {
    const Wide p = static_cast<Wide>(static_cast<Wide>(a.raw_) * static_cast<Wide>(b.raw_));
    return saturate_from(round_shift_right(p, FracBits));
  }

  constexpr Fixed& operator+=(Fixed b) { return *this = *this + b; }
  constexpr Fixed& operator-=(Fixed b) { return *this = *this - b; }
  constexpr Fixed& operator*=(Fixed b) { return *this = *this * b; }

  friend constexpr bool operator==(const Fixed&, const Fixed&) = default;
  friend constexpr auto operator<=>(const Fixed&, const Fixed&) = default;

  // Builds from any signed integer (Int128 included) already in raw units, saturating. For the
  // other headers' ops; user code wants from_raw().
  template <class W>
  static constexpr Fixed saturate_from(W v) {
    static_assert(static_cast<W>(-1) < W{0}, "saturate_from: signed input only");
    using C = std::conditional_t<(sizeof(W) > sizeof(Storage)), W, Storage>;
    Fixed f;
    f.raw_ = clamp_to<Storage, C>(static_cast<C>(v), static_cast<C>(kMinRaw), static_cast<C>(kMaxRaw));
    return f;
  }

 private:
  static constexpr double kScaleD = detail::pow2(FracBits);
  static constexpr double kInvScaleD = 1.0 / kScaleD;                  // exact: a power of two
  static constexpr float kInvScaleF = static_cast<float>(kInvScaleD);  // 2^-63 is a normal float
  // Rounding sends [2^N - 0.5, inf) above kMaxRaw; (-inf, -2^N] rounds to kMinRaw or below.
  static constexpr double kUpperD = detail::pow2(IntBits + FracBits) - 0.5;
  static constexpr double kLowerD = -detail::pow2(IntBits + FracBits);

  template <std::integral T>
  static constexpr Storage clamp_raw(T raw) {
    if (std::cmp_greater(raw, kMaxRaw)) return kMaxRaw;
    if (std::cmp_less(raw, kMinRaw)) return kMinRaw;
    return static_cast<Storage>(raw);
  }

  static constexpr Storage raw_from_double(double v) {
    if (v != v) return Storage{0};  // NaN
    const double scaled = v * kScaleD;
    if (scaled >= kUpperD) return kMaxRaw;
    if (scaled <= kLowerD) return kMinRaw;
    const auto t = static_cast<std::int64_t>(scaled);     // toward zero; |scaled| < 2^63 here
    const double frac = scaled - static_cast<double>(t);  // exact (Sterbenz)
    const std::int64_t r = t + (frac >= 0.5 ? 1 : 0) - (frac <= -0.5 ? 1 : 0);
    return clamp_raw(r);  // r can reach 2^N only when kBits > 53, where doubles are coarse
  }

  template <std::integral T>
  static constexpr Storage raw_from_int(T v) {
    // Integer part limits: [-2^IntBits, 2^IntBits - 1].
    constexpr Wide kMaxInt = static_cast<Wide>(kMaxRaw) >> FracBits;
    constexpr Wide kMinInt = static_cast<Wide>(kMinRaw) >> FracBits;
    if (std::cmp_greater(v, static_cast<std::int64_t>(kMaxInt))) return kMaxRaw;
    if (std::cmp_less(v, static_cast<std::int64_t>(kMinInt))) return kMinRaw;
    return static_cast<Storage>(static_cast<Wide>(v) * (Wide{1} << FracBits));
  }

  Storage raw_ = 0;
};

// Matches exactly the Fixed<I, F> types.
template <class T>
concept FixedPoint = requires {
  T::kIntBits;
  T::kFracBits;
}
&&std::same_as<T, Fixed<T::kIntBits, T::kFracBits>>;

// Q-format aliases. Convention (ARM's): Q<m>_<n> has m integer bits INCLUDING the sign bit and n
// fraction bits, m + n bits in all, so Q<m>_<n> = Fixed<m - 1, n>. Q1_15 is 1 sign bit + 15
// fraction bits in int16, range [-1, 1 - 2^-15]. (TI's "Q3.12", 3 integer bits plus sign, is our
// Q4_12.)
using Q1_7 = Fixed<0, 7>;      // int8,  [-1, 1)
using Q1_15 = Fixed<0, 15>;    // int16, [-1, 1)
using Q2_14 = Fixed<1, 14>;    // int16, [-2, 2)
using Q3_12 = Fixed<2, 12>;    // 15 bits in int16, [-4, 4); the spare bit is headroom, never used
using Q4_12 = Fixed<3, 12>;    // int16, [-8, 8)
using Q8_8 = Fixed<7, 8>;      // int16, [-128, 128)
using Q1_31 = Fixed<0, 31>;    // int32, [-1, 1)
using Q16_16 = Fixed<15, 16>;  // int32, [-32768, 32768)
using Q32_32 = Fixed<31, 32>;  // int64, [-2^31, 2^31)

// Format conversion. Dropping fraction bits rounds (nearest, ties away from zero); out-of-range
// values saturate. Overflow behaviour: computed in an integer wide enough for the input raw
// shifted left by the fraction bits gained (at most 127 bits), plus one rounding bit, then
// clamped to R's range.
template <FixedPoint R, int I, int F>
constexpr R fixed_cast(Fixed<I, F> x) {
  constexpr int kShift = R::kFracBits - F;
  constexpr int kWideBits = Fixed<I, F>::kBits + (kShift > 0 ? kShift : 0) + 1;
  using W = IntFor<(kWideBits < 32 ? 32 : kWideBits)>;
  const W v = static_cast<W>(x.raw());
  if constexpr (kShift >= 0) {
    return R::saturate_from(static_cast<W>(v * (W{1} << kShift)));
  } else {
    return R::saturate_from(round_shift_right(v, -kShift));
  }
}

// Mixed-format multiply: a * b rounded (nearest, ties away from zero) to R, error <= 0.5 LSB of R
// unless it saturates. E.g. mul<Q16_16>(Q1_15 weight, Q8_8 x) or, with an integer format,
// mul<Fixed<31, 0>>(weight, Fixed<16, 0>(depth_mm)) for a rounded integer product.
// Overflow behaviour: the exact product needs Ba + Bb - 1 bits; it is formed in IntFor<Ba + Bb>
// (one spare bit for the rounding term; at most Int128), then shifted and saturated to R.
template <FixedPoint R, int Ia, int Fa, int Ib, int Fb>
constexpr R mul(Fixed<Ia, Fa> a, Fixed<Ib, Fb> b) {
  constexpr int kShift = Fa + Fb - R::kFracBits;
  static_assert(kShift >= 0, "mul<R>: R has more fraction bits than the exact product; fixed_cast the result instead");
  constexpr int kBits = Fixed<Ia, Fa>::kBits + Fixed<Ib, Fb>::kBits;
  using W = IntFor<(kBits < 32 ? 32 : kBits)>;
  const W p = static_cast<W>(static_cast<W>(a.raw()) * static_cast<W>(b.raw()));
  return R::saturate_from(round_shift_right(p, kShift));
}

}  // namespace sf::fx
