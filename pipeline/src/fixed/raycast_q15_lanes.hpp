#pragma once
// raycast_q15's march on the NEON path: kLanes rays at once, one per vector lane, each lane
// running advance()'s state machine (raycast_q15_march.hpp) with the same arithmetic in the
// same order, so that every ray takes the scalar path's samples and hits, bit for bit. A lane
// whose ray ends takes the next pixel at once (rays do not wait for the slowest of a group), so
// the lanes stay busy. The rays are set up by Rays (raycast_q15_rays.hpp); march_lanes
// (raycast_q15_neon.cpp) hands them to lanes and writes the hits' vertices.
// Private to the kernel, and to little-endian aarch64 (the lane loads are asm, lanes numbered as
// loaded): raycast_q15_neon.cpp is its only includer. x86 keeps the interleaved march: with 16
// vector registers the lane state spills, and the same lanes there ran slower.
//
// Overflow behaviour: as raycast_q15.hpp's; voxel indices are int32 lanes, so the volume must
// hold fewer than 2^31 voxels (fits_lanes()), and lanes that do not sample index voxel 0.
#include <arm_neon.h>

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/volume.hpp"
#include "raycast_q15_volume.hpp"

namespace sf::pipe::raycast_q15_detail {

// Calls f(std::integral_constant<int, i>) for i < kLanes: lane indices as constants.
template <class F, int... kI>
inline __attribute__((always_inline)) void for_each_lane(F&& f, std::integer_sequence<int, kI...>) {
  (f(std::integral_constant<int, kI>{}), ...);
}
template <class F>
inline __attribute__((always_inline)) void for_each_lane(F&& f) {
  for_each_lane(f, std::make_integer_sequence<int, kLanes>{});
}

inline __attribute__((always_inline)) bool any(LaneI mask) {
  return vmaxvq_u32(vreinterpretq_u32_s32(mask)) != 0;  // one reduction, one move
}
// lerp_q12 per lane. SRSRA adds 2^11, shifts and accumulates in one instruction: the same bits,
// as (b - a) * f stays below 2^28 in magnitude.
inline __attribute__((always_inline)) LaneI lerp_lanes(LaneI a, LaneI b, LaneI f) {
  return vrsraq_n_s32(a, vmulq_s32(vsubq_s32(b, a), f), kFracBits);
}
// Words that each hold two voxels (x, x + 1) of a row, voxel x in the low half: voxel x's
// lane and voxel x + 1's, sign-extended.
inline __attribute__((always_inline)) LaneI voxel_x(LaneI pairs) { return (pairs << 16) >> 16; }
inline __attribute__((always_inline)) LaneI voxel_x1(LaneI pairs) { return pairs >> 16; }

// The volume as raw arrays for lanes of voxel indices.
struct LaneVolume {
  const std::int16_t* sdf;
  const std::uint8_t* weight;
  const std::uint8_t* skip;
  const std::uint8_t* super_skip;
  std::int32_t nx, ny, sz;  // voxels per row, rows per slice, voxels per slice
  std::int32_t bx, by;      // bricks per row and per column
  std::int32_t sx, sy;      // super-bricks likewise
  float lim_x, lim_y, lim_z;

  LaneVolume(const TsdfVolume& v, const BrickGrid& b)
      : sdf(v.sdf_data()),
        weight(v.weight_data()),
        skip(b.skip_data()),
        super_skip(b.super_skip_data()),
        nx(v.resolution().x()),
        ny(v.resolution().y()),
        sz(v.resolution().x() * v.resolution().y()),
        bx(b.dims().x()),
        by(b.dims().y()),
        sx(b.super_dims().x()),
        sy(b.super_dims().y()),
        lim_x(static_cast<float>(v.resolution().x() - 1)),
        lim_y(static_cast<float>(v.resolution().y() - 1)),
        lim_z(static_cast<float>(v.resolution().z() - 1)) {}

  static bool fits_lanes(const TsdfVolume& v) { return v.voxel_count() < (std::size_t{1} << 31); }

