// NEON body of bilateral_u16: 16 pixels a step, every pixel of an image at least 16 wide
// (narrower ones go through bilateral_u16_at). The 64-entry Q0.8 range table sits in four
// registers and one TBL looks up sixteen weights (an index past it reads 0). Differences are
// taken in 16-bit lanes: a difference with a non-zero weight is below 2^15
// (kMaxBilateralRangeShift), and a zero weight makes the others harmless.
//
// Borders: a window that leaves the image reads zeros there (a step whose window is partly
// outside is copied into a zero-padded scratch first; rows outside are skipped), and a zero
// sample has weight 0, as bilateral_u16_at leaves out both. The last step of a row overlaps
// the one before it when the width is not a multiple of 16 (the output is not the input).
//
// Shaped for few instructions (tests/insn/count-aarch64.sh counts them): the taps of a window
// row are unrolled for the usual radii, the rounding (|d - c| + half) >> shift is one URSHL
// (computed without overflow, then saturated to a byte: past the table either way), and the
// test for invalid samples is left out of a step whose valid centres are all so deep that a zero
// sample is past the table anyway (kept for nearer ones, and for every sample when a centre is
// near).
// Built without GCC's scheduling before register allocation (pipeline/CMakeLists.txt).
#if defined(__aarch64__)
#include <arm_neon.h>

#include <algorithm>
#include <cstring>

#include "pipeline/fixed/preprocess_u16.hpp"

