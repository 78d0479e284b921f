#pragma once
// Integer building blocks for the fixed-point types: sized integer types, saturation and
// rounding shifts. Everything here widens before it can overflow, so no step is signed-overflow UB.
#include <concepts>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>

namespace sf::fx {

// 128-bit integers hold exact products of 64-bit raw values. GCC and Clang provide them on
// x86-64 and aarch64; __extension__ keeps -Wpedantic quiet. In strict C++20 std::numeric_limits
// and std::integral do not know them, so nothing below relies on either for these two types.
__extension__ using Int128 = __int128;
__extension__ using UInt128 = unsigned __int128;

namespace detail {
template <int Bits>
struct IntFor {
  static_assert(Bits >= 1 && Bits <= 128, "IntFor: 1..128 bits");
  using type = std::conditional_t<
      (Bits <= 8), std::int8_t,
      std::conditional_t<
          (Bits <= 16), std::int16_t,
          std::conditional_t<(Bits <= 32), std::int32_t, std::conditional_t<(Bits <= 64), std::int64_t, Int128>>>>;
};
}  // namespace detail

// Smallest signed integer type with at least Bits bits (sign included), up to Int128.
template <int Bits>
using IntFor = typename detail::IntFor<Bits>::type;

// Largest / smallest value of a Bits-bit two's-complement number (1 <= Bits <= bits of T).
// Built without ever shifting into the sign bit.
template <class T>
constexpr T max_of_bits(int bits) {
  return bits <= 1 ? T{0} : static_cast<T>((((T{1} << (bits - 2)) - 1) * 2) + 1);
}
template <class T>
constexpr T min_of_bits(int bits) {
  return static_cast<T>(-max_of_bits<T>(bits) - 1);
}

// Clamps v to [lo, hi] and converts. Overflow behaviour: the compare happens in W, so the
// caller passes bounds that W can hold; the result is always in T's range.
template <class T, class W>
constexpr T clamp_to(W v, W lo, W hi) {
  return static_cast<T>(v < lo ? lo : (v > hi ? hi : v));
}

// Converts any integer (Int128 included) to the standard signed integer T, saturating at T's
// limits. Overflow behaviour: compares in the wider of the two types, so cannot overflow.
template <std::signed_integral T, class W>
constexpr T saturate_cast(W v) {
  if constexpr (std::is_same_v<W, Int128>) {
    return clamp_to<T, Int128>(v, std::numeric_limits<T>::min(), std::numeric_limits<T>::max());
  } else {
    static_assert(std::is_integral_v<W>, "saturate_cast: integer input");
    if (std::cmp_greater(v, std::numeric_limits<T>::max())) return std::numeric_limits<T>::max();
    if (std::cmp_less(v, std::numeric_limits<T>::min())) return std::numeric_limits<T>::min();
    return static_cast<T>(v);
  }
}

// Saturating add / sub of two signed integers of the same type.
// Overflow behaviour: computed in IntFor<2 * bits> (int32 for int8/int16, Int128 for int64), where
// the exact sum cannot overflow, then clamped to T's limits.
template <std::signed_integral T>
constexpr T add_sat(T a, T b) {
  using W = IntFor<(sizeof(T) * 16 < 32 ? 32 : static_cast<int>(sizeof(T) * 16))>;
  return saturate_cast<T>(static_cast<W>(static_cast<W>(a) + static_cast<W>(b)));
}
template <std::signed_integral T>
constexpr T sub_sat(T a, T b) {
  using W = IntFor<(sizeof(T) * 16 < 32 ? 32 : static_cast<int>(sizeof(T) * 16))>;
  return saturate_cast<T>(static_cast<W>(static_cast<W>(a) - static_cast<W>(b)));
}

// v / 2^shift rounded to nearest, ties away from zero (so round(-v) == -round(v)).
// shift 0 returns v. Branch-free: for v < 0, (v + h - 1) >> shift equals -((-v + h) >> shift).
// Overflow behaviour: needs |v| + 2^(shift-1) to fit W; the callers' wide types leave that room.
template <class W>
constexpr W round_shift_right(W v, int shift) {
  if (shift <= 0) return v;
  const W half = static_cast<W>(W{1} << (shift - 1));
  return static_cast<W>((v + half - static_cast<W>(v < 0)) >> shift);
}

}  // namespace sf::fx
