// AVX2 and SSE4.1 bodies of icp_reduce_f32: 8 (4) points at a time, the tail by the scalar
// body. Compiled with target attributes, so the binary still runs on an x86-64 without them.
// The correspondence search uses plain multiplies and adds in the reference's order (no FMA),
// so it accepts exactly the points the scalar body does; the reduction uses FMA (bounded).
#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>

#include "fixed/icp_fast_paths.hpp"

namespace sf::pipe::icp_fast {

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "model maps: points are three packed floats");

namespace {

// --- AVX2 ------------------------------------------------------------------------------------

#define SF_AVX2 __attribute__((target("avx2,fma")))

struct Avx2Sums {
  __m256 AtA[21];
  __m256 Atb[6];
  __m256 residual_sq;
  __m256 weight_sum;
};

SF_AVX2 inline __m256 sum3(__m256 p0, __m256 p1, __m256 p2) { return _mm256_add_ps(p0, _mm256_add_ps(p1, p2)); }

// Row r of a row-major 3x3 times (x, y, z), as the scalar body rounds it.
SF_AVX2 inline __m256 row_dot(const float* M, int r, __m256 x, __m256 y, __m256 z) {
  return sum3(_mm256_mul_ps(_mm256_set1_ps(M[3 * r]), x), _mm256_mul_ps(_mm256_set1_ps(M[3 * r + 1]), y),
              _mm256_mul_ps(_mm256_set1_ps(M[3 * r + 2]), z));
}

// A function, not a lambda: clang does not give a lambda its enclosing function's target.
SF_AVX2 inline void flush_lanes(__m256& a, double& out) {
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, a);
  for (float lane : lanes) out += static_cast<double>(lane);
  a = _mm256_setzero_ps();
}

SF_AVX2 void flush_avx2(Avx2Sums& acc, IcpSums& total) {
  for (int k = 0; k < 21; ++k) flush_lanes(acc.AtA[k], total.AtA[k]);
  for (int k = 0; k < 6; ++k) flush_lanes(acc.Atb[k], total.Atb[k]);
  flush_lanes(acc.residual_sq, total.residual_sq);
  flush_lanes(acc.weight_sum, total.weight_sum);
}

// The model pixels idx (8 lanes) as SoA: two 16-byte loads a pixel (x, y, z and the next
// pixel's x), transposed. Reads 4 bytes past pixel idx, so never for the last pixel of a map.
SF_AVX2 inline void load3(const float* base, const int* at, __m256& x, __m256& y, __m256& z) {
  __m256 r[4];
  for (int j = 0; j < 4; ++j)
    r[j] = _mm256_set_m128(_mm_loadu_ps(base + 3 * at[j + 4]), _mm_loadu_ps(base + 3 * at[j]));
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  x = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
  y = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
  z = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
}

SF_AVX2 inline void load_pixels(const float* vertices, const float* normals, __m256i idx, __m256& mx, __m256& my,
                                __m256& mz, __m256& nx, __m256& ny, __m256& nz) {
  alignas(32) int at[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(at), idx);
  load3(vertices, at, mx, my, mz);
  load3(normals, at, nx, ny, nz);
}

// The same with gathers, safe for every pixel.
SF_AVX2 inline void gather_pixels(const float* vertices, const float* normals, __m256i idx, __m256& mx, __m256& my,
                                  __m256& mz, __m256& nx, __m256& ny, __m256& nz) {
  const __m256i i0 = _mm256_add_epi32(idx, _mm256_add_epi32(idx, idx));  // 3 floats a pixel
  const __m256i i1 = _mm256_add_epi32(i0, _mm256_set1_epi32(1));
  const __m256i i2 = _mm256_add_epi32(i0, _mm256_set1_epi32(2));
  mx = _mm256_i32gather_ps(vertices, i0, 4);
  my = _mm256_i32gather_ps(vertices, i1, 4);
  mz = _mm256_i32gather_ps(vertices, i2, 4);
  nx = _mm256_i32gather_ps(normals, i0, 4);
  ny = _mm256_i32gather_ps(normals, i1, 4);
  nz = _mm256_i32gather_ps(normals, i2, 4);
}