  // Each lane's byte at flags[index].
  static inline __attribute__((always_inline)) LaneI gather_u8(const std::uint8_t* flags, LaneI index) {
    LaneI out;
    for (int i = 0; i < kLanes; ++i) out[i] = flags[index[i]];
    return out;
  }
  // Lane kLane of r0..r3: the four rows' words at p, p + down, then back, then down again
  // (bytes), each loaded straight into its lane, the pointer stepping to the next row as it
  // loads: four instructions a lane. No operand tells the compiler that the asm reads the volume
  // (an "m" operand for it costs instructions). Safe because nothing in raycast_q15_neon.cpp
  // writes the volume and it is built without LTO (pipeline/CMakeLists.txt), so no store to
  // the volume can be moved past these loads; load_weights relies on the same.
  // (Functions of their own, not asm in the lanes' lambdas: Clang 14 rejects asm operands that a
  // lambda captures.)
  template <int kLane>
  static inline __attribute__((always_inline)) void load_rows(const char* p, std::ptrdiff_t down, std::ptrdiff_t back,
                                                              int32x4_t& r0, int32x4_t& r1, int32x4_t& r2,
                                                              int32x4_t& r3) {
    asm("ld1 {%[r0].s}[%c[i]], [%[p]], %[down]\n\t"
        "ld1 {%[r1].s}[%c[i]], [%[p]], %[back]\n\t"
        "ld1 {%[r2].s}[%c[i]], [%[p]], %[down]\n\t"
        "ld1 {%[r3].s}[%c[i]], [%[p]]"
        : [r0] "+w"(r0), [r1] "+w"(r1), [r2] "+w"(r2), [r3] "+w"(r3), [p] "+r"(p)
        : [i] "i"(kLane), [down] "r"(down), [back] "r"(back));
  }
  // The same for one lane's four pairs of weights, into halfwords kFirst .. kFirst + 3 of w.
  template <int kFirst>
  static inline __attribute__((always_inline)) void load_weights(const std::uint8_t* p, std::ptrdiff_t down,
                                                                 std::ptrdiff_t back, uint16x8_t& w) {
    asm("ld1 {%[w].h}[%c[h0]], [%[p]], %[down]\n\t"
        "ld1 {%[w].h}[%c[h1]], [%[p]], %[back]\n\t"
        "ld1 {%[w].h}[%c[h2]], [%[p]], %[down]\n\t"
        "ld1 {%[w].h}[%c[h3]], [%[p]]"
        : [w] "+w"(w), [p] "+r"(p)
        : [h0] "i"(kFirst), [h1] "i"(kFirst + 1), [h2] "i"(kFirst + 2), [h3] "i"(kFirst + 3), [down] "r"(down),
          [back] "r"(back));
  }
  // The four rows of each lane's cell (y, z), (y + 1, z), (y, z + 1), (y + 1, z + 1), each as
  // its two voxels (x, x + 1) in one int32 word, voxel x in the low half.
  inline __attribute__((always_inline)) void gather_rows(LaneI base, LaneI rows[4]) const {
    // Every lane of the four rows is loaded below: the empty asm gives them their registers
    // without an instruction to clear them first.
    int32x4_t r0, r1, r2, r3;
    asm("" : "=w"(r0), "=w"(r1), "=w"(r2), "=w"(r3));
    const std::ptrdiff_t down = 2 * static_cast<std::ptrdiff_t>(nx);         // bytes: row y to y + 1
    const std::ptrdiff_t back = 2 * (static_cast<std::ptrdiff_t>(sz) - nx);  // row y + 1 to (y, z + 1)
    static_assert(kLanes == 4);
    load_rows<0>(reinterpret_cast<const char*>(sdf + base[0]), down, back, r0, r1, r2, r3);
    load_rows<1>(reinterpret_cast<const char*>(sdf + base[1]), down, back, r0, r1, r2, r3);
    load_rows<2>(reinterpret_cast<const char*>(sdf + base[2]), down, back, r0, r1, r2, r3);
    load_rows<3>(reinterpret_cast<const char*>(sdf + base[3]), down, back, r0, r1, r2, r3);
    rows[0] = (LaneI)r0;
    rows[1] = (LaneI)r1;
    rows[2] = (LaneI)r2;
    rows[3] = (LaneI)r3;
  }
  // Volume::observed_at for each lane's cell base: all eight corner weights non-zero.
  inline __attribute__((always_inline)) LaneI observed(LaneI base) const {
    // Lane i's four rows of two weights go to halfwords 4 (i % 2) + r of half i / 2, as gather_rows
    // loads them; lane i is then observed when its 8 bytes, one 64-bit element, hold no zero.
    uint16x8_t half[2];  // every halfword loaded below (as gather_rows' rows)
    asm("" : "=w"(half[0]), "=w"(half[1]));
    const std::ptrdiff_t down = nx, back = static_cast<std::ptrdiff_t>(sz) - nx;  // bytes
    load_weights<0>(weight + base[0], down, back, half[0]);
    load_weights<4>(weight + base[1], down, back, half[0]);
    load_weights<0>(weight + base[2], down, back, half[1]);
    load_weights<4>(weight + base[3], down, back, half[1]);
    const uint8x16_t zero_lo = vceqzq_u8(vreinterpretq_u8_u16(half[0]));
    const uint8x16_t zero_hi = vceqzq_u8(vreinterpretq_u8_u16(half[1]));
    const uint64x2_t unseen_lo = vtstq_u64(vreinterpretq_u64_u8(zero_lo), vreinterpretq_u64_u8(zero_lo));
    const uint64x2_t unseen_hi = vtstq_u64(vreinterpretq_u64_u8(zero_hi), vreinterpretq_u64_u8(zero_hi));
    return (LaneI)vmvnq_u32(vuzp1q_u32(vreinterpretq_u32_u64(unseen_lo), vreinterpretq_u32_u64(unseen_hi)));
  }
};

// Volume::sample per lane: the four rows' x-lerps, then y, then z.
inline __attribute__((always_inline)) LaneI sample_lanes(const LaneVolume& vol, LaneI base, LaneI fx, LaneI fy,
                                                         LaneI fz) {
  LaneI row[4];
  vol.gather_rows(base, row);
  for (int r = 0; r < 4; ++r) row[r] = lerp_lanes(voxel_x(row[r]), voxel_x1(row[r]), fx);
  return lerp_lanes(lerp_lanes(row[0], row[1], fy), lerp_lanes(row[2], row[3], fy), fz);
}

// The hot state of kLanes marches (March's fields as lanes; masks are 0 or -1).
struct Lanes {
  LaneF t, t_max, t_previous, t_hit;
  LaneF dgx, dgy, dgz, inv_x, inv_y, inv_z;
  LaneI previous, previous_base;
  LaneI have_previous, previous_checked, running;
  LaneI hit, miss;  // set by step_lanes() for the lanes whose ray ended
  // Cold: each lane's pixel (index in the map) and direction, for its vertex when its ray ends.
  LaneI pixel;
  LaneF dirx, diry, dirz;
};

struct LaneConstants {
  float g0x, g0y, g0z;
  float far_step, near_step, nudge;
};

// block_exit for the lanes, the super-brick's where super is set.
inline __attribute__((always_inline)) LaneF block_exit_lanes(const Lanes& s, const LaneConstants& k, LaneI cx, LaneI cy,
                                                             LaneI cz, LaneI super) {
  constexpr int kBrick = BrickGrid::kSize, kSuper = BrickGrid::kSize << BrickGrid::kSuperShift;
  const LaneI size = pick(super, broadcast(kSuper), broadcast(kBrick));
  const LaneI low = ~(size - 1);  // (c >> shift) * size for c >= 0
  const LaneF ex = __builtin_convertvector(s.dgx > 0.0f ? (cx & low) + size : (cx & low), LaneF);
  const LaneF ey = __builtin_convertvector(s.dgy > 0.0f ? (cy & low) + size : (cy & low), LaneF);
  const LaneF ez = __builtin_convertvector(s.dgz > 0.0f ? (cz & low) + size : (cz & low), LaneF);
  const LaneF tx = (ex - k.g0x) * s.inv_x, ty = (ey - k.g0y) * s.inv_y, tz = (ez - k.g0z) * s.inv_z;
  const LaneF tyz = tz < ty ? tz : ty;  // std::min(a, b) is b < a ? b : a
  return (tyz < tx ? tyz : tx) + k.nudge;
}

// One advance() of every running lane; sets hit (with t_hit) and miss for the rays that ended.
inline __attribute__((always_inline)) void step_lanes(const LaneVolume& vol, const LaneConstants& k, Lanes& s) {
  constexpr float kInvRaw = 1.0f / static_cast<float>(Voxel::kMaxRaw);
  const LaneI in_range = s.running & (s.t < s.t_max);
  LaneI miss = s.running & ~in_range;
  const LaneF gx = k.g0x + s.t * s.dgx, gy = k.g0y + s.t * s.dgy, gz = k.g0z + s.t * s.dgz;
  const LaneI inside =
      in_range & (gx >= 0.0f) & (gy >= 0.0f) & (gz >= 0.0f) & (gx < vol.lim_x) & (gy < vol.lim_y) & (gz < vol.lim_z);
  LaneI far = in_range & ~inside;  // lanes that step far_step with no previous sample
  LaneF t_next = s.t;
  LaneI update = LaneI{};  // lanes that keep their sample as the previous one
  LaneI f = LaneI{}, base = LaneI{};
  LaneI hit = LaneI{};
  if (any(inside)) {
    const LaneF px = pick(inside, gx, LaneF{}), py = pick(inside, gy, LaneF{}), pz = pick(inside, gz, LaneF{});
    const LaneI cx = __builtin_convertvector(px, LaneI), cy = __builtin_convertvector(py, LaneI),
                cz = __builtin_convertvector(pz, LaneI);
    const LaneI fx = __builtin_convertvector((px - __builtin_convertvector(cx, LaneF)) * kFracScale, LaneI);
    const LaneI fy = __builtin_convertvector((py - __builtin_convertvector(cy, LaneF)) * kFracScale, LaneI);
    const LaneI fz = __builtin_convertvector((pz - __builtin_convertvector(cz, LaneF)) * kFracScale, LaneI);
    constexpr int kShift = BrickGrid::kShift, kSuperShift = BrickGrid::kShift + BrickGrid::kSuperShift;
    const LaneI brick = ((cz >> kShift) * vol.by + (cy >> kShift)) * vol.bx + (cx >> kShift);
    const LaneI skip = inside & (LaneVolume::gather_u8(vol.skip, brick) != 0);
    const LaneI after_negative = s.have_previous & (s.previous < 0);
    if (any(skip)) {
      miss |= skip & after_negative;  // a valid positive sample comes next in raycast()
      const LaneI jump = skip & ~after_negative;
      const LaneI super_brick = ((cz >> kSuperShift) * vol.sy + (cy >> kSuperShift)) * vol.sx + (cx >> kSuperShift);
      const LaneI super = LaneVolume::gather_u8(vol.super_skip, pick(jump, super_brick, LaneI{})) != 0;
      const LaneF exit = block_exit_lanes(s, k, cx, cy, cz, super);
      const LaneF nudged = s.t + k.nudge;
      t_next = pick(jump, exit < nudged ? nudged : exit, t_next);
      s.have_previous &= ~jump;
    }
    const LaneI sampled = inside & ~skip;
    if (any(sampled)) {
      base = pick(sampled, (cz * vol.ny + cy) * vol.nx + cx, LaneI{});
      f = sample_lanes(vol, base, fx, fy, fz);
      const LaneI negative = sampled & (f <= 0), positive = sampled & ~negative;
      const LaneI behind = positive & after_negative;  // left a surface from behind, if observed
      const LaneI needs_observed = negative | behind;
      const LaneI observed = any(needs_observed) ? vol.observed(base) : LaneI{};
      const LaneI crossing = negative & observed & s.have_previous & (s.previous > 0);
      const LaneI needs_previous = crossing & ~s.previous_checked;
      const LaneI previous_observed = any(needs_previous) ? vol.observed(s.previous_base) : LaneI{};
      hit = crossing & (s.previous_checked | previous_observed);
      miss |= behind & observed;
      far |= (negative & ~observed) | (behind & ~observed);
      const LaneI keep_negative = negative & observed & ~hit, keep_positive = positive & ~behind;
      update = keep_negative | keep_positive;
      s.previous_checked = pick(keep_negative, broadcast(-1), pick(keep_positive, LaneI{}, s.previous_checked));
      if (any(hit)) {
        const LaneF ff = __builtin_convertvector(f, LaneF);
        const LaneF fd = __builtin_convertvector(pick(hit, f - s.previous, broadcast(-1)), LaneF);
        s.t_hit = pick(hit, s.t - (s.t - s.t_previous) * ff / fd, s.t_hit);
      }
    }
  }
  const LaneF magnitude = __builtin_convertvector(f < 0 ? -f : f, LaneF) * kInvRaw * k.far_step;
  const LaneF band_step = k.near_step < magnitude ? magnitude : k.near_step;  // std::max(near, magnitude)
  t_next = pick(update, s.t + band_step, t_next);
  t_next = pick(far, s.t + k.far_step, t_next);
  s.t_previous = pick(update, s.t, s.t_previous);
  s.previous = pick(update, f, s.previous);
  s.previous_base = pick(update, base, s.previous_base);
  s.have_previous = pick(update, broadcast(-1), pick(far, LaneI{}, s.have_previous));
  s.t = t_next;
  s.hit = hit;
  s.miss = miss;
}

}  // namespace sf::pipe::raycast_q15_detail
