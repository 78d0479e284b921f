// NEON bodies of reduce_depth_u16: 8 output pixels (16 input columns, two rows, split into even
// and odd columns by vld2) a step, for 2x2 blocks wholly inside the ROI; everything else, and
// other block factors, goes through reduce_u16_at. And of undistort_depth_u16: 8 pixels a step,
// their source offsets formed in vector lanes and each sample loaded straight into its lane.
#if defined(__aarch64__)
#include <arm_neon.h>

#include "pipeline/fixed/preprocess_u16.hpp"
#include "pipeline/kernels/undistort_shared.hpp"

namespace sf::pipe::detail {

namespace {

// All ones where min_mm <= d <= max_mm: d - min_mm wraps past span = max_mm - min_mm below
// min_mm (min_mm >= 1, so a 0 is out too).
inline uint16x8_t crop_mask(uint16x8_t d, uint16x8_t min_mm, uint16x8_t span) {
  return vcleq_u16(vsubq_u16(d, min_mm), span);
}

// The offset d - m where d is valid and within max_diff of m, else 0; |d - m| < 2^15 since
// both are at most kMaxFilteredDepthMm, so the int16 view of the uint16 difference is exact.
inline int16x8_t kept_offset(uint16x8_t d, uint16x8_t valid, uint16x8_t m, uint16x8_t max_diff, int16x8_t& neg_count) {
  const uint16x8_t keep = vandq_u16(valid, vcleq_u16(vabdq_u16(d, m), max_diff));
  neg_count = vaddq_s16(neg_count, vreinterpretq_s16_u16(keep));
  return vreinterpretq_s16_u16(vandq_u16(vsubq_u16(d, m), keep));
}

// 4 m + round(4 sum / count) for four lanes.
inline uint32x4_t mean4(uint16x4_t median, int32x4_t sum, int32x4_t count) {
  const float32x4_t magic = vdupq_n_f32(kRoundMagic);
  const float32x4_t quotient =
      vdivq_f32(vcvtq_f32_s32(vshlq_n_s32(sum, 2)), vcvtq_f32_s32(vmaxq_s32(count, vdupq_n_s32(1))));
  const int32x4_t rounded = vcvtq_s32_f32(vsubq_f32(vaddq_f32(quotient, magic), magic));
  return vreinterpretq_u32_s32(vaddq_s32(vreinterpretq_s32_u32(vshll_n_u16(median, 2)), rounded));
}

int reduce_row_2x2(const std::uint16_t* row0, const std::uint16_t* row1, int x_begin, int x_end,
                   const ReduceU16Params& p, std::uint16_t* out) {
  const uint16x8_t min_mm = vdupq_n_u16(p.min_mm);
  const uint16x8_t span = vdupq_n_u16(static_cast<std::uint16_t>(p.max_mm - p.min_mm));
  const uint16x8_t max_diff = vdupq_n_u16(static_cast<std::uint16_t>(std::min(p.max_diff_mm, 65535)));
  int x = x_begin;
  for (; x + 8 <= x_end; x += 8) {
    const uint16x8x2_t r0 = vld2q_u16(row0 + 2 * x);
    const uint16x8x2_t r1 = vld2q_u16(row1 + 2 * x);
    const uint16x8_t va = crop_mask(r0.val[0], min_mm, span), vb = crop_mask(r0.val[1], min_mm, span);
    const uint16x8_t vc = crop_mask(r1.val[0], min_mm, span), vd = crop_mask(r1.val[1], min_mm, span);
    const uint16x8_t a = vandq_u16(r0.val[0], va), b = vandq_u16(r0.val[1], vb);
    const uint16x8_t c = vandq_u16(r1.val[0], vc), d = vandq_u16(r1.val[1], vd);
    // Sorting network; invalid samples (0) sort first.
    const uint16x8_t lo1 = vminq_u16(a, b), hi1 = vmaxq_u16(a, b);
    const uint16x8_t lo2 = vminq_u16(c, d), hi2 = vmaxq_u16(c, d);
    const uint16x8_t s3 = vmaxq_u16(hi1, hi2);
    const uint16x8_t m1 = vmaxq_u16(lo1, lo2), m2 = vminq_u16(hi1, hi2);
    const uint16x8_t s1 = vminq_u16(m1, m2), s2 = vmaxq_u16(m1, m2);
    // Minus the valid samples: each mask is -1 where valid.
    const int16x8_t neg_n = vaddq_s16(vaddq_s16(vreinterpretq_s16_u16(va), vreinterpretq_s16_u16(vb)),
                                      vaddq_s16(vreinterpretq_s16_u16(vc), vreinterpretq_s16_u16(vd)));
    // Lower median of the n valid ones: s1 for n = 4, s3 for n = 1, else s2 (0 when n = 0).
    uint16x8_t median = vbslq_u16(vceqq_s16(neg_n, vdupq_n_s16(-4)), s1, s2);
    median = vbslq_u16(vceqq_s16(neg_n, vdupq_n_s16(-1)), s3, median);
    int16x8_t neg_count = vdupq_n_s16(0);
    const int16x8_t oa = kept_offset(a, va, median, max_diff, neg_count);
    const int16x8_t ob = kept_offset(b, vb, median, max_diff, neg_count);
    const int16x8_t oc = kept_offset(c, vc, median, max_diff, neg_count);
    const int16x8_t od = kept_offset(d, vd, median, max_diff, neg_count);
    // Offsets summed in int32: four of up to 2^14 each could pass int16.
    const int32x4_t sum_lo =
        vaddq_s32(vaddl_s16(vget_low_s16(oa), vget_low_s16(ob)), vaddl_s16(vget_low_s16(oc), vget_low_s16(od)));
    const int32x4_t sum_hi = vaddq_s32(vaddl_high_s16(oa, ob), vaddl_high_s16(oc, od));
    const int32x4_t count_lo = vnegq_s32(vmovl_s16(vget_low_s16(neg_count)));
    const int32x4_t count_hi = vnegq_s32(vmovl_high_s16(neg_count));
    const uint32x4_t q_lo = mean4(vget_low_u16(median), sum_lo, count_lo);
    const uint32x4_t q_hi = mean4(vget_high_u16(median), sum_hi, count_hi);
    vst1q_u16(out + x, vcombine_u16(vmovn_u32(q_lo), vmovn_u32(q_hi)));
  }
  return x;
}

}  // namespace

void undistort_depth_neon(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm) {
  static_assert(sizeof(SourcePixel) == 2 * sizeof(std::int16_t));
  const std::uint16_t* in = in_mm.data;
  const int32x4_t stride = vdupq_n_s32(in_mm.stride);
  for (int y = 0; y < out_mm.height; ++y) {
    const SourcePixel* m = map.row(y);
    std::uint16_t* out = out_mm.row(y);
    int x = 0;
    for (; x + 8 <= out_mm.width; x += 8) {
      const int16x8x2_t source = vld2q_s16(reinterpret_cast<const std::int16_t*>(m + x));  // the x's, the y's
      const uint16x8_t none = vcltzq_s16(source.val[0]);
      // A pixel without a source reads in[0], and is zeroed after.
      const int16x8_t sx = vbicq_s16(source.val[0], vreinterpretq_s16_u16(none));
      const int16x8_t sy = vbicq_s16(source.val[1], vreinterpretq_s16_u16(none));
      const int32x4_t lo = vmlaq_s32(vmovl_s16(vget_low_s16(sx)), vmovl_s16(vget_low_s16(sy)), stride);
      const int32x4_t hi = vmlaq_s32(vmovl_high_s16(sx), vmovl_high_s16(sy), stride);
      uint16x8_t d = vdupq_n_u16(0);
      d = vld1q_lane_u16(in + vgetq_lane_s32(lo, 0), d, 0);
      d = vld1q_lane_u16(in + vgetq_lane_s32(lo, 1), d, 1);
      d = vld1q_lane_u16(in + vgetq_lane_s32(lo, 2), d, 2);
      d = vld1q_lane_u16(in + vgetq_lane_s32(lo, 3), d, 3);
      d = vld1q_lane_u16(in + vgetq_lane_s32(hi, 0), d, 4);
      d = vld1q_lane_u16(in + vgetq_lane_s32(hi, 1), d, 5);
      d = vld1q_lane_u16(in + vgetq_lane_s32(hi, 2), d, 6);
      d = vld1q_lane_u16(in + vgetq_lane_s32(hi, 3), d, 7);
      vst1q_u16(out + x, vbicq_u16(d, none));
    }
    for (; x < out_mm.width; ++x) out[x] = undistort_at(in_mm, map, x, y);
  }
}

void reduce_depth_u16_neon(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q) {
  if (p.factor_x != 2 || p.factor_y != 2) {
    reduce_depth_u16_scalar(in_mm, p, out_q);
    return;
  }
  const int xa = std::min(out_q.width, (std::max(p.x_begin, 0) + 1) / 2);
  const int xb = std::max(xa, std::min(out_q.width, p.x_end / 2));
  for (int y = 0; y < out_q.height; ++y) {
    std::uint16_t* out = out_q.row(y);
    const bool rows_inside = 2 * y >= p.y_begin && 2 * y + 2 <= p.y_end;
    int x_done = 0;
    if (rows_inside) {
      for (int x = 0; x < xa; ++x) out[x] = reduce_u16_at(in_mm, x, y, p);
      x_done = reduce_row_2x2(in_mm.row(2 * y), in_mm.row(2 * y + 1), xa, xb, p, out);
    }
    for (int x = x_done; x < out_q.width; ++x) out[x] = reduce_u16_at(in_mm, x, y, p);
  }
}

}  // namespace sf::pipe::detail
#endif