template <bool kNormalEquations>
SF_AVX2 IcpSums reduce_avx2_impl(const IcpPoints& pts, const IcpModelView& model, const IcpStep& s) {
  IcpSums total;
  int inliers = 0;
  const float* const px = pts.vx;
  const float* const py = pts.vy;
  const float* const pz = pts.vz;
  const float* const pnx = pts.nx;
  const float* const pny = pts.ny;
  const float* const pnz = pts.nz;
  const float* const pw = pts.w;
  Avx2Sums acc;
  for (auto& a : acc.AtA) a = _mm256_setzero_ps();
  for (auto& a : acc.Atb) a = _mm256_setzero_ps();
  acc.residual_sq = _mm256_setzero_ps();
  acc.weight_sum = _mm256_setzero_ps();
  int terms = 0;
  const int full = pts.count - pts.count % 8;
  // Eigen::Vector3f is three packed floats; no element is touched for an empty map (nullptr).
  const float* vertices = reinterpret_cast<const float*>(model.vertices);
  const float* normals = reinterpret_cast<const float*>(model.normals);
  const __m256i width = _mm256_set1_epi32(model.width);
  const __m256i last = _mm256_set1_epi32(model.width * model.height - 1);
  const __m256 zero = _mm256_setzero_ps();
  const __m256 minus_half = _mm256_set1_ps(-0.5f);
  for (int i = 0; i < full; i += 8) {
    const __m256 cx = _mm256_loadu_ps(px + i), cy = _mm256_loadu_ps(py + i), cz = _mm256_loadu_ps(pz + i);
    const __m256 vx = _mm256_add_ps(row_dot(s.R, 0, cx, cy, cz), _mm256_set1_ps(s.t[0]));
    const __m256 vy = _mm256_add_ps(row_dot(s.R, 1, cx, cy, cz), _mm256_set1_ps(s.t[1]));
    const __m256 vz = _mm256_add_ps(row_dot(s.R, 2, cx, cy, cz), _mm256_set1_ps(s.t[2]));
    const __m256 qx = _mm256_add_ps(row_dot(s.Rm, 0, vx, vy, vz), _mm256_set1_ps(s.tm[0]));
    const __m256 qy = _mm256_add_ps(row_dot(s.Rm, 1, vx, vy, vz), _mm256_set1_ps(s.tm[1]));
    const __m256 qz = _mm256_add_ps(row_dot(s.Rm, 2, vx, vy, vz), _mm256_set1_ps(s.tm[2]));
    const __m256 u = _mm256_add_ps(_mm256_div_ps(_mm256_mul_ps(qx, _mm256_set1_ps(s.fx)), qz), _mm256_set1_ps(s.cx));
    const __m256 v = _mm256_add_ps(_mm256_div_ps(_mm256_mul_ps(qy, _mm256_set1_ps(s.fy)), qz), _mm256_set1_ps(s.cy));
    __m256 mask = _mm256_cmp_ps(qz, zero, _CMP_GT_OQ);
    mask = _mm256_and_ps(mask, _mm256_cmp_ps(u, minus_half, _CMP_GT_OQ));
    mask = _mm256_and_ps(mask, _mm256_cmp_ps(v, minus_half, _CMP_GT_OQ));
    mask = _mm256_and_ps(mask, _mm256_cmp_ps(u, _mm256_set1_ps(s.u_limit), _CMP_LT_OQ));
    mask = _mm256_and_ps(mask, _mm256_cmp_ps(v, _mm256_set1_ps(s.v_limit), _CMP_LT_OQ));
    if (_mm256_movemask_ps(mask) == 0) continue;
    const __m256 bias = _mm256_set1_ps(kRoundBias);
    const __m256i ui = _mm256_cvttps_epi32(_mm256_add_ps(u, bias));
    const __m256i vi = _mm256_cvttps_epi32(_mm256_add_ps(v, bias));
    // Lanes off the map read pixel 0 (always there) and are masked out anyway.
    __m256i idx = _mm256_add_epi32(_mm256_mullo_epi32(vi, width), ui);
    idx = _mm256_and_si256(idx, _mm256_castps_si256(mask));
    __m256 mx, my, mz, nmx, nmy, nmz;
    if (_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(idx, last))) == 0) {
      load_pixels(vertices, normals, idx, mx, my, mz, nmx, nmy, nmz);
    } else {
      gather_pixels(vertices, normals, idx, mx, my, mz, nmx, nmy, nmz);
    }
    mask = _mm256_and_ps(mask, _mm256_cmp_ps(mx, mx, _CMP_ORD_Q));
    mask = _mm256_and_ps(mask, _mm256_cmp_ps(nmx, nmx, _CMP_ORD_Q));
    const __m256 dx = _mm256_sub_ps(mx, vx), dy = _mm256_sub_ps(my, vy), dz = _mm256_sub_ps(mz, vz);
    const __m256 dist_sq = sum3(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy), _mm256_mul_ps(dz, dz));
    mask = _mm256_and_ps(mask, _mm256_cmp_ps(dist_sq, _mm256_set1_ps(s.max_distance_sq), _CMP_NGT_UQ));
    const __m256 lx = _mm256_loadu_ps(pnx + i), ly = _mm256_loadu_ps(pny + i), lz = _mm256_loadu_ps(pnz + i);
    const __m256 rx = row_dot(s.R, 0, lx, ly, lz), ry = row_dot(s.R, 1, lx, ly, lz), rz = row_dot(s.R, 2, lx, ly, lz);
    const __m256 cos = sum3(_mm256_mul_ps(rx, nmx), _mm256_mul_ps(ry, nmy), _mm256_mul_ps(rz, nmz));
    mask = _mm256_and_ps(mask, _mm256_cmp_ps(cos, _mm256_set1_ps(s.min_normal_cos), _CMP_NLT_UQ));
    const int bits = _mm256_movemask_ps(mask);
    if (bits == 0) continue;
    inliers += __builtin_popcount(static_cast<unsigned>(bits));
    const __m256 r = _mm256_and_ps(mask, sum3(_mm256_mul_ps(nmx, dx), _mm256_mul_ps(nmy, dy), _mm256_mul_ps(nmz, dz)));
    acc.residual_sq = _mm256_fmadd_ps(r, r, acc.residual_sq);
    if constexpr (kNormalEquations) {
      const __m256 w = _mm256_and_ps(mask, _mm256_loadu_ps(pw + i));
      __m256 a[6];
      a[0] = _mm256_and_ps(mask, _mm256_sub_ps(_mm256_mul_ps(vy, nmz), _mm256_mul_ps(vz, nmy)));
      a[1] = _mm256_and_ps(mask, _mm256_sub_ps(_mm256_mul_ps(vz, nmx), _mm256_mul_ps(vx, nmz)));
      a[2] = _mm256_and_ps(mask, _mm256_sub_ps(_mm256_mul_ps(vx, nmy), _mm256_mul_ps(vy, nmx)));
      a[3] = _mm256_and_ps(mask, nmx);
      a[4] = _mm256_and_ps(mask, nmy);
      a[5] = _mm256_and_ps(mask, nmz);
      int k = 0;
      for (int row = 0; row < 6; ++row) {
        const __m256 wa = _mm256_mul_ps(w, a[row]);
        for (int col = row; col < 6; ++col, ++k) acc.AtA[k] = _mm256_fmadd_ps(wa, a[col], acc.AtA[k]);
        acc.Atb[row] = _mm256_fmadd_ps(wa, r, acc.Atb[row]);
      }
      acc.weight_sum = _mm256_add_ps(acc.weight_sum, w);
    }
    if (++terms == kIcpFlushLength) {
      flush_avx2(acc, total);
      terms = 0;
    }
  }
  flush_avx2(acc, total);
  total.inliers += inliers;
  reduce_scalar(pts, full, pts.count, model, s, kNormalEquations, total);
  return total;
}

