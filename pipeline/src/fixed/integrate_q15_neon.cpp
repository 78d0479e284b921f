// The NEON brick body of tsdf_integrate_q15: each brick row (8 voxels) as two 4-lane float
// halves, fused as 8 int16 lanes. Compiled only for aarch64, where NEON is always present.
#if defined(__aarch64__)

#include <arm_neon.h>

#include "integrate_q15_row.hpp"

namespace sf::pipe::fixed_detail {
namespace {

// Lanes i..i+3 up to the new raw sample; ok is all ones where the voxel is updated.
// Same operations, in the same order, as integrate_voxel_q15 (vmulq then vaddq, never vfmaq).
void sample4(const IntegrateRowParams& p, int i, float x0, float y0, float z0, uint32x4_t& ok, int32x4_t& fresh) {
  const float32x4_t x = vaddq_f32(vdupq_n_f32(x0), vld1q_f32(p.lane_x + i));
  const float32x4_t y = vaddq_f32(vdupq_n_f32(y0), vld1q_f32(p.lane_y + i));
  const float32x4_t z = vaddq_f32(vdupq_n_f32(z0), vld1q_f32(p.lane_z + i));
  ok = vcgtq_f32(z, vdupq_n_f32(0.0f));
  const float32x4_t inv_z = vdivq_f32(vdupq_n_f32(1.0f), z);
  const float32x4_t uf = vaddq_f32(vmulq_f32(vmulq_n_f32(x, p.fx), inv_z), vdupq_n_f32(p.cx));
  const float32x4_t vf = vaddq_f32(vmulq_f32(vmulq_n_f32(y, p.fy), inv_z), vdupq_n_f32(p.cy));
  const float32x4_t minus_half = vdupq_n_f32(-0.5f);
  ok = vandq_u32(ok, vcgtq_f32(uf, minus_half));
  ok = vandq_u32(ok, vcgtq_f32(vf, minus_half));
  ok = vandq_u32(ok, vcltq_f32(uf, vdupq_n_f32(p.u_limit)));
  ok = vandq_u32(ok, vcltq_f32(vf, vdupq_n_f32(p.v_limit)));
  fresh = vdupq_n_s32(0);
  if (vmaxvq_u32(ok) == 0) return;
  const float32x4_t half = vdupq_n_f32(0.5f);
  const int32x4_t u = vcvtq_s32_f32(vaddq_f32(uf, half));  // truncation, like the scalar cast
  const int32x4_t v = vcvtq_s32_f32(vaddq_f32(vf, half));
  // Lanes outside the image read pixel 0 (no branch per lane); their depth is masked off below.
  const int32x4_t pixel = vandq_s32(vmlaq_n_s32(u, v, p.stride), vreinterpretq_s32_u32(ok));
  int32_t pixel_of[4];
  vst1q_s32(pixel_of, pixel);
  int32_t depth_of[4];
  for (int k = 0; k < 4; ++k) depth_of[k] = p.depth[pixel_of[k]];
  const int32x4_t d = vld1q_s32(depth_of);
  ok = vandq_u32(ok, vandq_u32(vcgeq_s32(d, vdupq_n_s32(p.min_unit)), vcleq_s32(d, vdupq_n_s32(p.max_unit))));
  const float32x4_t xx = vmulq_f32(x, x);
  const float32x4_t yy = vmulq_f32(y, y);
  const float32x4_t zz = vmulq_f32(z, z);
  const float32x4_t ray_scale = vmulq_f32(vsqrtq_f32(vaddq_f32(vaddq_f32(xx, yy), zz)), inv_z);
  const float32x4_t depth_m = vmulq_f32(vcvtq_f32_s32(d), vdupq_n_f32(p.metres_per_unit));
  const float32x4_t sdf_m = vmulq_f32(vsubq_f32(depth_m, z), ray_scale);
  ok = vandq_u32(ok, vcgeq_f32(sdf_m, vdupq_n_f32(-p.truncation_m)));
  const float32x4_t scaled = vminq_f32(vmulq_f32(sdf_m, vdupq_n_f32(p.raw_per_m)), vdupq_n_f32(32767.0f));
  fresh = vmaxq_s32(vcvtnq_s32_f32(scaled), vdupq_n_s32(-32767));  // round to nearest even
}

// One row of 8 voxels starting at camera-frame (x0, y0, z0).
inline void integrate_row_neon(const IntegrateRowParams& p, float x0, float y0, float z0, std::int16_t* sdf,
                               std::uint8_t* weight) {
  uint32x4_t ok_lo, ok_hi;
  int32x4_t fresh_lo, fresh_hi;
  sample4(p, 0, x0, y0, z0, ok_lo, fresh_lo);
  sample4(p, 4, x0, y0, z0, ok_hi, fresh_hi);
  const uint16x8_t ok = vcombine_u16(vmovn_u32(ok_lo), vmovn_u32(ok_hi));
  if (vmaxvq_u16(ok) == 0) return;
  const int16x8_t fresh = vcombine_s16(vqmovn_s32(fresh_lo), vqmovn_s32(fresh_hi));
  const uint8x8_t w8 = vld1_u8(weight);
  const uint16x8_t w16 = vmovl_u8(w8);
  const uint32x4_t w_lo = vaddq_u32(vmovl_u16(vget_low_u16(w16)), vdupq_n_u32(1));
  const uint32x4_t w_hi = vaddq_u32(vmovl_u16(vget_high_u16(w16)), vdupq_n_u32(1));
  const float32x4_t k32768 = vdupq_n_f32(32768.0f);
  const int32x4_t a_lo = vcvtnq_s32_f32(vdivq_f32(k32768, vcvtq_f32_u32(w_lo)));
  const int32x4_t a_hi = vcvtnq_s32_f32(vdivq_f32(k32768, vcvtq_f32_u32(w_hi)));
  const int16x8_t a = vcombine_s16(vqmovn_s32(a_lo), vqmovn_s32(a_hi));  // 32768 -> 32767, unused
  const int16x8_t b = vsubq_s16(vdupq_n_s16(-32768), a);                 // 32768 - a for w >= 1
  const int16x8_t old = vld1q_s16(sdf);
  int16x8_t fused = vqaddq_s16(vqrdmulhq_s16(old, b), vqrdmulhq_s16(fresh, a));
  fused = vmaxq_s16(vminq_s16(fused, vdupq_n_s16(32767)), vdupq_n_s16(-32767));
  fused = vbslq_s16(vceqq_u16(w16, vdupq_n_u16(0)), fresh, fused);
  const uint16x8_t w_next =
      vminq_u16(vaddq_u16(w16, vdupq_n_u16(1)), vdupq_n_u16(static_cast<std::uint16_t>(p.max_weight)));
  vst1q_s16(sdf, vbslq_s16(ok, fused, old));
  vst1_u8(weight, vmovn_u16(vbslq_u16(ok, w_next, w16)));
}

struct NeonRow {
  const IntegrateRowParams& p;
  void operator()(float x0, float y0, float z0, int count, std::int16_t* sdf, std::uint8_t* weight) const {
    if (count == kRowMax) integrate_row_neon(p, x0, y0, z0, sdf, weight);
    else  // a row cut by the volume's border
      integrate_row_scalar(p, x0, y0, z0, count, sdf, weight);
  }
};

}  // namespace

bool integrate_brick_neon(const IntegrateRowParams& p, const BrickRows& b) { return for_each_row(b, NeonRow{p}); }

}  // namespace sf::pipe::fixed_detail

#endif
