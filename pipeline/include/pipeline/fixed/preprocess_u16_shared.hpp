#pragma once
// Per-element kernels of the fixed engine's depth preprocessing and pyramid, on uint16. The
// scalar loops call them for every pixel, the SSE/AVX2/NEON loops for their tails and borders,
// so every path computes the same integers (parity tests hold them to it bit for bit).
//
// Units: input depth in millimetres; everything after block reduction in quarter millimetres
// (kFilteredUnitsPerMm), so the 2x2 mean of millimetre samples is exact except for 3-sample
// means, and normals are not made from 1 mm steps. 0 = invalid, everywhere.
//
// Rounding: a mean is ref + round(sum / count), the quotient taken in float (sum and count are
// exact in float here, so it is the correctly rounded quotient) and rounded to nearest, ties to
// even, by round_to_int(): pure IEEE adds, so the SIMD bodies (add_ps, vaddq_f32) give the same
// bits, and nothing a compiler may fuse.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>

#include "pipeline/types/image.hpp"

namespace sf::pipe {

// filtered(), the pyramid and the vertex maps' input: quarter millimetres.
inline constexpr int kFilteredUnitsPerMm = 4;
inline constexpr float kFilteredMetresPerUnit = 0.00025f;
// The largest depth a quarter-millimetre uint16 holds, in millimetres (16.383 m).
inline constexpr int kMaxFilteredDepthMm = 65535 / kFilteredUnitsPerMm;

// Adding and subtracting 1.5 * 2^23 leaves f rounded to an integer, ties to even, for
// |f| < 2^22; the truncating conversion after it is then exact.
inline constexpr float kRoundMagic = 12582912.0f;
inline std::int32_t round_to_int(float f) { return static_cast<std::int32_t>((f + kRoundMagic) - kRoundMagic); }

// round(n / c), c >= 1, |n| < 2^24 for an exact quotient; |n / c| < 2^22.
inline std::int32_t div_round(std::int32_t n, std::int32_t c) {
  return round_to_int(static_cast<float>(n) / static_cast<float>(c));
}

// ---- crop + block reduction: millimetres in, quarter millimetres out ---------------------

struct ReduceU16Params {
  int factor_x = 1, factor_y = 1;  // input pixels per output pixel
  std::uint16_t min_mm = 1;        // inclusive, >= 1 (0 is no sample)
  std::uint16_t max_mm = 0;        // inclusive, <= kMaxFilteredDepthMm
  int x_begin = 0, x_end = 0;      // input columns kept by the ROI: [x_begin, x_end)
  int y_begin = 0, y_end = 0;      // input rows kept
  int max_diff_mm = 0;             // kDownsampleSigmas * sigma_depth, whole millimetres
};

// crop_at on integers: the sample, or 0 when cut by the ROI or the range.
inline std::uint16_t crop_u16_at(DepthView in_mm, int u, int v, const ReduceU16Params& p) {
  if (u < p.x_begin || u >= p.x_end || v < p.y_begin || v >= p.y_end) return 0;
  const std::uint16_t d = in_mm.at(u, v);
  return (d >= p.min_mm && d <= p.max_mm) ? d : std::uint16_t{0};
}

// downsample_at on integers: the lower median m of the block's valid (cropped) samples, then
// the mean of the valid samples within max_diff_mm of m, as 4 m + round(4 sum(d - m) / count).
// No valid sample -> 0. Overflow behaviour: sums are of at most factor_x * factor_y offsets of
// at most max_diff_mm (< 2^16) each, in int32; 4 * max_mm <= 65532, and the mean stays within
// [min, max] of the kept samples, so the result fits uint16 without clamping.
inline std::uint16_t reduce_u16_at(DepthView in_mm, int x, int y, const ReduceU16Params& p) {
  const int x0 = x * p.factor_x, x1 = x0 + p.factor_x;
  const int y0 = y * p.factor_y, y1 = y0 + p.factor_y;
  int valid = 0;
  for (int v = y0; v < y1; ++v)
    for (int u = x0; u < x1; ++u) valid += crop_u16_at(in_mm, u, v, p) != 0 ? 1 : 0;
  if (valid == 0) return 0;
  const int k = (valid - 1) / 2;
  int median = 0;
  bool found = false;
  for (int v = y0; v < y1 && !found; ++v)
    for (int u = x0; u < x1 && !found; ++u) {
      const int s = crop_u16_at(in_mm, u, v, p);
      if (s == 0) continue;
      int less = 0, less_or_equal = 0;
      for (int vv = y0; vv < y1; ++vv)
        for (int uu = x0; uu < x1; ++uu) {
          const int t = crop_u16_at(in_mm, uu, vv, p);
          if (t == 0) continue;
          less += t < s ? 1 : 0;
          less_or_equal += t <= s ? 1 : 0;
        }
      if (less <= k && k < less_or_equal) {
        median = s;
        found = true;
      }
    }
  int offset_sum = 0, count = 0;
  for (int v = y0; v < y1; ++v)
    for (int u = x0; u < x1; ++u) {
      const int d = crop_u16_at(in_mm, u, v, p);
      if (d != 0 && std::abs(d - median) <= p.max_diff_mm) {
        offset_sum += d - median;
        ++count;
      }
    }
  return static_cast<std::uint16_t>(kFilteredUnitsPerMm * median + div_round(kFilteredUnitsPerMm * offset_sum, count));
}

// ---- close and erode, quarter millimetres --------------------------------------------------

// As dilate_valid_at / close_at / erode_at of preprocess_shared.hpp, on uint16; close's mean is
// ref + round(sum / count).
inline std::uint8_t dilate_valid_u16_at(ImageView<const std::uint16_t> in, int x, int y, int radius) {
  for (int v = std::max(0, y - radius); v <= std::min(in.height - 1, y + radius); ++v)
    for (int u = std::max(0, x - radius); u <= std::min(in.width - 1, x + radius); ++u)
      if (in.at(u, v) != 0) return 1;
  return 0;
}

// Overflow behaviour: offsets are at most 65535 each over at most (2r+1)^2 <= 441 samples
// (r <= kMaxBilateralRadius-sized windows; the caller checks r), so the int32 sum cannot wrap;
// the mean lies between two samples, so it fits uint16.
inline std::uint16_t close_u16_at(ImageView<const std::uint16_t> in, ImageView<const std::uint8_t> dilated, int x,
                                  int y, int radius) {
  const std::uint16_t centre = in.at(x, y);
  if (centre != 0) return centre;
  if (x < radius || y < radius || x >= in.width - radius || y >= in.height - radius) return 0;
  for (int v = y - radius; v <= y + radius; ++v)
    for (int u = x - radius; u <= x + radius; ++u)
      if (dilated.at(u, v) == 0) return 0;
  int ref = 0, offset_sum = 0, count = 0;
  for (int v = y - radius; v <= y + radius; ++v)
    for (int u = x - radius; u <= x + radius; ++u) {
      const int d = in.at(u, v);
      if (d == 0) continue;
      if (count == 0) ref = d;
      offset_sum += d - ref;
      ++count;
    }
  return count > 0 ? static_cast<std::uint16_t>(ref + div_round(offset_sum, count)) : std::uint16_t{0};
}

inline std::uint16_t erode_u16_at(ImageView<const std::uint16_t> in, int x, int y, int radius) {
  const std::uint16_t centre = in.at(x, y);
  if (centre == 0) return 0;
  for (int v = std::max(0, y - radius); v <= std::min(in.height - 1, y + radius); ++v)
    for (int u = std::max(0, x - radius); u <= std::min(in.width - 1, x + radius); ++u)
      if (in.at(u, v) == 0) return 0;
  return centre;
}

// ---- bilateral_u16 -------------------------------------------------------------------------

inline constexpr int kMaxBilateralRadius = 10;  // the config's limit
// Range LUT entries: 64, so that NEON looks all of them up in one TBL of four registers.
inline constexpr int kBilateralRangeLutSize = 64;
// The largest range step, 2^9 units: 64 steps then reach 2^15, so a difference with a non-zero
// weight always fits int16 (the NEON body's 8-lane arithmetic relies on it).
inline constexpr int kMaxBilateralRangeShift = 9;

// Weights of bilateral_u16, built by init_bilateral_u16_tables (preprocess_u16.hpp). Weights are
// Q0.8 (255 = 1): fixedpoint's RangeWeightLut (Q1_15) rescaled, and the spatial Gaussian.
//   range[i]: weight of |d - centre| = i * 2^range_shift units; range[kBilateralRangeLutSize] = 0
//     for every larger difference (the table reaches 3.5 sigma, where Q0.8 weights are 0);
//   space[t]: weight of window tap t (row-major over the (2r+1)^2 window);
//   a sample's weight is (space * range) >> weight_shift, weight_shift >= 1 so it fits int16.
struct BilateralU16Tables {
  int radius = 0;
  int range_shift = 0;
  std::int32_t range_half = 0;  // 2^(range_shift-1), or 0: index = (|diff| + half) >> shift
  int weight_shift = 1;
  std::array<std::int32_t, kBilateralRangeLutSize + 1> range{};
  std::array<std::uint8_t, kBilateralRangeLutSize> range_u8{};  // the same, as bytes (NEON TBL)
  std::array<std::int32_t, (2 * kMaxBilateralRadius + 1) * (2 * kMaxBilateralRadius + 1)> space{};
};

// Range LUT index of a difference, or the past-the-end 0 entry.
inline std::int32_t bilateral_range_index(std::int32_t diff, const BilateralU16Tables& t) {
  const std::int32_t index = (std::abs(diff) + t.range_half) >> t.range_shift;
  return std::min(index, kBilateralRangeLutSize);
}

// out = centre + round(sum w (d - centre) / sum w) over the valid samples of the window clipped
// to the image; invalid centre -> 0.
// Overflow behaviour: each weight is <= 255 * 255 >> weight_shift <= 32512; init() picks
// weight_shift so that the sum over the window of weight * |d - centre| (|d - centre| bounded by
// the last non-zero range entry) is below 2^31, so the int32 accumulators cannot wrap. The
// centre's weight is >= 1, so the divisor is never 0. The float quotient of the int32 sums rounds
// (one rounding each for the two conversions and the division), which the SIMD paths repeat
// exactly; the result is clamped to [0, 65535] though a weighted mean of uint16 samples cannot
// leave it.
inline std::uint16_t bilateral_u16_at(ImageView<const std::uint16_t> in, int x, int y, const BilateralU16Tables& t) {
  const std::int32_t centre = in.at(x, y);
  if (centre == 0) return 0;
  const int r = t.radius;
  std::int32_t weight_sum = 0, weighted_offset_sum = 0;
  for (int v = std::max(0, y - r); v <= std::min(in.height - 1, y + r); ++v) {
    const std::uint16_t* row = in.row(v);
    const int tap_row = (v - y + r) * (2 * r + 1) + r - x;  // + u: the tap of column u
    for (int u = std::max(0, x - r); u <= std::min(in.width - 1, x + r); ++u) {
      const std::int32_t d = row[u];
      if (d == 0) continue;
      const std::int32_t diff = d - centre;
      const std::int32_t w = (t.space[static_cast<std::size_t>(tap_row + u)] *
                              t.range[static_cast<std::size_t>(bilateral_range_index(diff, t))]) >>
                             t.weight_shift;
      weight_sum += w;
      weighted_offset_sum += w * diff;
    }
  }
  const std::int32_t q = round_to_int(static_cast<float>(weighted_offset_sum) / static_cast<float>(weight_sum));
  return static_cast<std::uint16_t>(std::clamp(centre + q, 0, 65535));
}

// ---- pyramid -------------------------------------------------------------------------------

// pyr_down_at on integers: the block's (2x, 2y) sample c, or 0 when it is invalid; else
// c + round(sum(d - c) / count) over the valid block samples within max_diff of c.
// Overflow behaviour: four offsets of at most 65535 in int32; the mean lies between samples.
inline std::uint16_t pyr_down_u16_at(ImageView<const std::uint16_t> fine, int x, int y, std::int32_t max_diff) {
  const std::int32_t centre = fine.at(2 * x, 2 * y);
  if (centre == 0) return 0;
  std::int32_t offset_sum = 0, count = 0;
  for (int v = 2 * y; v < 2 * y + 2; ++v)
    for (int u = 2 * x; u < 2 * x + 2; ++u) {
      const std::int32_t d = fine.at(u, v);
      if (d != 0 && std::abs(d - centre) <= max_diff) {
        offset_sum += d - centre;
        ++count;
      }
    }
  return static_cast<std::uint16_t>(centre + div_round(offset_sum, count));
}

}  // namespace sf::pipe
