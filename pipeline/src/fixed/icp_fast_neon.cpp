// NEON body of icp_reduce_f32: 4 points at a time, the tail by the scalar body. The model
// pixels come with one 16-byte load each and a transpose (one float at a time for a group that
// touches the map's last pixel). The correspondence search uses plain multiplies and adds in
// the reference's order (no FMA), so it accepts exactly the points the scalar body does; it
// writes each block's rows to a small buffer, and the reduction (FMA, bounded) runs over that in
// two passes, so that neither loop spills its accumulators. pack_neon: the live points, 4
// pixels a step.
//
// Shaped for few instructions (tests/insn/count-aarch64.sh counts them):
// the rotations stay in five registers and are multiplied by lane (see opaque()), the model
// offsets are byte offsets (no extension when they address a load), the inliers are counted in
// a vector, and the rows carry w * r rather than r, so the second pass needs no products for
// Atb.
#if defined(__aarch64__)

#include <arm_neon.h>

#include <algorithm>
#include <cstdint>

#include "fixed/icp_fast_paths.hpp"

namespace sf::pipe::icp_fast {
namespace {

// Points of one block: the search writes the rows of the groups of 4 that have an inlier here,
// then two short loops reduce them with their accumulators in registers (29 at once would
// spill: NEON has 32 vector registers and the search needs most of them).
constexpr int kBlockGroups = kIcpFlushLength;  // each lane takes at most one term a group

struct RowGroup {
  float32x4_t a[6];
  float32x4_t wr;  // w * r (0 in rejected lanes, as every field)
  float32x4_t w;
};

// GCC hoists the dup behind every multiply by lane (vmulq_laneq_f32) out of a loop, which
// wants more registers than NEON has and spills them; an empty asm that "changes" the source
// register each iteration keeps the multiplies by lane. Costs no instruction.
inline void opaque(float32x4_t& x) { __asm__("" : "+w"(x)); }
inline void opaque(uint32x4_t& x) { __asm__("" : "+w"(x)); }

inline float32x4_t sum3(float32x4_t p0, float32x4_t p1, float32x4_t p2) { return vaddq_f32(p0, vaddq_f32(p1, p2)); }

// A row-major 3x3 as lanes: a = elements 0..3, b = 4..7, c lane kLast8 = element 8.
struct Mat3Lanes {
  float32x4_t a, b;
};

// Element e of the matrix times x, by lane.
template <int kE, int kLast8>
inline float32x4_t times_element(const Mat3Lanes& m, float32x4_t c, float32x4_t x) {
  if constexpr (kE < 4) return vmulq_laneq_f32(x, m.a, kE);
  else if constexpr (kE < 8) return vmulq_laneq_f32(x, m.b, kE - 4);
  else return vmulq_laneq_f32(x, c, kLast8);
}

// Row kRow of the matrix times (x, y, z), as the scalar body rounds it.
template <int kRow, int kLast8>
inline float32x4_t row_dot(const Mat3Lanes& m, float32x4_t c, float32x4_t x, float32x4_t y, float32x4_t z) {
  return sum3(times_element<3 * kRow, kLast8>(m, c, x), times_element<3 * kRow + 1, kLast8>(m, c, y),
              times_element<3 * kRow + 2, kLast8>(m, c, z));
}

// The 4 float lanes of a partial sum into a double total.
inline void add_lanes(float32x4_t a, double& out) {
  const float64x2_t pairs = vaddq_f64(vcvt_f64_f32(vget_low_f32(a)), vcvt_high_f64_f32(a));
  out += vaddvq_f64(pairs);
}

inline float32x4_t and_mask(uint32x4_t mask, float32x4_t x) {
  return vreinterpretq_f32_u32(vandq_u32(mask, vreinterpretq_u32_f32(x)));
}

// AtA rows 0..2 (15 sums), then rows 3..5, Atb, residuals and weights (15 sums): two passes
// over the block, each with its accumulators in registers.
void reduce_block(const RowGroup* groups, int count, IcpSums& total) {
  {
    const float32x4_t zero = vdupq_n_f32(0.0f);
    float32x4_t s00 = zero, s01 = zero, s02 = zero, s03 = zero, s04 = zero, s05 = zero;
    float32x4_t s11 = zero, s12 = zero, s13 = zero, s14 = zero, s15 = zero;
    float32x4_t s22 = zero, s23 = zero, s24 = zero, s25 = zero;
    for (int g = 0; g < count; ++g) {
      const RowGroup& row = groups[g];
      const float32x4_t a0 = row.a[0], a1 = row.a[1], a2 = row.a[2], a3 = row.a[3], a4 = row.a[4], a5 = row.a[5];
      const float32x4_t w0 = vmulq_f32(row.w, a0), w1 = vmulq_f32(row.w, a1), w2 = vmulq_f32(row.w, a2);
      s00 = vfmaq_f32(s00, w0, a0), s01 = vfmaq_f32(s01, w0, a1), s02 = vfmaq_f32(s02, w0, a2);
      s03 = vfmaq_f32(s03, w0, a3), s04 = vfmaq_f32(s04, w0, a4), s05 = vfmaq_f32(s05, w0, a5);
      s11 = vfmaq_f32(s11, w1, a1), s12 = vfmaq_f32(s12, w1, a2), s13 = vfmaq_f32(s13, w1, a3);
      s14 = vfmaq_f32(s14, w1, a4), s15 = vfmaq_f32(s15, w1, a5);
      s22 = vfmaq_f32(s22, w2, a2), s23 = vfmaq_f32(s23, w2, a3), s24 = vfmaq_f32(s24, w2, a4);
      s25 = vfmaq_f32(s25, w2, a5);
    }
    const float32x4_t sums[15] = {s00, s01, s02, s03, s04, s05, s11, s12, s13, s14, s15, s22, s23, s24, s25};
    for (int k = 0; k < 15; ++k) add_lanes(sums[k], total.AtA[k]);
  }
  const float32x4_t zero = vdupq_n_f32(0.0f);
  float32x4_t s33 = zero, s34 = zero, s35 = zero, s44 = zero, s45 = zero, s55 = zero;
  float32x4_t b0 = zero, b1 = zero, b2 = zero, b3 = zero, b4 = zero, b5 = zero;
  float32x4_t weight_sum = zero;
  for (int g = 0; g < count; ++g) {
    const RowGroup& row = groups[g];
    const float32x4_t a3 = row.a[3], a4 = row.a[4], a5 = row.a[5], wr = row.wr;
    const float32x4_t w3 = vmulq_f32(row.w, a3), w4 = vmulq_f32(row.w, a4), w5 = vmulq_f32(row.w, a5);
    s33 = vfmaq_f32(s33, w3, a3), s34 = vfmaq_f32(s34, w3, a4), s35 = vfmaq_f32(s35, w3, a5);
    s44 = vfmaq_f32(s44, w4, a4), s45 = vfmaq_f32(s45, w4, a5), s55 = vfmaq_f32(s55, w5, a5);
    // Atb_r = sum of a_r (w r): two roundings a term, as w a_r r has.
    b0 = vfmaq_f32(b0, row.a[0], wr), b1 = vfmaq_f32(b1, row.a[1], wr), b2 = vfmaq_f32(b2, row.a[2], wr);
    b3 = vfmaq_f32(b3, a3, wr), b4 = vfmaq_f32(b4, a4, wr), b5 = vfmaq_f32(b5, a5, wr);
    weight_sum = vaddq_f32(weight_sum, row.w);
  }
  const float32x4_t sums[6] = {s33, s34, s35, s44, s45, s55};
  for (int k = 0; k < 6; ++k) add_lanes(sums[k], total.AtA[15 + k]);
  const float32x4_t atb[6] = {b0, b1, b2, b3, b4, b5};
  for (int k = 0; k < 6; ++k) add_lanes(atb[k], total.Atb[k]);
  add_lanes(weight_sum, total.weight_sum);
}

template <int kLane>
inline const float* at_byte(const float* base, uint32x4_t offsets) {
  return reinterpret_cast<const float*>(reinterpret_cast<const char*>(base) + vgetq_lane_u32(offsets, kLane));
}

// The model pixels at byte offsets `at` as SoA: one 16-byte load a pixel (x, y, z and the next
// pixel's x), transposed. Reads 4 bytes past the pixel, so never for the last pixel of a map.
inline void load3(const float* base, uint32x4_t at, float32x4_t& x, float32x4_t& y, float32x4_t& z) {
  const float32x4_t p0 = vld1q_f32(at_byte<0>(base, at)), p1 = vld1q_f32(at_byte<1>(base, at));
  const float32x4_t p2 = vld1q_f32(at_byte<2>(base, at)), p3 = vld1q_f32(at_byte<3>(base, at));
  const float64x2_t t0 = vreinterpretq_f64_f32(vtrn1q_f32(p0, p1)), t1 = vreinterpretq_f64_f32(vtrn2q_f32(p0, p1));
  const float64x2_t t2 = vreinterpretq_f64_f32(vtrn1q_f32(p2, p3)), t3 = vreinterpretq_f64_f32(vtrn2q_f32(p2, p3));
  x = vreinterpretq_f32_f64(vzip1q_f64(t0, t2));
  y = vreinterpretq_f32_f64(vzip1q_f64(t1, t3));
  z = vreinterpretq_f32_f64(vzip2q_f64(t0, t2));
}

// The same one float at a time, safe for every pixel.
inline void lane_load3(const float* base, uint32x4_t at, float32x4_t& x, float32x4_t& y, float32x4_t& z) {
  const float* p[4] = {at_byte<0>(base, at), at_byte<1>(base, at), at_byte<2>(base, at), at_byte<3>(base, at)};
  float lanes[3][4];
  for (int j = 0; j < 4; ++j)
    for (int c = 0; c < 3; ++c) lanes[c][j] = p[j][c];
  x = vld1q_f32(lanes[0]);
  y = vld1q_f32(lanes[1]);
  z = vld1q_f32(lanes[2]);
}

template <bool kNormalEquations>
IcpSums reduce_neon_impl(const IcpPoints& pts, const IcpModelView& model, const IcpStep& s) {
  IcpSums total;
  const float* const px = pts.vx;
  const float* const py = pts.vy;
  const float* const pz = pts.vz;
  const float* const pnx = pts.nx;
  const float* const pny = pts.ny;
  const float* const pnz = pts.nz;
  const float* const pw = pts.w;
  RowGroup groups[kBlockGroups];
  const int full = pts.count - pts.count % 4;
  // Eigen::Vector3f is three packed floats; no element is touched for an empty map (nullptr).
  const float* vertices = reinterpret_cast<const float*>(model.vertices);
  const float* normals = reinterpret_cast<const float*>(model.normals);
  // Byte offset of the map's last pixel: the one whose 16-byte load would run past the map.
  const std::uint32_t last = 12u * static_cast<std::uint32_t>(model.width * model.height - 1);
  // The rotations by lane: R in r.a, r.b and lane 0 of k; Rm in m.a, m.b and lane 1 of k; fx,
  // fy in lanes 2, 3 of k.
  const float k_lanes[4] = {s.R[8], s.Rm[8], s.fx, s.fy};
  Mat3Lanes rv{vld1q_f32(s.R), vld1q_f32(s.R + 4)};
  Mat3Lanes mv{vld1q_f32(s.Rm), vld1q_f32(s.Rm + 4)};
  float32x4_t k = vld1q_f32(k_lanes);
  // Pixel byte offsets: 12 u + 12 width v.
  const std::uint32_t offset_lanes[4] = {12u, 12u * static_cast<std::uint32_t>(model.width), 0u, 0u};
  uint32x4_t offset_factors = vld1q_u32(offset_lanes);
  const float32x4_t t0 = vdupq_n_f32(s.t[0]), t1 = vdupq_n_f32(s.t[1]), t2 = vdupq_n_f32(s.t[2]);
  const float32x4_t tm0 = vdupq_n_f32(s.tm[0]), tm1 = vdupq_n_f32(s.tm[1]), tm2 = vdupq_n_f32(s.tm[2]);
  const float32x4_t cx = vdupq_n_f32(s.cx), cy = vdupq_n_f32(s.cy);
  const float32x4_t minus_half = vdupq_n_f32(-0.5f);
  const float32x4_t u_limit = vdupq_n_f32(s.u_limit), v_limit = vdupq_n_f32(s.v_limit);
  const float32x4_t max_distance_sq = vdupq_n_f32(s.max_distance_sq);
  const float32x4_t min_normal_cos = vdupq_n_f32(s.min_normal_cos);
  uint32x4_t inliers = vdupq_n_u32(0);
  for (int block = 0; block < full; block += 4 * kBlockGroups) {
    const int block_end = std::min(full, block + 4 * kBlockGroups);
    RowGroup* out = groups;
    float32x4_t residual_sq = vdupq_n_f32(0.0f);
    for (int i = block; i < block_end; i += 4) {
      opaque(rv.a), opaque(rv.b), opaque(mv.a), opaque(mv.b), opaque(k), opaque(offset_factors);
      const float32x4_t lx = vld1q_f32(px + i), ly = vld1q_f32(py + i), lz = vld1q_f32(pz + i);
      const float32x4_t vx = vaddq_f32(row_dot<0, 0>(rv, k, lx, ly, lz), t0);
      const float32x4_t vy = vaddq_f32(row_dot<1, 0>(rv, k, lx, ly, lz), t1);
      const float32x4_t vz = vaddq_f32(row_dot<2, 0>(rv, k, lx, ly, lz), t2);
      const float32x4_t qx = vaddq_f32(row_dot<0, 1>(mv, k, vx, vy, vz), tm0);
      const float32x4_t qy = vaddq_f32(row_dot<1, 1>(mv, k, vx, vy, vz), tm1);
      const float32x4_t qz = vaddq_f32(row_dot<2, 1>(mv, k, vx, vy, vz), tm2);
      const float32x4_t u = vaddq_f32(vdivq_f32(vmulq_laneq_f32(qx, k, 2), qz), cx);
      const float32x4_t v = vaddq_f32(vdivq_f32(vmulq_laneq_f32(qy, k, 3), qz), cy);
      uint32x4_t mask = vcgtzq_f32(qz);
      mask = vandq_u32(mask, vandq_u32(vcgtq_f32(u, minus_half), vcgtq_f32(v, minus_half)));
      mask = vandq_u32(mask, vandq_u32(vcltq_f32(u, u_limit), vcltq_f32(v, v_limit)));
      // Round to nearest, ties away from zero: lround() itself, in one instruction. Lanes off
      // the map read pixel 0 (always there) and are masked out anyway.
      const uint32x4_t ui = vreinterpretq_u32_s32(vcvtaq_s32_f32(u));
      const uint32x4_t vi = vreinterpretq_u32_s32(vcvtaq_s32_f32(v));
      const uint32x4_t offsets =
          vandq_u32(vmlaq_laneq_u32(vmulq_laneq_u32(ui, offset_factors, 0), vi, offset_factors, 1), mask);
      float32x4_t mx, my, mz, nmx, nmy, nmz;
      if (__builtin_expect(vmaxvq_u32(offsets) != last, 1)) {
        load3(vertices, offsets, mx, my, mz);
        load3(normals, offsets, nmx, nmy, nmz);
      } else {
        lane_load3(vertices, offsets, mx, my, mz);
        lane_load3(normals, offsets, nmx, nmy, nmz);
      }
      mask = vandq_u32(mask, vandq_u32(vceqq_f32(mx, mx), vceqq_f32(nmx, nmx)));  // not NaN
      const float32x4_t dx = vsubq_f32(mx, vx), dy = vsubq_f32(my, vy), dz = vsubq_f32(mz, vz);
      const float32x4_t dist_sq = sum3(vmulq_f32(dx, dx), vmulq_f32(dy, dy), vmulq_f32(dz, dz));
      // Rejected when dist_sq > max, as in the scalar body (a NaN is not rejected here).
      mask = vbicq_u32(mask, vcgtq_f32(dist_sq, max_distance_sq));
      // Again, or GCC shares one dup a lane between the two products by R.
      opaque(rv.a), opaque(rv.b), opaque(k);
      const float32x4_t lnx = vld1q_f32(pnx + i), lny = vld1q_f32(pny + i), lnz = vld1q_f32(pnz + i);
      const float32x4_t rx = row_dot<0, 0>(rv, k, lnx, lny, lnz);
      const float32x4_t ry = row_dot<1, 0>(rv, k, lnx, lny, lnz);
      const float32x4_t rz = row_dot<2, 0>(rv, k, lnx, lny, lnz);
      const float32x4_t cos = sum3(vmulq_f32(rx, nmx), vmulq_f32(ry, nmy), vmulq_f32(rz, nmz));
      mask = vbicq_u32(mask, vcltq_f32(cos, min_normal_cos));
      // No early exits before (a group with no inlier is rare: testing costs more than it saves),
      // but a group of rows for the reduction is worth skipping.
      if (kNormalEquations && vmaxvq_u32(mask) == 0) continue;
      // An accepted lane is all ones, -1 as an integer.
      inliers = vsubq_u32(inliers, mask);
      const float32x4_t res = and_mask(mask, sum3(vmulq_f32(nmx, dx), vmulq_f32(nmy, dy), vmulq_f32(nmz, dz)));
      if constexpr (kNormalEquations) {
        const float32x4_t w = and_mask(mask, vld1q_f32(pw + i));
        RowGroup& row = *out++;
        row.a[0] = and_mask(mask, vsubq_f32(vmulq_f32(vy, nmz), vmulq_f32(vz, nmy)));
        row.a[1] = and_mask(mask, vsubq_f32(vmulq_f32(vz, nmx), vmulq_f32(vx, nmz)));
        row.a[2] = and_mask(mask, vsubq_f32(vmulq_f32(vx, nmy), vmulq_f32(vy, nmx)));
        row.a[3] = and_mask(mask, nmx);
        row.a[4] = and_mask(mask, nmy);
        row.a[5] = and_mask(mask, nmz);
        row.wr = vmulq_f32(w, res);
        row.w = w;
      }
      residual_sq = vfmaq_f32(residual_sq, res, res);
    }
    add_lanes(residual_sq, total.residual_sq);
    if constexpr (kNormalEquations) reduce_block(groups, static_cast<int>(out - groups), total);
  }
  total.inliers += static_cast<int>(vaddvq_u32(inliers));
  reduce_scalar(pts, full, pts.count, model, s, kNormalEquations, total);
  return total;
}

// Byte shuffles that move the lanes set in a 4-bit mask to the front, in order (TBL reads 0 for
// the 0xFF indices behind them; they are overwritten by the next group anyway).
struct CompactTable {
  std::uint8_t index[16][16];
  std::uint8_t count[16];
  constexpr CompactTable() : index(), count() {
    for (int mask = 0; mask < 16; ++mask) {
      int n = 0;
      for (int lane = 0; lane < 4; ++lane)
        if (mask & (1 << lane)) {
          for (int b = 0; b < 4; ++b) index[mask][4 * n + b] = static_cast<std::uint8_t>(4 * lane + b);
          ++n;
        }
      for (int b = 4 * n; b < 16; ++b) index[mask][b] = 0xFF;
      count[mask] = static_cast<std::uint8_t>(n);
    }
  }
};
constexpr CompactTable kCompact;

inline float32x4_t compact(float32x4_t x, uint8x16_t shuffle) {
  return vreinterpretq_f32_u8(vqtbl1q_u8(vreinterpretq_u8_f32(x), shuffle));
}

}  // namespace

int pack_neon(const SurfaceMaps& live, bool weight_by_depth, float* const out[7], std::size_t& n) {
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "maps: points are three packed floats");
  const std::size_t size = live.vertices.size();
  const float* vertices = live.vertices.data()->data();
  const float* normals = live.normals.data()->data();
  // depth_noise_weight() in the scalar body's order and roundings (this file has no FMA
  // contraction either): k^2 / sigma^2, sigma = 0.0012 + (0.0019 dz) dz, dz = z - 0.4.
  constexpr float kSigmaAt1m = 0.0012f + 0.0019f * 0.36f;
  const float32x4_t k_sq = vdupq_n_f32(kSigmaAt1m * kSigmaAt1m);
  const float32x4_t sigma0 = vdupq_n_f32(0.0012f), slope = vdupq_n_f32(0.0019f), z0 = vdupq_n_f32(0.4f);
  const float32x4_t one = vdupq_n_f32(1.0f);
  const uint32x4_t lane_bits = {1, 2, 4, 8};
  uint32x4_t valid = vdupq_n_u32(0);  // minus the valid vertices
  // Locals, so that the stores do not reload them.
  float* const column[7] = {out[0], out[1], out[2], out[3], out[4], out[5], out[6]};
  std::size_t m = n;
  std::size_t p = 0;
  for (; p + 4 <= size; p += 4) {
    const float32x4x3_t v = vld3q_f32(vertices + 3 * p);
    const float32x4x3_t nrm = vld3q_f32(normals + 3 * p);
    const uint32x4_t has_vertex = vceqq_f32(v.val[0], v.val[0]);
    const uint32x4_t both = vandq_u32(has_vertex, vceqq_f32(nrm.val[0], nrm.val[0]));
    valid = vsubq_u32(valid, has_vertex);
    // Weights of every lane (holes give NaN, left behind by the compaction).
    float32x4_t w = one;
    if (weight_by_depth) {
      const float32x4_t dz = vsubq_f32(v.val[2], z0);
      const float32x4_t sigma = vaddq_f32(sigma0, vmulq_f32(vmulq_f32(slope, dz), dz));
      w = vdivq_f32(k_sq, vmulq_f32(sigma, sigma));
    }
    const float32x4_t columns[7] = {v.val[0], v.val[1], v.val[2], nrm.val[0], nrm.val[1], nrm.val[2], w};
    const unsigned mask = vaddvq_u32(vandq_u32(both, lane_bits));
    if (mask == 15) {
      for (int c = 0; c < 7; ++c) vst1q_f32(column[c] + m, columns[c]);
      m += 4;
    } else if (mask != 0) {
      // The kept lanes to the front; the 4 floats written at m stay below m + 4 <= p + 4 <= size.
      const uint8x16_t shuffle = vld1q_u8(kCompact.index[mask]);
      for (int c = 0; c < 7; ++c) vst1q_f32(column[c] + m, compact(columns[c], shuffle));
      m += kCompact.count[mask];
    }
  }
  n = m;
  const int valid_tail = pack_scalar(live, p, size, weight_by_depth, out, n);
  return valid_tail + static_cast<int>(vaddvq_u32(valid));
}

IcpSums reduce_neon(const IcpPoints& points, const IcpModelView& model, const IcpStep& step, bool normal_equations) {
  return normal_equations ? reduce_neon_impl<true>(points, model, step) : reduce_neon_impl<false>(points, model, step);
}

}  // namespace sf::pipe::icp_fast

#endif  // __aarch64__
