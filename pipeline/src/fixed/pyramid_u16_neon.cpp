// NEON body of pyr_down_u16: 8 coarse pixels (16 fine columns split by vld2, two rows) a step;
// row tails go through pyr_down_u16_at.
#if defined(__aarch64__)
#include <arm_neon.h>

#include "pipeline/fixed/preprocess_u16_shared.hpp"
#include "pipeline/fixed/pyramid_u16.hpp"

namespace sf::pipe::detail {

namespace {

// Sum of kept offsets and their count (as -1 each), four lanes, offsets widened to int32.
inline void keep4(uint16x4_t d, uint16x4_t centre, uint16x4_t max_diff, int32x4_t& sum, int32x4_t& neg_count) {
  const uint16x4_t keep = vand_u16(vtst_u16(d, d), vcle_u16(vabd_u16(d, centre), max_diff));
  const int32x4_t keep32 = vmovl_s16(vreinterpret_s16_u16(keep));
  sum = vaddq_s32(sum, vandq_s32(vreinterpretq_s32_u32(vsubl_u16(d, centre)), keep32));
  neg_count = vaddq_s32(neg_count, keep32);
}

inline uint16x4_t mean4(uint16x4_t centre, int32x4_t sum, int32x4_t neg_count) {
  const float32x4_t magic = vdupq_n_f32(kRoundMagic);
  const int32x4_t count = vmaxq_s32(vnegq_s32(neg_count), vdupq_n_s32(1));
  const float32x4_t quotient = vdivq_f32(vcvtq_f32_s32(sum), vcvtq_f32_s32(count));
  const int32x4_t q = vcvtq_s32_f32(vsubq_f32(vaddq_f32(quotient, magic), magic));
  const int32x4_t c = vreinterpretq_s32_u32(vmovl_u16(centre));
  const int32x4_t result = vbicq_s32(vaddq_s32(c, q), vreinterpretq_s32_u32(vceqq_s32(c, vdupq_n_s32(0))));
  return vmovn_u32(vreinterpretq_u32_s32(result));
}

int pyr_down_row_neon(const std::uint16_t* row0, const std::uint16_t* row1, int width, std::int32_t max_diff,
                      std::uint16_t* out) {
  const uint16x4_t limit = vdup_n_u16(static_cast<std::uint16_t>(std::min<std::int32_t>(max_diff, 65535)));
  int x = 0;
  for (; x + 8 <= width; x += 8) {
    const uint16x8x2_t r0 = vld2q_u16(row0 + 2 * x);
    const uint16x8x2_t r1 = vld2q_u16(row1 + 2 * x);
    const uint16x8_t samples[4] = {r0.val[0], r0.val[1], r1.val[0], r1.val[1]};
    const uint16x8_t centre = r0.val[0];
    int32x4_t sum_lo = vdupq_n_s32(0), sum_hi = sum_lo, neg_lo = sum_lo, neg_hi = sum_lo;
    for (const uint16x8_t& s : samples) {
      keep4(vget_low_u16(s), vget_low_u16(centre), limit, sum_lo, neg_lo);
      keep4(vget_high_u16(s), vget_high_u16(centre), limit, sum_hi, neg_hi);
    }
    vst1q_u16(out + x,
              vcombine_u16(mean4(vget_low_u16(centre), sum_lo, neg_lo), mean4(vget_high_u16(centre), sum_hi, neg_hi)));
  }
  return x;
}

}  // namespace

void pyr_down_u16_neon(ImageView<const std::uint16_t> fine, std::int32_t max_diff, ImageView<std::uint16_t> coarse) {
  for (int y = 0; y < coarse.height; ++y) {
    std::uint16_t* out = coarse.row(y);
    const int x_done = pyr_down_row_neon(fine.row(2 * y), fine.row(2 * y + 1), coarse.width, max_diff, out);
    for (int x = x_done; x < coarse.width; ++x) out[x] = pyr_down_u16_at(fine, x, y, max_diff);
  }
}

}  // namespace sf::pipe::detail
#endif
