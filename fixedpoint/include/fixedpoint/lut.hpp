#pragma once
// RangeWeightLut<N>: the bilateral filter's range weights, w(d) = exp(-d^2 / (2 sigma^2)), as a
// Q1_15 table over |d| = 0, step, 2*step, ..., (N-1)*step. Built in a constexpr constructor (so a
// table with fixed sigma can be a compile-time constant) or at init(); std::array, no allocation.
//
// Units: sigma, step and the looked-up difference share one unit (millimetres in the filter).
// Lookup: entry round(|d| / step) (|d| / step is formed in Q32, so near-ties within ~N * 2^-32 of a
// half step may go either way); |d| past the last entry gives 0.
// Values: each entry is Q1_15(exp(...)) rounded, so within 0.5 LSB (2^-16) of the exact weight;
// w(0) = 1 saturates to Q1_15::max() = 1 - 2^-15 (raw 32767).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fixedpoint/fixed.hpp"

namespace sf::fx {
namespace detail {

// exp(-t) for t >= 0, usable in constant expressions (std::exp is not constexpr in C++20).
// Relative error ~1e-15: exp(-t) = 2^-k * exp(-r), r in [0, ln 2), Taylor series for exp(-r).
constexpr double exp_neg(double t) {
  if (!(t < 745.0)) return 0.0;  // also NaN; exp(-745) is below the smallest double
  if (t <= 0.0) return 1.0;
  constexpr double kLn2 = 0.69314718055994530941723212145818;
  const int k = static_cast<int>(t / kLn2);
  const double r = t - static_cast<double>(k) * kLn2;
  double term = 1.0;
  double sum = 1.0;
  for (int n = 1; n <= 24; ++n) {
    term *= -r / static_cast<double>(n);
    sum += term;
  }
  for (int i = 0; i < k; ++i) sum *= 0.5;
  return sum;
}

}  // namespace detail

template <std::size_t N>
class RangeWeightLut {
  static_assert(N >= 2 && N <= 32768, "RangeWeightLut: N in [2, 32768]");

 public:
  static constexpr double kMinStep = 1.0 / 65536.0;
  static constexpr double kMaxStep = 65536.0;

  // Empty string when sigma and step are usable, else one line naming the bad parameter. The
  // caller's init() turns that into its Status.
  static constexpr std::string_view check(double sigma, double step) {
    if (!(sigma > 0.0) || sigma > 1e300) return "RangeWeightLut: sigma must be finite and > 0";
    if (!(step >= kMinStep && step <= kMaxStep)) return "RangeWeightLut: step must be in [2^-16, 2^16]";
    return {};
  }

  // All weights 0 and valid() false until built from good parameters.
  constexpr RangeWeightLut() = default;

  // Builds the table. If check(sigma, step) is not empty the table stays all-zero and valid() is
  // false (no UB, no exception; check first to report why).
  constexpr RangeWeightLut(double sigma, double step) {
    if (!check(sigma, step).empty()) return;
    sigma_ = sigma;
    step_ = step;
    for (std::size_t i = 0; i < N; ++i) {
      const double z = static_cast<double>(i) * step / sigma;  // no sigma^2: it could underflow
      weights_[i] = Q1_15(detail::exp_neg(0.5 * z * z)).raw();
    }
    // step in [2^-16, 2^16] keeps inv_step_q32_ in [2^16, 2^48].
    inv_step_q32_ = static_cast<std::uint64_t>(4294967296.0 / step + 0.5);
    // Largest d with (d * inv + 2^31) >> 32 <= N - 1.
    const std::uint64_t limit = ((static_cast<std::uint64_t>(N) << 32) - (std::uint64_t{1} << 31) - 1) / inv_step_q32_;
    max_diff_ = limit > 0xFFFFFFFFu ? 0xFFFFFFFFu : static_cast<std::uint32_t>(limit);
    valid_ = true;
  }

  // Weight for a depth difference d (either sign). Raw Q1_15 in [0, 32767].
  // Overflow behaviour: |d| is taken in uint32 (so INT32_MIN is fine) and compared with
  // max_diff() first; past that it returns 0. Below it, |d| * inv_step_q32 < N * 2^32 <= 2^47, so
  // the uint64 index arithmetic cannot wrap. Weights are <= 32767, so one weight times a uint16
  // depth fits int32; sums of many such products need an int64 (or shifted) accumulator.
  constexpr std::int16_t weight_raw(std::int32_t d) const {
    const std::uint32_t mag = d < 0 ? 0u - static_cast<std::uint32_t>(d) : static_cast<std::uint32_t>(d);
    if (mag > max_diff_) return 0;
    const std::uint64_t index = (static_cast<std::uint64_t>(mag) * inv_step_q32_ + (std::uint64_t{1} << 31)) >> 32;
    return weights_[static_cast<std::size_t>(index)];
  }
  constexpr Q1_15 weight(std::int32_t d) const { return Q1_15::from_raw(weight_raw(d)); }

  // Raw table entry i (weight at |d| = i * step).
  constexpr std::int16_t entry_raw(std::size_t i) const { return weights_[i]; }
  static constexpr std::size_t size() { return N; }
  constexpr double sigma() const { return sigma_; }
  constexpr double step() const { return step_; }
  // Largest |d| that still maps to a table entry; larger differences weigh 0.
  constexpr std::uint32_t max_diff() const { return max_diff_; }
  constexpr bool valid() const { return valid_; }

 private:
  std::array<std::int16_t, N> weights_{};
  double sigma_ = 0.0;
  double step_ = 0.0;
  std::uint64_t inv_step_q32_ = 0;  // round(2^32 / step)
  std::uint32_t max_diff_ = 0;
  bool valid_ = false;
};

}  // namespace sf::fx
