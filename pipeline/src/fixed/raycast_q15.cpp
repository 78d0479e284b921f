#include "pipeline/fixed/raycast_q15.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>

#include "pipeline/fixed/maps_fast.hpp"
#include "pipeline/kernels/maps_shared.hpp"

#include "raycast_q15_lanes.hpp"
#include "raycast_q15_march.hpp"
#include "raycast_q15_rays.hpp"

namespace sf::pipe {
namespace {

using raycast_q15_detail::LaneConstants;
using raycast_q15_detail::Lanes;
using raycast_q15_detail::LaneVolume;
using raycast_q15_detail::March;
using raycast_q15_detail::MarchParams;
using raycast_q15_detail::Rays;
using raycast_q15_detail::Volume;

// Pixels in 8x8 tiles, x fastest within a tile, then tiles x fastest: neighbouring rays read
// the same voxels, which then stay in cache (the volume is x-fastest, so a ray's z neighbours
// are a slice apart).
class TileOrder {
 public:
  static constexpr int kTile = 8;
  static constexpr int kGroup = raycast_q15_detail::kLanes;  // pixels of a tile row at a time
  TileOrder(int width, int height) : width_(width), height_(height) {}
  // The next pixels (u0 + i, v), i < count.
  bool next(int& u0, int& v, int& count) {
    if (width_ <= 0 || tv_ >= height_) return false;
    const int row_end = std::min(tu_ + kTile, width_);
    u0 = tu_ + du_;
    v = tv_ + dv_;
    count = std::min(kGroup, row_end - u0);
    du_ += count;
    if (tu_ + du_ < row_end) return true;
    du_ = 0;
    if (++dv_ < std::min(kTile, height_ - tv_)) return true;
    dv_ = 0;
    tu_ += kTile;
    if (tu_ >= width_) {
      tu_ = 0;
      tv_ += kTile;
    }
    return true;
  }

 private:
  int width_, height_;
  int tu_ = 0, tv_ = 0, du_ = 0, dv_ = 0;
};

#if defined(__ARM_NEON)
using raycast_q15_detail::for_each_lane;
using raycast_q15_detail::LaneF;
using raycast_q15_detail::LaneI;
using raycast_q15_detail::LaneMath;
using raycast_q15_detail::RaySetUp;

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
    vst4q_f32(reinterpret_cast<float*>(head), (float32x4x4_t{{(float32x4_t)r.t0, (float32x4_t)r.t1,
                                                              (float32x4_t)r.dg[0], (float32x4_t)r.dg[1]}}));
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

// Every pixel's ray, raycast_q15_detail::kLanes at a time (raycast_q15_lanes.hpp); rays sets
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
    if (!raycast_q15_detail::any(running)) break;
    for (int g = 0; g < kGroups; ++g) raycast_q15_detail::step_lanes(vol, k, s[g]);
    for (int g = 0; g < kGroups; ++g)
      if (raycast_q15_detail::any(s[g].hit | s[g].miss)) retire(s[g]);
  }
}

#endif  // __ARM_NEON

// The normals from the vertices, kNormalSpacing pixels either side (compute_normal_map_fast), and
// a vertex without a normal dropped: the maps' invariant is a valid vertex exactly where there
// is a valid normal.
constexpr int kNormalSpacing = 2;
void normals_from_vertices(SurfaceMaps& out, SimdPath path) {
  compute_normal_map_fast(std::as_const(out.vertices).view(), out.normals.view(), path, kNormalSpacing);
  Eigen::Vector3f* vertices = out.vertices.data();
  const Eigen::Vector3f* normals = out.normals.data();
  std::size_t i = 0;
#if defined(__ARM_NEON)
  // Four pixels a step, branch-free (invalid_point() is NaN in every coordinate); a mask only,
  // so every path gets the same maps.
  const float32x4_t nan = vdupq_n_f32(invalid_point().x());
  for (; path == SimdPath::neon && i + 4 <= out.vertices.size(); i += 4) {
    const float32x4_t nx = vld3q_f32(normals[i].data()).val[0];
    const uint32x4_t keep = vceqq_f32(nx, nx);  // false for NaN
    float32x4x3_t v = vld3q_f32(vertices[i].data());
    for (int k = 0; k < 3; ++k) v.val[k] = vbslq_f32(keep, v.val[k], nan);
    vst3q_f32(vertices[i].data(), v);
  }
#endif
  for (; i < out.vertices.size(); ++i)
    if (!is_valid(normals[i])) vertices[i] = invalid_point();
}

}  // namespace

RaycastQ15Stats raycast_q15(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                            const Pose& T_volume_from_cam, float near_m, float far_m, const RaycastConfig& config,
                            SurfaceMaps& out, SimdPath path, const RayDepthHint* hint, bool bound_by_bricks) {
  const Eigen::Vector3f& h = volume.voxel_size();
  MarchParams mp;
  mp.far_step = volume.truncation() * config.step_fraction_of_truncation;
  mp.near_step = 0.5f * h.minCoeff();
  mp.nudge = 1e-3f * h.minCoeff();
  Rays rays(volume, bricks, K, T_volume_from_cam, near_m, far_m, hint, bound_by_bricks, out);
  const Volume& vol = rays.volume();
  RaycastQ15Stats& stats = rays.stats();

#if defined(__ARM_NEON)
  // NEON marches a vector of rays (raycast_q15_lanes.hpp).
  if (path == SimdPath::neon && LaneVolume::fits_lanes(volume)) {
    const LaneVolume lane_volume(volume, bricks);
    const Eigen::Vector3f& g0 = rays.grid_origin();
    const LaneConstants k{g0.x(), g0.y(), g0.z(), mp.far_step, mp.near_step, mp.nudge};
    march_lanes(lane_volume, k, out.width(), out.height(), rays, out);
    normals_from_vertices(out, path);
    return stats;
  }
#endif

  // The scalar and x86 paths: TileOrder's groups, the rays of a group marching interleaved, one
  // step each in turn; the x86 SIMD paths set rays up in vector lanes and sample with SSE2.
  const bool vector = path != SimdPath::scalar && Volume::has_vector_sample();
  TileOrder order(out.width(), out.height());
  March lanes[TileOrder::kGroup];
  March* const lane_slots[TileOrder::kGroup] = {&lanes[0], &lanes[1], &lanes[2], &lanes[3]};
  static_assert(TileOrder::kGroup == 4);
  int u0 = 0, v = 0, count = 0;
  while (order.next(u0, v, count)) {
    if (vector)
      rays.start_lanes(u0, v, count, lane_slots);
    else
      for (int i = 0; i < count; ++i) rays.start(u0 + i, v, lanes[i]);
    bool running = true;
    while (running) {
      running = false;
      for (int i = 0; i < count; ++i) {
        if (lanes[i].state != March::kRunning) continue;
        if (vector)
          advance<true>(vol, mp, lanes[i]);
        else
          advance<false>(vol, mp, lanes[i]);
        running = running || lanes[i].state == March::kRunning;
      }
    }
    for (int i = 0; i < count; ++i) rays.finish(lanes[i]);
  }
  normals_from_vertices(out, path);
  return stats;
}

}  // namespace sf::pipe
