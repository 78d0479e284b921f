#pragma once
// raycast_q15's view of the volume: cells, integer trilinear samples, weight checks and brick
// skip flags, and the vector lane types that the ray set-up shares with the NEON march (see
// raycast_q15.hpp for the numeric contract). Private to the kernel.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__ARM_NEON)
#include <arm_neon.h>
#endif

#include <Eigen/Core>

#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe::raycast_q15_detail {

constexpr int kFracBits = 12;  // trilinear weights in Q12
constexpr float kFracScale = static_cast<float>(1 << kFracBits);

// a + (b - a) * f / 2^12, rounded; stays in [min(a, b), max(a, b)].
inline int lerp_q12(int a, int b, int f) { return a + (((b - a) * f + (1 << (kFracBits - 1))) >> kFracBits); }

// Vectors of kLanes int32 / float (GCC/Clang vector extensions: NEON or SSE registers); masks
// are 0 or -1 per lane.
constexpr int kLanes = 4;
typedef float LaneF __attribute__((vector_size(4 * kLanes)));
typedef std::int32_t LaneI __attribute__((vector_size(4 * kLanes)));
typedef std::uint16_t LaneU16 __attribute__((vector_size(2 * kLanes)));

// m ? a : b for masks of 0 or -1 lanes: one BSL on NEON, where GCC would otherwise spell the
// select as AND, BIC and ORR.
#if defined(__ARM_NEON)
inline __attribute__((always_inline)) LaneF pick(LaneI m, LaneF a, LaneF b) {
  return (LaneF)vbslq_f32((uint32x4_t)m, (float32x4_t)a, (float32x4_t)b);
}
inline __attribute__((always_inline)) LaneI pick(LaneI m, LaneI a, LaneI b) {
  return (LaneI)vbslq_s32((uint32x4_t)m, (int32x4_t)a, (int32x4_t)b);
}
#else
template <class V>
inline V pick(LaneI m, V a, V b) {
  return m ? a : b;
}
#endif
inline __attribute__((always_inline)) LaneI broadcast(std::int32_t x) { return LaneI{} + x; }
// std::sqrt per lane.
#if defined(__ARM_NEON)
inline LaneF lane_sqrt(LaneF x) { return (LaneF)vsqrtq_f32((float32x4_t)x); }
#elif defined(__SSE2__)
inline LaneF lane_sqrt(LaneF x) { return (LaneF)_mm_sqrt_ps((__m128)x); }
#else
inline LaneF lane_sqrt(LaneF x) {
  LaneF out;
  for (int i = 0; i < kLanes; ++i) out[i] = std::sqrt(x[i]);
  return out;
}
#endif

// A sample point in grid units (voxel centres at integers): its cell and the Q12 fractions.
struct Cell {
  int x, y, z;
  int fx, fy, fz;
  std::size_t base;  // voxel index of the cell's lowest corner
};

class Volume {
 public:
  Volume(const TsdfVolume& v, const BrickGrid& b)
      : sdf_(v.sdf_data()),
        weight_(v.weight_data()),
        skip_(b.skip_data()),
        super_skip_(b.super_skip_data()),
        sdims_(b.super_dims()),
        n_(v.resolution()),
        limit_((v.resolution() - Eigen::Vector3i::Ones()).cast<float>()),
        bdims_(b.dims()),
        sy_(static_cast<std::size_t>(n_.x())),
        sz_(static_cast<std::size_t>(n_.x()) * static_cast<std::size_t>(n_.y())) {}

  // False when the cell around g is not wholly inside the volume (raycast()'s contains check).
  bool cell(const Eigen::Vector3f& g, Cell& c) const {
    if (!(g.x() >= 0.0f && g.y() >= 0.0f && g.z() >= 0.0f && g.x() < limit_.x() && g.y() < limit_.y() &&
          g.z() < limit_.z()))
      return false;
    c.x = static_cast<int>(g.x());
    c.y = static_cast<int>(g.y());
    c.z = static_cast<int>(g.z());
    c.fx = static_cast<int>((g.x() - static_cast<float>(c.x)) * kFracScale);
    c.fy = static_cast<int>((g.y() - static_cast<float>(c.y)) * kFracScale);
    c.fz = static_cast<int>((g.z() - static_cast<float>(c.z)) * kFracScale);
    c.base = (static_cast<std::size_t>(c.z) * static_cast<std::size_t>(n_.y()) + static_cast<std::size_t>(c.y)) * sy_ +
             static_cast<std::size_t>(c.x);
    return true;
  }

  bool skippable(const Cell& c) const {
    const std::size_t b = (static_cast<std::size_t>(c.z >> BrickGrid::kShift) * static_cast<std::size_t>(bdims_.y()) +
                           static_cast<std::size_t>(c.y >> BrickGrid::kShift)) *
                              static_cast<std::size_t>(bdims_.x()) +
                          static_cast<std::size_t>(c.x >> BrickGrid::kShift);
    return skip_[b] != 0;
  }
  bool super_skippable(const Cell& c) const {
    constexpr int kShift = BrickGrid::kShift + BrickGrid::kSuperShift;
    const std::size_t s = (static_cast<std::size_t>(c.z >> kShift) * static_cast<std::size_t>(sdims_.y()) +
                           static_cast<std::size_t>(c.y >> kShift)) *
                              static_cast<std::size_t>(sdims_.x()) +
                          static_cast<std::size_t>(c.x >> kShift);
    return super_skip_[s] != 0;
  }

