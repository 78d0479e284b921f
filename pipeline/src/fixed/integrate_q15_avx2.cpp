// The AVX2 brick body of tsdf_integrate_q15: each brick row (8 voxels) as 8 float lanes, fused
// as 8 int16 lanes, with the frame's constants broadcast once per brick. Compiled for every
// x86-64 build, with target attributes, so the binary still runs on a CPU without AVX2 (the
// dispatcher only calls it where simd_path_available says so).
#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>

#include "integrate_q15_row.hpp"

namespace sf::pipe::fixed_detail {
namespace {

// The row body's per-frame constants, broadcast once per brick (kept in locals: the row's
// uint8 weight stores could alias IntegrateRowParams, so the compiler would reload its fields).
struct Avx2Constants {
  __m256 lane_x, lane_y, lane_z, fx, fy, cx, cy, u_limit, v_limit, metres_per_unit, minus_truncation, raw_per_m;
  __m256i stride, min_unit, max_unit;
  __m128i max_weight;
};

__attribute__((target("avx2,fma"))) void load_constants(const IntegrateRowParams& p, Avx2Constants& k) {
  k.lane_x = _mm256_loadu_ps(p.lane_x);
  k.lane_y = _mm256_loadu_ps(p.lane_y);
  k.lane_z = _mm256_loadu_ps(p.lane_z);
  k.fx = _mm256_set1_ps(p.fx);
  k.fy = _mm256_set1_ps(p.fy);
  k.cx = _mm256_set1_ps(p.cx);
  k.cy = _mm256_set1_ps(p.cy);
  k.u_limit = _mm256_set1_ps(p.u_limit);
  k.v_limit = _mm256_set1_ps(p.v_limit);
  k.metres_per_unit = _mm256_set1_ps(p.metres_per_unit);
  k.minus_truncation = _mm256_set1_ps(-p.truncation_m);
  k.raw_per_m = _mm256_set1_ps(p.raw_per_m);
  k.stride = _mm256_set1_epi32(p.stride);
  k.min_unit = _mm256_set1_epi32(p.min_unit);
  k.max_unit = _mm256_set1_epi32(p.max_unit);
  k.max_weight = _mm_set1_epi16(static_cast<short>(p.max_weight));
}

// One row of 8 voxels starting at camera-frame (x0, y0, z0).
__attribute__((target("avx2,fma"))) inline void integrate_row_avx2(const IntegrateRowParams& p, const Avx2Constants& k,
                                                                   float x0, float y0, float z0, std::int16_t* sdf,
                                                                   std::uint8_t* weight) {
  // Same operations, in the same order, as integrate_voxel_q15 (no FMA: _mm256_mul_ps then add).
  const __m256 x = _mm256_add_ps(_mm256_set1_ps(x0), k.lane_x);
  const __m256 y = _mm256_add_ps(_mm256_set1_ps(y0), k.lane_y);
  const __m256 z = _mm256_add_ps(_mm256_set1_ps(z0), k.lane_z);
  const __m256 zero = _mm256_setzero_ps();
  __m256 ok = _mm256_cmp_ps(z, zero, _CMP_GT_OQ);
  const __m256 inv_z = _mm256_div_ps(_mm256_set1_ps(1.0f), z);
  const __m256 uf = _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(x, k.fx), inv_z), k.cx);
  const __m256 vf = _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(y, k.fy), inv_z), k.cy);
  const __m256 minus_half = _mm256_set1_ps(-0.5f);
  ok = _mm256_and_ps(ok, _mm256_cmp_ps(uf, minus_half, _CMP_GT_OQ));
  ok = _mm256_and_ps(ok, _mm256_cmp_ps(vf, minus_half, _CMP_GT_OQ));
  ok = _mm256_and_ps(ok, _mm256_cmp_ps(uf, k.u_limit, _CMP_LT_OQ));
  ok = _mm256_and_ps(ok, _mm256_cmp_ps(vf, k.v_limit, _CMP_LT_OQ));
  int lanes = _mm256_movemask_ps(ok);
  if (lanes == 0) return;
  const __m256 half = _mm256_set1_ps(0.5f);
  const __m256i u = _mm256_cvttps_epi32(_mm256_add_ps(uf, half));
  const __m256i v = _mm256_cvttps_epi32(_mm256_add_ps(vf, half));
  // Lanes outside the image read pixel 0 (no branch per lane); their depth is masked off below.
  const __m256i pixel = _mm256_and_si256(_mm256_add_epi32(_mm256_mullo_epi32(v, k.stride), u), _mm256_castps_si256(ok));
  alignas(32) std::int32_t pixel_of[8];
  alignas(32) std::int32_t depth_of[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(pixel_of), pixel);
  for (int i = 0; i < 8; ++i) depth_of[i] = p.depth[pixel_of[i]];
  const __m256i d = _mm256_load_si256(reinterpret_cast<const __m256i*>(depth_of));
  __m256i dok = _mm256_andnot_si256(_mm256_cmpgt_epi32(k.min_unit, d),
                                    _mm256_xor_si256(_mm256_cmpgt_epi32(d, k.max_unit), _mm256_set1_epi32(-1)));
  ok = _mm256_and_ps(ok, _mm256_castsi256_ps(dok));
  const __m256 xx = _mm256_mul_ps(x, x);
  const __m256 yy = _mm256_mul_ps(y, y);
  const __m256 zz = _mm256_mul_ps(z, z);
  const __m256 ray_scale = _mm256_mul_ps(_mm256_sqrt_ps(_mm256_add_ps(_mm256_add_ps(xx, yy), zz)), inv_z);
  const __m256 depth_m = _mm256_mul_ps(_mm256_cvtepi32_ps(d), k.metres_per_unit);
  const __m256 sdf_m = _mm256_mul_ps(_mm256_sub_ps(depth_m, z), ray_scale);
  ok = _mm256_and_ps(ok, _mm256_cmp_ps(sdf_m, k.minus_truncation, _CMP_GE_OQ));
  lanes = _mm256_movemask_ps(ok);
  if (lanes == 0) return;
  const __m256 scaled = _mm256_min_ps(_mm256_mul_ps(sdf_m, k.raw_per_m), _mm256_set1_ps(32767.0f));
  const __m256i new32 = _mm256_max_epi32(_mm256_cvtps_epi32(scaled), _mm256_set1_epi32(-32767));  // RNE

  // Fusion in 8 int16 lanes.
  const __m128i w8 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(weight));
  const __m256i w32 = _mm256_cvtepu8_epi32(w8);
  const __m256 a_f =
      _mm256_div_ps(_mm256_set1_ps(32768.0f), _mm256_cvtepi32_ps(_mm256_add_epi32(w32, _mm256_set1_epi32(1))));
  const __m256i a32 = _mm256_cvtps_epi32(a_f);
  const __m128i a =
      _mm_packs_epi32(_mm256_castsi256_si128(a32), _mm256_extracti128_si256(a32, 1));  // 32768 -> 32767, unused
  const __m128i b = _mm_sub_epi16(_mm_set1_epi16(-32768), a);                          // 32768 - a, as int16 for w >= 1
  const __m128i fresh = _mm_packs_epi32(_mm256_castsi256_si128(new32), _mm256_extracti128_si256(new32, 1));
  const __m128i old = _mm_loadu_si128(reinterpret_cast<const __m128i*>(sdf));
  __m128i fused = _mm_adds_epi16(_mm_mulhrs_epi16(old, b), _mm_mulhrs_epi16(fresh, a));
  fused = _mm_max_epi16(_mm_min_epi16(fused, _mm_set1_epi16(32767)), _mm_set1_epi16(-32767));
  const __m128i w16 = _mm_cvtepu8_epi16(w8);
  const __m128i first = _mm_cmpeq_epi16(w16, _mm_setzero_si128());
  fused = _mm_blendv_epi8(fused, fresh, first);
  const __m128i w_next = _mm_min_epi16(_mm_add_epi16(w16, _mm_set1_epi16(1)), k.max_weight);
  const __m256i ok32 = _mm256_castps_si256(ok);
  const __m128i ok16 = _mm_packs_epi32(_mm256_castsi256_si128(ok32), _mm256_extracti128_si256(ok32, 1));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(sdf), _mm_blendv_epi8(old, fused, ok16));
  const __m128i w_out = _mm_blendv_epi8(w16, w_next, ok16);
  _mm_storel_epi64(reinterpret_cast<__m128i*>(weight), _mm_packus_epi16(w_out, w_out));
}

struct Avx2Row {
  const IntegrateRowParams& p;
  const Avx2Constants& k;
  __attribute__((target("avx2,fma"))) void operator()(float x0, float y0, float z0, int count, std::int16_t* sdf,
                                                      std::uint8_t* weight) const {
    if (count == kRowMax) integrate_row_avx2(p, k, x0, y0, z0, sdf, weight);
    else  // a row cut by the volume's border
      integrate_row_scalar(p, x0, y0, z0, count, sdf, weight);
  }
};

}  // namespace

__attribute__((target("avx2,fma"))) bool integrate_brick_avx2(const IntegrateRowParams& p, const BrickRows& b) {
  Avx2Constants k;
  load_constants(p, k);
  return for_each_row(b, Avx2Row{p, k});
}

}  // namespace sf::pipe::fixed_detail

#endif
