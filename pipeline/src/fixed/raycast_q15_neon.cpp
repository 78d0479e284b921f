// raycast_q15's NEON path: the rays march four at a time, one per vector lane
// (raycast_q15_lanes.hpp), handed out as the vector set-up (Rays::set_up_group) makes them; a
// hit's vertex is written from its lane. Then the normals, and the vertices without one dropped
// four pixels a step. Little-endian aarch64 only (the lanes' asm loads number lanes as loaded).
// Built without FP contraction, so that the lanes round as the scalar march does, and without LTO,
// for that asm (pipeline/CMakeLists.txt).
#if defined(__aarch64__) && defined(__AARCH64EL__)
#include <arm_neon.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <utility>

#include "pipeline/fixed/maps_fast.hpp"
#include "pipeline/kernels/maps_shared.hpp"

#include "raycast_q15_lanes.hpp"
#include "raycast_q15_march.hpp"
#include "raycast_q15_paths.hpp"
#include "raycast_q15_rays.hpp"
#include "raycast_q15_tile_order.hpp"

namespace sf::pipe::raycast_q15_detail {
namespace {

// Bit i set where lane i of a mask (0 or -1 lanes) is set.
inline __attribute__((always_inline)) unsigned lane_bits(LaneI mask) {
  const uint32x4_t bit = {1u, 2u, 4u, 8u};
  return vaddvq_u32(vandq_u32((uint32x4_t)mask, bit));
}

// The rays of one set-up group (Rays::set_up_group), each as three vectors of its lane's
// fields, stored with three interleaving stores: a lane takes a ray with three loads, whatever
// its index in the group.
struct PendingRays {
  float32x4_t head[4];   // t0, t1, dgx, dgy
  float32x4_t slope[4];  // dgz, inv_x, inv_y, inv_z
  float32x4_t tail[4];   // dirx, diry, dirz, pixel index (int32 bits)
  unsigned marched = 0;  // bit j: ray j is to be marched
  void store(const RaySetUp<LaneMath>& r, LaneI pixel, int count) {
    vst4q_f32(reinterpret_cast<float*>(head),
              (float32x4x4_t{{(float32x4_t)r.t0, (float32x4_t)r.t1, (float32x4_t)r.dg[0], (float32x4_t)r.dg[1]}}));
    vst4q_f32(reinterpret_cast<float*>(slope), (float32x4x4_t{{(float32x4_t)r.dg[2], (float32x4_t)r.inv_dg[0],
                                                               (float32x4_t)r.inv_dg[1], (float32x4_t)r.inv_dg[2]}}));
    vst4q_f32(reinterpret_cast<float*>(tail), (float32x4x4_t{{(float32x4_t)r.dir[0], (float32x4_t)r.dir[1],
                                                              (float32x4_t)r.dir[2], vreinterpretq_f32_s32(pixel)}}));
    marched = lane_bits(r.marched) & ((1u << count) - 1u);
  }
};

// Every vertex of the map invalid, four a step.
inline void fill_invalid(Image<Eigen::Vector3f>& vertices) {
  float* p = vertices.data()->data();
  std::size_t i = 0;
  const float32x4_t nan = vdupq_n_f32(invalid_point().x());
  for (; i + 4 <= vertices.size(); i += 4) vst1q_f32_x3(p + 3 * i, (float32x4x3_t{{nan, nan, nan}}));
  for (; i < vertices.size(); ++i) vertices.data()[i] = invalid_point();
}

// Lane kLane of s takes ray j of p, with no previous sample (restart()'s). The lanes live in
// memory (two groups of them are more state than there are registers), so each field is one
// 32-bit load and one store at fixed offsets from the ray and from the lane.
template <int kLane>
inline __attribute__((always_inline)) void load_lane(Lanes& s, const PendingRays& p, int j) {
  char* const lane = reinterpret_cast<char*>(&s) + 4 * kLane;
  const char* const ray = reinterpret_cast<const char*>(&p.head[j]);
  constexpr std::size_t kSlope = offsetof(PendingRays, slope) - offsetof(PendingRays, head);
  constexpr std::size_t kTail = offsetof(PendingRays, tail) - offsetof(PendingRays, head);
  const auto copy = [&](std::size_t field, std::size_t from) { std::memcpy(lane + field, ray + from, 4); };
  const auto set = [&](std::size_t field, std::int32_t value) { std::memcpy(lane + field, &value, 4); };
  copy(offsetof(Lanes, t), 0);
  copy(offsetof(Lanes, t_max), 4);
  copy(offsetof(Lanes, dgx), 8);
  copy(offsetof(Lanes, dgy), 12);
  copy(offsetof(Lanes, dgz), kSlope);
  copy(offsetof(Lanes, inv_x), kSlope + 4);
  copy(offsetof(Lanes, inv_y), kSlope + 8);
  copy(offsetof(Lanes, inv_z), kSlope + 12);
  copy(offsetof(Lanes, dirx), kTail);
  copy(offsetof(Lanes, diry), kTail + 4);
  copy(offsetof(Lanes, dirz), kTail + 8);
  copy(offsetof(Lanes, pixel), kTail + 12);
  set(offsetof(Lanes, previous), 0);
  set(offsetof(Lanes, have_previous), 0);
  set(offsetof(Lanes, previous_checked), 0);
  set(offsetof(Lanes, running), -1);
}

// Every pixel's ray, kLanes at a time (raycast_q15_lanes.hpp); rays sets
// them up. The map starts invalid and a ray that hits writes its vertex (Rays::finish's
// arithmetic, in lanes: the same bits, this file being built without FP contraction), so the
// pixels that miss cost nothing.
inline void march_lanes(const LaneVolume& vol, const LaneConstants& k, int width, int height, Rays& rays,
                        SurfaceMaps& out) {
  // Two independent groups of lanes, stepped in turn: a step waits on its own gathers, and the
  // other group's step overlaps that wait (one group alone was 35% slower than the scalar
  // interleaved march on x86).
  constexpr int kGroups = 2;
  fill_invalid(out.vertices);
  float* const vertices = out.vertices.data()->data();
  const Eigen::Vector3f& origin = rays.origin();
  TileOrder order(width, height);
  Lanes s[kGroups] = {};
  PendingRays pending;
  const LaneI column = {0, 1, 2, 3};
  // Lane kLane of `lanes` takes the next ray that needs marching; false when the pixels are
  // used up.
  const auto refill = [&](Lanes& lanes, auto lane) {
    while (pending.marched == 0) {
      int u0 = 0, v = 0, count = 0;
      if (!order.next(u0, v, count)) return false;
      RaySetUp<LaneMath> r;
      if (rays.set_up_group(u0, v, count, r)) pending.store(r, v * width + u0 + column, count);
    }
    const int j = __builtin_ctz(pending.marched);
    pending.marched &= pending.marched - 1;
    load_lane<decltype(lane)::value>(lanes, pending, j);
    return true;
  };
  // Lanes of a group whose ray ended: a hit writes its vertex, and the lane takes the next ray.
  const auto retire = [&](Lanes& lanes) {
    const unsigned ended = lane_bits(lanes.hit | lanes.miss), hit = lane_bits(lanes.hit);
    const LaneF x = origin.x() + lanes.t_hit * lanes.dirx, y = origin.y() + lanes.t_hit * lanes.diry,
                z = origin.z() + lanes.t_hit * lanes.dirz;
    for_each_lane([&](auto lane) {
      constexpr int i = decltype(lane)::value;
      if (!(ended & (1u << i))) return;
      if (hit & (1u << i)) {
        float* p = vertices + 3 * static_cast<std::ptrdiff_t>(lanes.pixel[i]);
        p[0] = x[i];
        p[1] = y[i];
        p[2] = z[i];
      }
      lanes.running[i] = 0;
      refill(lanes, lane);
    });
  };
  for (int g = 0; g < kGroups; ++g) for_each_lane([&](auto lane) { refill(s[g], lane); });
  for (;;) {
    LaneI running{};
    for (int g = 0; g < kGroups; ++g) running |= s[g].running;
    if (!any(running)) break;
    for (int g = 0; g < kGroups; ++g) step_lanes(vol, k, s[g]);
    for (int g = 0; g < kGroups; ++g)
      if (any(s[g].hit | s[g].miss)) retire(s[g]);
  }
}

// drop_vertices_without_normal, four pixels a step, branch-free (invalid_point() is NaN in every
// coordinate), the tail by the shared loop.
void drop_vertices_without_normal_neon(SurfaceMaps& out) {
  Eigen::Vector3f* vertices = out.vertices.data();
  const Eigen::Vector3f* normals = out.normals.data();
  const float32x4_t nan = vdupq_n_f32(invalid_point().x());
  std::size_t i = 0;
  for (; i + 4 <= out.vertices.size(); i += 4) {
    const float32x4_t nx = vld3q_f32(normals[i].data()).val[0];
    const uint32x4_t keep = vceqq_f32(nx, nx);  // false for NaN
    float32x4x3_t v = vld3q_f32(vertices[i].data());
    for (int k = 0; k < 3; ++k) v.val[k] = vbslq_f32(keep, v.val[k], nan);
    vst3q_f32(vertices[i].data(), v);
  }
  drop_vertices_without_normal(out, i);
}

}  // namespace

bool raycast_q15_neon(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                      const Pose& T_volume_from_cam, float near_m, float far_m, const RaycastConfig& config,
                      const RayDepthHint* hint, bool bound_by_bricks, SurfaceMaps& out, RaycastQ15Stats& stats) {
  if (!LaneVolume::fits_lanes(volume)) return false;
  const MarchParams mp = march_params(volume, config);
  Rays rays(volume, bricks, K, T_volume_from_cam, near_m, far_m, hint, bound_by_bricks, out);
  const LaneVolume lane_volume(volume, bricks);
  const Eigen::Vector3f& g0 = rays.grid_origin();
  const LaneConstants k{g0.x(), g0.y(), g0.z(), mp.far_step, mp.near_step, mp.nudge};
  march_lanes(lane_volume, k, out.width(), out.height(), rays, out);
  compute_normal_map_fast(std::as_const(out.vertices).view(), out.normals.view(), SimdPath::neon, kNormalSpacing);
  drop_vertices_without_normal_neon(out);
  stats = rays.stats();
  return true;
}

}  // namespace sf::pipe::raycast_q15_detail

#endif  // little-endian aarch64
