#pragma once
// raycast_q15's view of the volume: cells, integer trilinear samples, weight checks, brick skip
// flags and gradients (see raycast_q15.hpp for the numeric contract). Private to the kernel.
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
typedef std::uint64_t LaneBits __attribute__((vector_size(4 * kLanes)));
typedef std::int16_t LaneS __attribute__((vector_size(2 * kLanes)));

inline __attribute__((always_inline)) bool any(LaneI mask) {
  const LaneBits bits = __builtin_bit_cast(LaneBits, mask);
  return (bits[0] | bits[1]) != 0;
}
inline __attribute__((always_inline)) LaneI broadcast(std::int32_t x) { return LaneI{} + x; }
// lerp_q12 per lane.
inline __attribute__((always_inline)) LaneI lerp_lanes(LaneI a, LaneI b, LaneI f) {
  return a + (((b - a) * f + (1 << (kFracBits - 1))) >> kFracBits);
}
inline __attribute__((always_inline)) LaneI lerp_lanes(LaneI a, LaneI b, int f) { return lerp_lanes(a, b, broadcast(f)); }
// Words that each hold two voxels (x, x + 1) of a row, voxel x in the low half: voxel x's
// lane and voxel x + 1's, sign-extended.
inline __attribute__((always_inline)) LaneI voxel_x(LaneI pairs) { return (pairs << 16) >> 16; }
inline __attribute__((always_inline)) LaneI voxel_x1(LaneI pairs) { return pairs >> 16; }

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
    const std::size_t b =
        (static_cast<std::size_t>(c.z >> BrickGrid::kShift) * static_cast<std::size_t>(bdims_.y()) +
         static_cast<std::size_t>(c.y >> BrickGrid::kShift)) *
            static_cast<std::size_t>(bdims_.x()) +
        static_cast<std::size_t>(c.x >> BrickGrid::kShift);
    return skip_[b] != 0;
  }
  bool super_skippable(const Cell& c) const {
    constexpr int kShift = BrickGrid::kShift + BrickGrid::kSuperShift;
    const std::size_t s =
        (static_cast<std::size_t>(c.z >> kShift) * static_cast<std::size_t>(sdims_.y()) +
         static_cast<std::size_t>(c.y >> kShift)) *
            static_cast<std::size_t>(sdims_.x()) +
        static_cast<std::size_t>(c.x >> kShift);
    return super_skip_[s] != 0;
  }

  // Trilinear raw SDF inside the cell.
  int sample(const Cell& c) const {
    const std::int16_t* s = sdf_ + c.base;
    return lerp_yz(c, lerp_q12(s[0], s[1], c.fx), lerp_q12(s[sy_], s[sy_ + 1], c.fx), lerp_q12(s[sz_], s[sz_ + 1], c.fx),
                   lerp_q12(s[sz_ + sy_], s[sz_ + sy_ + 1], c.fx));
  }
  // The y-then-z lerps of a sample from its cell's four x-interpolated rows (y0z0, y1z0, y0z1,
  // y1z1): every sample in this kernel ends with these, in this order.
  static int lerp_yz(const Cell& c, int r00, int r01, int r10, int r11) {
    return lerp_q12(lerp_q12(r00, r01, c.fy), lerp_q12(r10, r11, c.fy), c.fz);
  }

  // sample(c) with the baseline vector unit (SSE2 on x86-64, NEON on aarch64): the four x-lerps
  // of the cell's rows in one step, then the two y-lerps, then the z-lerp; the same bits as
  // sample(), since a + ((b - a) * f + 2^11) >> 12 = (a * (2^12 - f) + b * f + 2^11) >> 12 (the
  // a * 2^12 term shifts out exactly). False from has_vector_sample where there is no such unit.
  static constexpr bool has_vector_sample() {
#if defined(__SSE2__) || defined(__ARM_NEON)
    return true;
#else
    return false;
#endif
  }
  int sample_vector(const Cell& c) const {
    const std::int16_t* s = sdf_ + c.base;
    std::int32_t pairs[4];  // each row's two voxels (x, x + 1), as one 32-bit word
    std::memcpy(&pairs[0], s, 4);
    std::memcpy(&pairs[1], s + sy_, 4);
    std::memcpy(&pairs[2], s + sz_, 4);
    std::memcpy(&pairs[3], s + sz_ + sy_, 4);
#if defined(__SSE2__)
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
#elif defined(__ARM_NEON)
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
#else
    return sample(c);
#endif
  }

  bool observed(const Cell& c) const { return observed_at(c.base); }
  // observed() of the cell whose lowest corner is voxel `base`.
  bool observed_at(std::size_t base) const {
    const std::uint8_t* w = weight_ + base;
    return (w[0] != 0) & (w[1] != 0) & (w[sy_] != 0) & (w[sy_ + 1] != 0) & (w[sz_] != 0) & (w[sz_ + 1] != 0) &
           (w[sz_ + sy_] != 0) & (w[sz_ + sy_ + 1] != 0);
  }

  // All 32 voxels of the six cells next to c's (one voxel along each axis) observed; c's
  // indices must be at least 1 and at most n - 3 on every axis.
  bool neighbourhood_observed(const Cell& c) const {
    const std::uint8_t* w = weight_ + c.base;
    const std::ptrdiff_t sy = static_cast<std::ptrdiff_t>(sy_), sz = static_cast<std::ptrdiff_t>(sz_);
    const auto word = [](const std::uint8_t* p) {  // 4 weights
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    };
    const auto pair = [](const std::uint8_t* p) {  // 2 weights
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return static_cast<std::uint32_t>(v);
    };
    // x from -1 to 2 in the rows y, z = 0..1; the pairs x, x + 1 at y = -1, 2 and z = -1, 2.
    // The classic zero-byte bit trick (a zero byte borrows), OR-ed over the words: no early exit,
    // since nearly every hit passes.
    const auto zero_bytes = [](std::uint32_t v) { return (v - 0x01010101u) & ~v & 0x80808080u; };
    return (zero_bytes(word(w - 1)) | zero_bytes(word(w + sy - 1)) | zero_bytes(word(w + sz - 1)) |
            zero_bytes(word(w + sz + sy - 1)) | zero_bytes(pair(w - sy) | pair(w + 2 * sy) << 16) |
            zero_bytes(pair(w + sz - sy) | pair(w + sz + 2 * sy) << 16) |
            zero_bytes(pair(w - sz) | pair(w + 2 * sz) << 16) |
            zero_bytes(pair(w + sy - sz) | pair(w + sy + 2 * sz) << 16)) == 0;
  }

  // Gradient of the trilinear field inside g's cell, in raw units per voxel (tsdf_cell_gradient).
  bool cell_gradient(const Eigen::Vector3f& g, Eigen::Vector3f& gradient) const {
    Cell c;
    if (!cell(g, c) || !observed(c)) return false;
    const std::int16_t* s = sdf_ + c.base;
    float v[2][2][2];
    for (int dz = 0; dz < 2; ++dz)
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx)
          v[dz][dy][dx] = static_cast<float>(s[static_cast<std::size_t>(dz) * sz_ + static_cast<std::size_t>(dy) * sy_ +
                                               static_cast<std::size_t>(dx)]);
    const float fx = static_cast<float>(c.fx) / kFracScale;
    const float fy = static_cast<float>(c.fy) / kFracScale;
    const float fz = static_cast<float>(c.fz) / kFracScale;
    const auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
    const auto bilerp = [&](float a, float b, float c2, float d, float s2, float t) {
      return lerp(lerp(a, b, s2), lerp(c2, d, s2), t);
    };
    gradient.x() = bilerp(v[0][0][1] - v[0][0][0], v[0][1][1] - v[0][1][0], v[1][0][1] - v[1][0][0],
                          v[1][1][1] - v[1][1][0], fy, fz);
    gradient.y() = bilerp(v[0][1][0] - v[0][0][0], v[0][1][1] - v[0][0][1], v[1][1][0] - v[1][0][0],
                          v[1][1][1] - v[1][0][1], fx, fz);
    gradient.z() = bilerp(v[1][0][0] - v[0][0][0], v[1][0][1] - v[0][0][1], v[1][1][0] - v[0][1][0],
                          v[1][1][1] - v[0][1][1], fx, fy);
    return true;
  }

  // Central differences one voxel either side (tsdf_gradient), in raw units per voxel: the
  // points g +- one voxel along an axis have g's fractions, in the cells next to g's. Falls back
  // to the gradient inside g's cell unless all six neighbouring cells are inside and observed.
  // The six cells share 32 voxels: their weights are checked once, and each x-interpolated row
  // value is formed once (20 of them instead of 24), each then in the same order of lerps as
  // sample(), so the result is what six sample() calls give.
  // kVector: the x-lerps of the 20 rows in five vector lerps and the y- and z-lerps in five
  // (the SIMD paths); the same integer lerps, so the same bits.
  template <bool kVector = false>
  bool gradient(const Eigen::Vector3f& g, Eigen::Vector3f& out) const {
    Cell c;
    if (!cell(g, c)) return false;
    // Both neighbouring cells inside: cell index - 1 >= 0 and + 1 < n - 1, on every axis.
    // (As unsigned differences: c - 1 in [0, n - 4].)
    const auto within = [](int i, int n) -> int { return static_cast<unsigned>(i - 1) <= static_cast<unsigned>(n - 4); };
    if (!(within(c.x, n_.x()) & within(c.y, n_.y()) & within(c.z, n_.z())) || !neighbourhood_observed(c))
      return cell_gradient(g, out);
    if constexpr (kVector) {
      out = central_differences_vector(c);
      return true;
    }
    const std::ptrdiff_t sy = static_cast<std::ptrdiff_t>(sy_), sz = static_cast<std::ptrdiff_t>(sz_);
    const std::int16_t* s = sdf_ + c.base;
    // x-lerp of the row (dy, dz) starting dx voxels from the cell's corner.
    const auto row = [&](int dx, int dy, int dz) {
      const std::int16_t* r = s + dx + dy * sy + dz * sz;
      return lerp_q12(r[0], r[1], c.fx);
    };
    // Rows at x offset 0: y in -1..2 for z in 0..1, and z in -1, 2 for y in 0..1.
    int core[4][2];  // [dy + 1][dz]
    for (int dy = -1; dy <= 2; ++dy)
      for (int dz = 0; dz <= 1; ++dz) core[dy + 1][dz] = row(0, dy, dz);
    const int z_lo[2] = {row(0, 0, -1), row(0, 1, -1)}, z_hi[2] = {row(0, 0, 2), row(0, 1, 2)};
    const int x_plus = lerp_yz(c, row(1, 0, 0), row(1, 1, 0), row(1, 0, 1), row(1, 1, 1));
    const int x_minus = lerp_yz(c, row(-1, 0, 0), row(-1, 1, 0), row(-1, 0, 1), row(-1, 1, 1));
    const int y_plus = lerp_yz(c, core[2][0], core[3][0], core[2][1], core[3][1]);
    const int y_minus = lerp_yz(c, core[0][0], core[1][0], core[0][1], core[1][1]);
    const int z_plus = lerp_yz(c, core[1][1], core[2][1], z_hi[0], z_hi[1]);
    const int z_minus = lerp_yz(c, z_lo[0], z_lo[1], core[1][0], core[2][0]);
    out = Eigen::Vector3f(0.5f * static_cast<float>(x_plus - x_minus), 0.5f * static_cast<float>(y_plus - y_minus),
                          0.5f * static_cast<float>(z_plus - z_minus));
    return true;
  }

  // gradient()'s central differences with vectors of rows. Rows are named by (dy, dz).
  Eigen::Vector3f central_differences_vector(const Cell& c) const {
    const std::ptrdiff_t sy = static_cast<std::ptrdiff_t>(sy_), sz = static_cast<std::ptrdiff_t>(sz_);
    const std::int16_t* s = sdf_ + c.base;
    const auto quad = [](const std::int16_t* p) {  // voxels x - 1 .. x + 2 of a row
      LaneS v;
      std::memcpy(&v, p - 1, sizeof v);
      return __builtin_convertvector(v, LaneI);
    };
    const auto pairs = [](const std::int16_t* a, const std::int16_t* b, const std::int16_t* d, const std::int16_t* e,
                          LaneI& x0, LaneI& x1) {  // voxels x and x + 1 of four rows, a word each
      std::int32_t w[4];
      std::memcpy(&w[0], a, 4);
      std::memcpy(&w[1], b, 4);
      std::memcpy(&w[2], d, 4);
      std::memcpy(&w[3], e, 4);
      const LaneI words{w[0], w[1], w[2], w[3]};
      x0 = voxel_x(words);
      x1 = voxel_x1(words);
    };
    // Rows (0, 0), (1, 0), (0, 1), (1, 1), transposed: column k holds voxel x - 1 + k.
    const LaneI q00 = quad(s), q10 = quad(s + sy), q01 = quad(s + sz), q11 = quad(s + sz + sy);
    const LaneI t0 = __builtin_shufflevector(q00, q10, 0, 4, 1, 5), t1 = __builtin_shufflevector(q01, q11, 0, 4, 1, 5);
    const LaneI t2 = __builtin_shufflevector(q00, q10, 2, 6, 3, 7), t3 = __builtin_shufflevector(q01, q11, 2, 6, 3, 7);
    const LaneI x_m1 = __builtin_shufflevector(t0, t1, 0, 1, 4, 5), x_0 = __builtin_shufflevector(t0, t1, 2, 3, 6, 7);
    const LaneI x_p1 = __builtin_shufflevector(t2, t3, 0, 1, 4, 5), x_p2 = __builtin_shufflevector(t2, t3, 2, 3, 6, 7);
    const LaneI core = lerp_lanes(x_0, x_p1, c.fx);      // the cell's own rows
    const LaneI plus_x = lerp_lanes(x_p1, x_p2, c.fx);   // one voxel on in x
    const LaneI minus_x = lerp_lanes(x_m1, x_0, c.fx);   // one voxel back
    LaneI a0, a1, b0, b1;
    pairs(s - sy, s + sz - sy, s + 2 * sy, s + sz + 2 * sy, a0, a1);  // (-1, 0), (-1, 1), (2, 0), (2, 1)
    const LaneI y_ends = lerp_lanes(a0, a1, c.fx);
    pairs(s - sz, s + sy - sz, s + 2 * sz, s + sy + 2 * sz, b0, b1);  // (0, -1), (1, -1), (0, 2), (1, 2)
    const LaneI z_ends = lerp_lanes(b0, b1, c.fx);
    // Each point's four rows as (y0 z0, y1 z0, y0 z1, y1 z1), as in sample(): the y-lerps take
    // the even rows to the odd ones.
    const LaneI even_x = __builtin_shufflevector(plus_x, minus_x, 0, 2, 4, 6);
    const LaneI odd_x = __builtin_shufflevector(plus_x, minus_x, 1, 3, 5, 7);
    // y + 1: (1, 0), (2, 0), (1, 1), (2, 1); y - 1: (-1, 0), (0, 0), (-1, 1), (0, 1).
    const LaneI even_y = __builtin_shufflevector(core, y_ends, 1, 3, 4, 5);
    const LaneI odd_y = __builtin_shufflevector(core, y_ends, 6, 7, 0, 2);
    // z + 1: (0, 1), (1, 1), (0, 2), (1, 2); z - 1: (0, -1), (1, -1), (0, 0), (1, 0).
    const LaneI even_z = __builtin_shufflevector(core, z_ends, 2, 6, 4, 0);
    const LaneI odd_z = __builtin_shufflevector(core, z_ends, 3, 7, 5, 1);
    const LaneI y_x = lerp_lanes(even_x, odd_x, c.fy);  // +x z0, +x z1, -x z0, -x z1
    const LaneI y_y = lerp_lanes(even_y, odd_y, c.fy);
    const LaneI y_z = lerp_lanes(even_z, odd_z, c.fy);
    const LaneI xy = lerp_lanes(__builtin_shufflevector(y_x, y_y, 0, 2, 4, 6),
                                __builtin_shufflevector(y_x, y_y, 1, 3, 5, 7), c.fz);  // +x, -x, +y, -y
    const LaneI zz = lerp_lanes(y_z, __builtin_shufflevector(y_z, y_z, 1, 0, 3, 2), c.fz);  // +z at 0, -z at 2
    return Eigen::Vector3f(0.5f * static_cast<float>(xy[0] - xy[1]), 0.5f * static_cast<float>(xy[2] - xy[3]),
                           0.5f * static_cast<float>(zz[0] - zz[2]));
  }

 private:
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
