// NEON body of downsample_maps_f32: 4 coarse pixels a step from 8 fine pixels of each of the
// two rows (ld3 deinterleaves x, y, z; uzp splits even and odd columns); the row's tail by the
// scalar body. The taps are taken in the reference's order (row 0 left, right, row 1 left,
// right), skipped ones add +0, which leaves every sum exactly as the scalar body forms it.
#if defined(__aarch64__)

#include <arm_neon.h>

#include <limits>

#include "fixed/icp_fast_paths.hpp"

namespace sf::pipe::icp_fast {
namespace {

struct Tap {
  float32x4_t v[3], n[3];
};

// Even (dx = 0) and odd (dx = 1) columns of 8 fine pixels starting at p.
inline void load_taps(const Eigen::Vector3f* vp, const Eigen::Vector3f* np, Tap& left, Tap& right) {
  const float32x4x3_t v0 = vld3q_f32(vp[0].data()), v1 = vld3q_f32(vp[4].data());
  const float32x4x3_t n0 = vld3q_f32(np[0].data()), n1 = vld3q_f32(np[4].data());
  for (int k = 0; k < 3; ++k) {
    left.v[k] = vuzp1q_f32(v0.val[k], v1.val[k]);
    right.v[k] = vuzp2q_f32(v0.val[k], v1.val[k]);
    left.n[k] = vuzp1q_f32(n0.val[k], n1.val[k]);
    right.n[k] = vuzp2q_f32(n0.val[k], n1.val[k]);
  }
}

inline float32x4_t and_mask(uint32x4_t mask, float32x4_t x) {
  return vreinterpretq_f32_u32(vandq_u32(mask, vreinterpretq_u32_f32(x)));
}

struct Block {
  float32x4_t first[3];
  uint32x4_t have_first;
  float32x4_t vs[3], ns[3];
  uint32x4_t count;  // taps taken: each subtracts its all-ones mask, i.e. adds 1
};

inline void take(const Tap& t, Block& b) {
  const uint32x4_t valid = vandq_u32(vceqq_f32(t.v[0], t.v[0]), vceqq_f32(t.n[0], t.n[0]));
  const uint32x4_t becomes_first = vbicq_u32(valid, b.have_first);
  for (int k = 0; k < 3; ++k) b.first[k] = vbslq_f32(becomes_first, t.v[k], b.first[k]);
  b.have_first = vorrq_u32(b.have_first, valid);
  const float32x4_t d0 = vsubq_f32(t.v[0], b.first[0]), d1 = vsubq_f32(t.v[1], b.first[1]);
  const float32x4_t d2 = vsubq_f32(t.v[2], b.first[2]);
  const float32x4_t dist = vaddq_f32(vmulq_f32(d0, d0), vaddq_f32(vmulq_f32(d1, d1), vmulq_f32(d2, d2)));
  const uint32x4_t taken = vbicq_u32(valid, vcgtq_f32(dist, vdupq_n_f32(kDownsampleSpread * kDownsampleSpread)));
  for (int k = 0; k < 3; ++k) {
    b.vs[k] = vaddq_f32(b.vs[k], and_mask(taken, t.v[k]));
    b.ns[k] = vaddq_f32(b.ns[k], and_mask(taken, t.n[k]));
  }
  b.count = vsubq_u32(b.count, taken);
}

// The block's first tap: nothing before it, so a valid one is the first and is taken (its
// distance to itself is 0); the sums start at +0, as the scalar body's do.
inline void take_first(const Tap& t, Block& b) {
  const uint32x4_t valid = vandq_u32(vceqq_f32(t.v[0], t.v[0]), vceqq_f32(t.n[0], t.n[0]));
  const float32x4_t zero = vdupq_n_f32(0.0f);
  for (int k = 0; k < 3; ++k) {
    b.first[k] = t.v[k];  // used only where have_first is set
    b.vs[k] = vaddq_f32(zero, and_mask(valid, t.v[k]));
    b.ns[k] = vaddq_f32(zero, and_mask(valid, t.n[k]));
  }
  b.have_first = valid;
  b.count = vsubq_u32(vdupq_n_u32(0), valid);
}

}  // namespace

void downsample_neon(const SurfaceMaps& fine, SurfaceMaps& coarse) {
  const int width = coarse.width();
  const int full = width - width % 4;
  const float32x4_t nan = vdupq_n_f32(std::numeric_limits<float>::quiet_NaN());
  for (int y = 0; y < coarse.height(); ++y) {
    const Eigen::Vector3f* v_row0 = &fine.vertices.at(0, 2 * y);
    const Eigen::Vector3f* v_row1 = &fine.vertices.at(0, 2 * y + 1);
    const Eigen::Vector3f* n_row0 = &fine.normals.at(0, 2 * y);
    const Eigen::Vector3f* n_row1 = &fine.normals.at(0, 2 * y + 1);
    Eigen::Vector3f* v_out = &coarse.vertices.at(0, y);
    Eigen::Vector3f* n_out = &coarse.normals.at(0, y);
    for (int x = 0; x < full; x += 4) {
      Block b;
      Tap left, right;
      load_taps(v_row0 + 2 * x, n_row0 + 2 * x, left, right);
      take_first(left, b);
      take(right, b);
      load_taps(v_row1 + 2 * x, n_row1 + 2 * x, left, right);
      take(left, b);
      take(right, b);
      const uint32x4_t count = b.count;
      const float32x4_t n_length = vsqrtq_f32(
          vaddq_f32(vmulq_f32(b.ns[0], b.ns[0]), vaddq_f32(vmulq_f32(b.ns[1], b.ns[1]), vmulq_f32(b.ns[2], b.ns[2]))));
      const uint32x4_t ok = vandq_u32(vcgtq_u32(count, vdupq_n_u32(0)), vcgtq_f32(n_length, vdupq_n_f32(0.0f)));
      const float32x4_t c = vcvtq_f32_u32(count);
      float32x4x3_t vo, no;
      for (int k = 0; k < 3; ++k) {
        vo.val[k] = vbslq_f32(ok, vdivq_f32(b.vs[k], c), nan);
        no.val[k] = vbslq_f32(ok, vdivq_f32(b.ns[k], n_length), nan);
      }
      vst3q_f32(v_out[x].data(), vo);
      vst3q_f32(n_out[x].data(), no);
    }
    downsample_scalar(fine, coarse, y, full, width);
  }
}

}  // namespace sf::pipe::icp_fast

#endif  // __aarch64__