  // Trilinear raw SDF inside the cell.
  int sample(const Cell& c) const {
    const std::int16_t* s = sdf_ + c.base;
    return lerp_yz(c, lerp_q12(s[0], s[1], c.fx), lerp_q12(s[sy_], s[sy_ + 1], c.fx),
                   lerp_q12(s[sz_], s[sz_ + 1], c.fx), lerp_q12(s[sz_ + sy_], s[sz_ + sy_ + 1], c.fx));
  }
  // The y-then-z lerps of a sample from its cell's four x-interpolated rows (y0z0, y1z0, y0z1,
  // y1z1): every sample in this kernel ends with these, in this order.
  static int lerp_yz(const Cell& c, int r00, int r01, int r10, int r11) {
    return lerp_q12(lerp_q12(r00, r01, c.fy), lerp_q12(r10, r11, c.fy), c.fz);
  }

  // sample(c) with the baseline vector unit (SSE2 on x86-64, NEON on aarch64): the four x-lerps
  // of the cell's rows in one step, then the two y-lerps, then the z-lerp; the same bits as
  // sample(), since a + ((b - a) * f + 2^11) >> 12 = (a * (2^12 - f) + b * f + 2^11) >> 12 (the
  // a * 2^12 term shifts out exactly). Where there is no such unit, has_vector_sample() is
  // false and sample_vector() is sample().
#if defined(__SSE2__)
  static constexpr bool has_vector_sample() { return true; }
  int sample_vector(const Cell& c) const {
    std::int32_t pairs[4];
    row_pairs(c, pairs);
    // pmaddwd of (x0, x1) pairs with (2^12 - f, f): Overflow behaviour: |x| <= 32767 times
    // weights summing to 2^12 stays below 2^28; lerps stay between their ends, so packing the
    // x-lerps back to int16 does not saturate.
    const __m128i rows = _mm_setr_epi32(pairs[0], pairs[1], pairs[2], pairs[3]);
    const __m128i round = _mm_set1_epi32(1 << (kFracBits - 1));
    const __m128i wx = _mm_set1_epi32(static_cast<std::int32_t>((static_cast<std::uint32_t>(c.fx) << 16) |
                                                                static_cast<std::uint32_t>((1 << kFracBits) - c.fx)));
    const __m128i x = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(rows, wx), round), kFracBits);  // c00 c01 c10 c11
    const __m128i wy = _mm_set1_epi32(static_cast<std::int32_t>((static_cast<std::uint32_t>(c.fy) << 16) |
                                                                static_cast<std::uint32_t>((1 << kFracBits) - c.fy)));
    const __m128i y = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(_mm_packs_epi32(x, x), wy), round), kFracBits);
    const int y0 = _mm_cvtsi128_si32(y), y1 = _mm_cvtsi128_si32(_mm_shuffle_epi32(y, 0x55));
    return lerp_q12(y0, y1, c.fz);
  }
#elif defined(__ARM_NEON)
  static constexpr bool has_vector_sample() { return true; }
  int sample_vector(const Cell& c) const {
    std::int32_t pairs[4];
    row_pairs(c, pairs);
    // Overflow behaviour: differences of int16 are formed in int32 (|b - a| <= 65534, times
    // f < 2^12), and vrshrq adds 2^11 before the arithmetic shift, as lerp_q12 does.
    int32x4_t words = vdupq_n_s32(pairs[0]);  // lane by lane from registers (not via memory)
    words = vsetq_lane_s32(pairs[1], words, 1);
    words = vsetq_lane_s32(pairs[2], words, 2);
    words = vsetq_lane_s32(pairs[3], words, 3);
    const int16x8_t rows = vreinterpretq_s16_s32(words);  // x0 x1 of rows 0..3
    const int16x4_t x0 = vget_low_s16(vuzp1q_s16(rows, rows)), x1 = vget_low_s16(vuzp2q_s16(rows, rows));
    const int32x4_t x = vaddw_s16(vrshrq_n_s32(vmulq_n_s32(vsubl_s16(x1, x0), c.fx), kFracBits), x0);
    const int32x4_t lo = vuzp1q_s32(x, x), hi = vuzp2q_s32(x, x);  // c00 c10 | c01 c11
    const int32x4_t y = vaddq_s32(vrshrq_n_s32(vmulq_n_s32(vsubq_s32(hi, lo), c.fy), kFracBits), lo);
    return lerp_q12(vgetq_lane_s32(y, 0), vgetq_lane_s32(y, 1), c.fz);
  }
#else
  static constexpr bool has_vector_sample() { return false; }
  int sample_vector(const Cell& c) const { return sample(c); }
#endif

  bool observed(const Cell& c) const { return observed_at(c.base); }
  // observed() of the cell whose lowest corner is voxel `base`.
  bool observed_at(std::size_t base) const {
    const std::uint8_t* w = weight_ + base;
    return (w[0] != 0) & (w[1] != 0) & (w[sy_] != 0) & (w[sy_ + 1] != 0) & (w[sz_] != 0) & (w[sz_ + 1] != 0) &
           (w[sz_ + sy_] != 0) & (w[sz_ + sy_ + 1] != 0);
  }

 private:
  // Each of the cell's four rows' two voxels (x, x + 1) as one 32-bit word.
  void row_pairs(const Cell& c, std::int32_t pairs[4]) const {
    const std::int16_t* s = sdf_ + c.base;
    std::memcpy(&pairs[0], s, 4);
    std::memcpy(&pairs[1], s + sy_, 4);
    std::memcpy(&pairs[2], s + sz_, 4);
    std::memcpy(&pairs[3], s + sz_ + sy_, 4);
  }

  const std::int16_t* sdf_;
  const std::uint8_t* weight_;
  const std::uint8_t* skip_;
  const std::uint8_t* super_skip_;
  const Eigen::Vector3i sdims_;
  const Eigen::Vector3i n_;
  const Eigen::Vector3f limit_;
  const Eigen::Vector3i bdims_;
  const std::size_t sy_, sz_;
};

}  // namespace sf::pipe::raycast_q15_detail