namespace sf::pipe::detail {

namespace {

constexpr int kStep = 16;  // pixels a step
constexpr int kSide = 2 * kMaxBilateralRadius + 1;
// A step's window row: kStep + 2r samples, rounded up to whole vectors.
constexpr int kPaddedRow = 8 * ((kStep + 2 * kMaxBilateralRadius + 7) / 8);

struct Constants {
  uint8x16x4_t table;
  int16x8_t range_shift_right;   // -range_shift
  int16x8_t weight_shift_right;  // -weight_shift
  uint16x8_t zero_is_far;        // centres from here on put a 0 sample past the table
};

// Sums of 16 pixels, four lanes each: pixels 0-3, 4-7, 8-11, 12-15.
struct Sums {
  uint32x4_t weight[4];
  int32x4_t offset[4];
};

// The 16-bit weights (<= 32512) of one tap, for the caller to add up.
struct TapWeights {
  uint16x8_t lo, hi;
};

// One tap: 16 samples at p against the centres c0 (pixels 0-7) and c1 (8-15), spatial weight
// `space` in every lane; adds weight * (d - centre) into s.
template <bool kTestZero>
inline TapWeights tap(const std::uint16_t* p, uint16x8_t c0, uint16x8_t c1, uint8x16_t space, const Constants& k,
                      Sums& s) {
  const uint16x8_t d0 = vld1q_u16(p), d1 = vld1q_u16(p + 8);
  // (|d - c| + half) >> shift, exact (URSHL rounds in a wider intermediate), then saturated to a
  // byte: any index past 63 reads 0. Invalid samples get index 0xFFFF when they must be tested.
  uint16x8_t i0 = vrshlq_u16(vabdq_u16(d0, c0), k.range_shift_right);
  uint16x8_t i1 = vrshlq_u16(vabdq_u16(d1, c1), k.range_shift_right);
  if constexpr (kTestZero) {
    i0 = vorrq_u16(i0, vceqzq_u16(d0));
    i1 = vorrq_u16(i1, vceqzq_u16(d1));
  }
  const uint8x16_t w_range = vqtbl4q_u8(k.table, vqmovn_high_u16(vqmovn_u16(i0), i1));
  const uint16x8_t w0 = vshlq_u16(vmull_u8(vget_low_u8(w_range), vget_low_u8(space)), k.weight_shift_right);
  const uint16x8_t w1 = vshlq_u16(vmull_high_u8(w_range, space), k.weight_shift_right);
  const int16x8_t diff0 = vreinterpretq_s16_u16(vsubq_u16(d0, c0));
  const int16x8_t diff1 = vreinterpretq_s16_u16(vsubq_u16(d1, c1));
  s.offset[0] = vmlal_s16(s.offset[0], vget_low_s16(vreinterpretq_s16_u16(w0)), vget_low_s16(diff0));
  s.offset[1] = vmlal_high_s16(s.offset[1], vreinterpretq_s16_u16(w0), diff0);
  s.offset[2] = vmlal_s16(s.offset[2], vget_low_s16(vreinterpretq_s16_u16(w1)), vget_low_s16(diff1));
  s.offset[3] = vmlal_high_s16(s.offset[3], vreinterpretq_s16_u16(w1), diff1);
  return {w0, w1};
}

inline void add_weights(TapWeights w, Sums& s) {
  s.weight[0] = vaddw_u16(s.weight[0], vget_low_u16(w.lo));
  s.weight[1] = vaddw_high_u16(s.weight[1], w.lo);
  s.weight[2] = vaddw_u16(s.weight[2], vget_low_u16(w.hi));
  s.weight[3] = vaddw_high_u16(s.weight[3], w.hi);
}

// The 2r + 1 taps of one window row; row points at the step's first sample minus r. Two
// weights of at most 32512 add up in 16 bits before they are widened. kR = 0: any radius.
template <int kR, bool kTestZero>
inline void row_taps(const std::uint16_t* row, int r, uint16x8_t c0, uint16x8_t c1, const uint8x16_t* space,
                     const Constants& k, Sums& s) {
  if constexpr (kR > 0) {
    int du = 0;
    for (; du + 1 < 2 * kR + 1; du += 2) {
      const TapWeights a = tap<kTestZero>(row + du, c0, c1, space[du], k, s);
      const TapWeights b = tap<kTestZero>(row + du + 1, c0, c1, space[du + 1], k, s);
      add_weights({vaddq_u16(a.lo, b.lo), vaddq_u16(a.hi, b.hi)}, s);
    }
    add_weights(tap<kTestZero>(row + 2 * kR, c0, c1, space[2 * kR], k, s), s);
  } else {
    for (int du = 0; du <= 2 * r; ++du) add_weights(tap<kTestZero>(row + du, c0, c1, space[du], k, s), s);
  }
}

// centre + round(sum_wd / sum_w) for four lanes, 0 where the centre is invalid.
inline uint16x4_t finish4(uint16x4_t centre16, uint32x4_t weight_sum, int32x4_t weighted_offset_sum) {
  const float32x4_t magic = vdupq_n_f32(kRoundMagic);
  const int32x4_t centre = vreinterpretq_s32_u32(vmovl_u16(centre16));
  // An invalid centre may have no weight at all: divide by 1 there, the result is masked.
  const float32x4_t quotient =
      vdivq_f32(vcvtq_f32_s32(weighted_offset_sum), vcvtq_f32_u32(vmaxq_u32(weight_sum, vdupq_n_u32(1))));
  const int32x4_t q = vcvtq_s32_f32(vsubq_f32(vaddq_f32(quotient, magic), magic));
  int32x4_t result = vminq_s32(vmaxq_s32(vaddq_s32(centre, q), vdupq_n_s32(0)), vdupq_n_s32(65535));
  result = vbicq_s32(result, vreinterpretq_s32_u32(vceqzq_s32(centre)));
  return vmovn_u32(vreinterpretq_u32_s32(result));
}

// One step of 16 pixels at out: window rows j_lo..j_hi (those inside the image) of rows, each
// at its pointer plus offset (the step's first sample minus r).
template <int kR>
inline void step(const std::uint16_t* const* rows, std::ptrdiff_t offset, int j_lo, int j_hi, int r,
                 const std::uint16_t* centre, const uint8x16_t* space, const Constants& k, std::uint16_t* out) {
  Sums s;
  for (int q = 0; q < 4; ++q) {
    s.weight[q] = vdupq_n_u32(0);
    s.offset[q] = vdupq_n_s32(0);
  }
  const int side = 2 * r + 1;
  const uint16x8_t c0 = vld1q_u16(centre), c1 = vld1q_u16(centre + 8);
  // Valid centres nearer than zero_is_far would give a 0 sample a weight: test samples then.
  const uint16x8_t near = vorrq_u16(vandq_u16(vtstq_u16(c0, c0), vcltq_u16(c0, k.zero_is_far)),
                                    vandq_u16(vtstq_u16(c1, c1), vcltq_u16(c1, k.zero_is_far)));
  if (vmaxvq_u16(near) != 0) {
    for (int j = j_lo; j <= j_hi; ++j) row_taps<kR, true>(rows[j] + offset, r, c0, c1, space + j * side, k, s);
  } else {
    for (int j = j_lo; j <= j_hi; ++j) row_taps<kR, false>(rows[j] + offset, r, c0, c1, space + j * side, k, s);
  }
  vst1q_u16(out, vcombine_u16(finish4(vget_low_u16(c0), s.weight[0], s.offset[0]),
                              finish4(vget_high_u16(c0), s.weight[1], s.offset[1])));
  vst1q_u16(out + 8, vcombine_u16(finish4(vget_low_u16(c1), s.weight[2], s.offset[2]),
                                  finish4(vget_high_u16(c1), s.weight[3], s.offset[3])));
}

template <int kR>
void bilateral_rows(ImageView<const std::uint16_t> in, const BilateralU16Tables& t, const uint8x16_t* space,
                    const Constants& k, ImageView<std::uint16_t> out) {
  const int r = kR > 0 ? kR : t.radius;
  const int side = 2 * r + 1;
  const int w = in.width;
  const std::uint16_t* rows[kSide];
  const std::uint16_t* padded_rows[kSide];
  alignas(16) std::uint16_t padded[kSide][kPaddedRow];
  for (int j = 0; j < side; ++j) padded_rows[j] = padded[j];
  for (int y = 0; y < out.height; ++y) {
    // Window rows inside the image: j_lo..j_hi.
    const int j_lo = std::max(0, r - y), j_hi = std::min(side - 1, in.height - 1 - y + r);
    for (int j = j_lo; j <= j_hi; ++j) rows[j] = in.row(y - r + j);
    std::uint16_t* out_row = out.row(y);
    for (int x0 = 0; x0 < w; x0 += kStep) {
      const int x = std::min(x0, w - kStep);  // the last step may overlap the one before
      if (x - r >= 0 && x + kStep + r <= w) {
        step<kR>(rows, x - r, j_lo, j_hi, r, in.row(y) + x, space, k, out_row + x);
        continue;
      }
      // Columns [x - r, x + kStep + r), zeros outside [0, w).
      const int lo = std::max(0, x - r), hi = std::min(w, x + kStep + r);
      for (int j = j_lo; j <= j_hi; ++j) {
        for (int c = 0; c < kPaddedRow; c += 8) vst1q_u16(padded[j] + c, vdupq_n_u16(0));
        std::memcpy(padded[j] + (lo - (x - r)), rows[j] + lo,
                    static_cast<std::size_t>(hi - lo) * sizeof(std::uint16_t));
      }
      step<kR>(padded_rows, 0, j_lo, j_hi, r, in.row(y) + x, space, k, out_row + x);
    }
  }
}

}  // namespace

void bilateral_u16_neon(ImageView<const std::uint16_t> in, const BilateralU16Tables& t, ImageView<std::uint16_t> out) {
  if (in.width < kStep) {
    bilateral_u16_scalar(in, t, out);
    return;
  }
  const int r = t.radius;
  const int side = 2 * r + 1;
  // The spatial weights, each in every lane, for a multiply by vector.
  uint8x16_t space[kSide * kSide];
  for (int tap_index = 0; tap_index < side * side; ++tap_index)
    space[tap_index] = vdupq_n_u8(static_cast<std::uint8_t>(t.space[static_cast<std::size_t>(tap_index)]));
  Constants k;
  k.table = vld1q_u8_x4(t.range_u8.data());
  k.range_shift_right = vdupq_n_s16(static_cast<std::int16_t>(-t.range_shift));
  k.weight_shift_right = vdupq_n_s16(static_cast<std::int16_t>(-t.weight_shift));
  // The smallest centre c with (c + half) >> shift >= 64: a 0 sample then reads past the table.
  const int far = (kBilateralRangeLutSize << t.range_shift) - t.range_half;
  k.zero_is_far = vdupq_n_u16(static_cast<std::uint16_t>(std::min(far, 65535)));
  switch (r) {
    case 1: bilateral_rows<1>(in, t, space, k, out); break;
    case 2: bilateral_rows<2>(in, t, space, k, out); break;
    case 3: bilateral_rows<3>(in, t, space, k, out); break;
    case 4: bilateral_rows<4>(in, t, space, k, out); break;
    case 5: bilateral_rows<5>(in, t, space, k, out); break;
    default: bilateral_rows<0>(in, t, space, k, out); break;
  }
}

}  // namespace sf::pipe::detail
#endif