#undef SF_AVX2

// --- SSE4.1 ----------------------------------------------------------------------------------

#define SF_SSE41 __attribute__((target("sse4.1")))

struct Sse41Sums {
  __m128 AtA[21];
  __m128 Atb[6];
  __m128 residual_sq;
  __m128 weight_sum;
};

SF_SSE41 inline __m128 sum3(__m128 p0, __m128 p1, __m128 p2) { return _mm_add_ps(p0, _mm_add_ps(p1, p2)); }

SF_SSE41 inline __m128 row_dot(const float* M, int r, __m128 x, __m128 y, __m128 z) {
  return sum3(_mm_mul_ps(_mm_set1_ps(M[3 * r]), x), _mm_mul_ps(_mm_set1_ps(M[3 * r + 1]), y),
              _mm_mul_ps(_mm_set1_ps(M[3 * r + 2]), z));
}

SF_SSE41 inline void flush_lanes(__m128& a, double& out) {
  alignas(16) float lanes[4];
  _mm_store_ps(lanes, a);
  for (float lane : lanes) out += static_cast<double>(lane);
  a = _mm_setzero_ps();
}

SF_SSE41 void flush_sse41(Sse41Sums& acc, IcpSums& total) {
  for (int k = 0; k < 21; ++k) flush_lanes(acc.AtA[k], total.AtA[k]);
  for (int k = 0; k < 6; ++k) flush_lanes(acc.Atb[k], total.Atb[k]);
  flush_lanes(acc.residual_sq, total.residual_sq);
  flush_lanes(acc.weight_sum, total.weight_sum);
}

// Four pixels' component c, loaded one by one (SSE has no gather).
SF_SSE41 inline __m128 gather4(const float* base, const int* at, int c) {
  return _mm_setr_ps(base[3 * at[0] + c], base[3 * at[1] + c], base[3 * at[2] + c], base[3 * at[3] + c]);
}

// Four pixels as SoA from one 16-byte load each (x, y, z and the next pixel's x), transposed.
// Reads 4 bytes past pixel at[j], so never for the last pixel of a map.
SF_SSE41 inline void load3(const float* base, const int* at, __m128& x, __m128& y, __m128& z) {
  __m128 r0 = _mm_loadu_ps(base + 3 * at[0]), r1 = _mm_loadu_ps(base + 3 * at[1]);
  __m128 r2 = _mm_loadu_ps(base + 3 * at[2]), r3 = _mm_loadu_ps(base + 3 * at[3]);
  _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
  x = r0;
  y = r1;
  z = r2;
}

template <bool kNormalEquations>
SF_SSE41 IcpSums reduce_sse41_impl(const IcpPoints& pts, const IcpModelView& model, const IcpStep& s) {
  IcpSums total;
  int inliers = 0;
  const float* const px = pts.vx;
  const float* const py = pts.vy;
  const float* const pz = pts.vz;
  const float* const pnx = pts.nx;
  const float* const pny = pts.ny;
  const float* const pnz = pts.nz;
  const float* const pw = pts.w;
  Sse41Sums acc;
  for (auto& a : acc.AtA) a = _mm_setzero_ps();
  for (auto& a : acc.Atb) a = _mm_setzero_ps();
  acc.residual_sq = _mm_setzero_ps();
  acc.weight_sum = _mm_setzero_ps();
  int terms = 0;
  const int full = pts.count - pts.count % 4;
  // Eigen::Vector3f is three packed floats; no element is touched for an empty map (nullptr).
  const float* vertices = reinterpret_cast<const float*>(model.vertices);
  const float* normals = reinterpret_cast<const float*>(model.normals);
  const __m128i width = _mm_set1_epi32(model.width);
  const __m128i last = _mm_set1_epi32(model.width * model.height - 1);
  const __m128 zero = _mm_setzero_ps();
  const __m128 minus_half = _mm_set1_ps(-0.5f);
  for (int i = 0; i < full; i += 4) {
    const __m128 cx = _mm_loadu_ps(px + i), cy = _mm_loadu_ps(py + i), cz = _mm_loadu_ps(pz + i);
    const __m128 vx = _mm_add_ps(row_dot(s.R, 0, cx, cy, cz), _mm_set1_ps(s.t[0]));
    const __m128 vy = _mm_add_ps(row_dot(s.R, 1, cx, cy, cz), _mm_set1_ps(s.t[1]));
    const __m128 vz = _mm_add_ps(row_dot(s.R, 2, cx, cy, cz), _mm_set1_ps(s.t[2]));
    const __m128 qx = _mm_add_ps(row_dot(s.Rm, 0, vx, vy, vz), _mm_set1_ps(s.tm[0]));
    const __m128 qy = _mm_add_ps(row_dot(s.Rm, 1, vx, vy, vz), _mm_set1_ps(s.tm[1]));
    const __m128 qz = _mm_add_ps(row_dot(s.Rm, 2, vx, vy, vz), _mm_set1_ps(s.tm[2]));
    const __m128 u = _mm_add_ps(_mm_div_ps(_mm_mul_ps(qx, _mm_set1_ps(s.fx)), qz), _mm_set1_ps(s.cx));
    const __m128 v = _mm_add_ps(_mm_div_ps(_mm_mul_ps(qy, _mm_set1_ps(s.fy)), qz), _mm_set1_ps(s.cy));
    __m128 mask = _mm_cmpgt_ps(qz, zero);
    mask = _mm_and_ps(mask, _mm_cmpgt_ps(u, minus_half));
    mask = _mm_and_ps(mask, _mm_cmpgt_ps(v, minus_half));
    mask = _mm_and_ps(mask, _mm_cmplt_ps(u, _mm_set1_ps(s.u_limit)));
    mask = _mm_and_ps(mask, _mm_cmplt_ps(v, _mm_set1_ps(s.v_limit)));
    if (_mm_movemask_ps(mask) == 0) continue;
    const __m128 bias = _mm_set1_ps(kRoundBias);
    const __m128i ui = _mm_cvttps_epi32(_mm_add_ps(u, bias));
    const __m128i vi = _mm_cvttps_epi32(_mm_add_ps(v, bias));
    __m128i idx = _mm_add_epi32(_mm_mullo_epi32(vi, width), ui);
    idx = _mm_and_si128(idx, _mm_castps_si128(mask));
    alignas(16) int at[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(at), idx);
    __m128 mx, my, mz, nmx, nmy, nmz;
    if (_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(idx, last))) == 0) {
      load3(vertices, at, mx, my, mz);
      load3(normals, at, nmx, nmy, nmz);
    } else {
      mx = gather4(vertices, at, 0), my = gather4(vertices, at, 1), mz = gather4(vertices, at, 2);
      nmx = gather4(normals, at, 0), nmy = gather4(normals, at, 1), nmz = gather4(normals, at, 2);
    }
    mask = _mm_and_ps(mask, _mm_cmpord_ps(mx, mx));
    mask = _mm_and_ps(mask, _mm_cmpord_ps(nmx, nmx));
    const __m128 dx = _mm_sub_ps(mx, vx), dy = _mm_sub_ps(my, vy), dz = _mm_sub_ps(mz, vz);
    const __m128 dist_sq = sum3(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy), _mm_mul_ps(dz, dz));
    mask = _mm_and_ps(mask, _mm_cmpngt_ps(dist_sq, _mm_set1_ps(s.max_distance_sq)));
    const __m128 lx = _mm_loadu_ps(pnx + i), ly = _mm_loadu_ps(pny + i), lz = _mm_loadu_ps(pnz + i);
    const __m128 rx = row_dot(s.R, 0, lx, ly, lz), ry = row_dot(s.R, 1, lx, ly, lz), rz = row_dot(s.R, 2, lx, ly, lz);
    const __m128 cos = sum3(_mm_mul_ps(rx, nmx), _mm_mul_ps(ry, nmy), _mm_mul_ps(rz, nmz));
    mask = _mm_and_ps(mask, _mm_cmpnlt_ps(cos, _mm_set1_ps(s.min_normal_cos)));
    const int bits = _mm_movemask_ps(mask);
    if (bits == 0) continue;
    inliers += __builtin_popcount(static_cast<unsigned>(bits));
    const __m128 r = _mm_and_ps(mask, sum3(_mm_mul_ps(nmx, dx), _mm_mul_ps(nmy, dy), _mm_mul_ps(nmz, dz)));
    acc.residual_sq = _mm_add_ps(acc.residual_sq, _mm_mul_ps(r, r));
    if constexpr (kNormalEquations) {
      const __m128 w = _mm_and_ps(mask, _mm_loadu_ps(pw + i));
      __m128 a[6];
      a[0] = _mm_and_ps(mask, _mm_sub_ps(_mm_mul_ps(vy, nmz), _mm_mul_ps(vz, nmy)));
      a[1] = _mm_and_ps(mask, _mm_sub_ps(_mm_mul_ps(vz, nmx), _mm_mul_ps(vx, nmz)));
      a[2] = _mm_and_ps(mask, _mm_sub_ps(_mm_mul_ps(vx, nmy), _mm_mul_ps(vy, nmx)));
      a[3] = _mm_and_ps(mask, nmx);
      a[4] = _mm_and_ps(mask, nmy);
      a[5] = _mm_and_ps(mask, nmz);
      int k = 0;
      for (int row = 0; row < 6; ++row) {
        const __m128 wa = _mm_mul_ps(w, a[row]);
        for (int col = row; col < 6; ++col, ++k) acc.AtA[k] = _mm_add_ps(acc.AtA[k], _mm_mul_ps(wa, a[col]));
        acc.Atb[row] = _mm_add_ps(acc.Atb[row], _mm_mul_ps(wa, r));
      }
      acc.weight_sum = _mm_add_ps(acc.weight_sum, w);
    }
    if (++terms == kIcpFlushLength) {
      flush_sse41(acc, total);
      terms = 0;
    }
  }
  flush_sse41(acc, total);
  total.inliers += inliers;
  reduce_scalar(pts, full, pts.count, model, s, kNormalEquations, total);
  return total;
}

#undef SF_SSE41

}  // namespace

IcpSums reduce_avx2(const IcpPoints& points, const IcpModelView& model, const IcpStep& step, bool normal_equations) {
  return normal_equations ? reduce_avx2_impl<true>(points, model, step) : reduce_avx2_impl<false>(points, model, step);
}

IcpSums reduce_sse41(const IcpPoints& points, const IcpModelView& model, const IcpStep& step, bool normal_equations) {
  return normal_equations ? reduce_sse41_impl<true>(points, model, step)
                          : reduce_sse41_impl<false>(points, model, step);
}

}  // namespace sf::pipe::icp_fast

#endif  // x86
