#include "pipeline/fixed/raycast_q15.hpp"

#include <algorithm>
#include <cstddef>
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
using raycast_q15_detail::LaneMath;
using raycast_q15_detail::RaySetUp;

// Lane i of s takes lane j of the set-up r, pixel (u, v), with no previous sample (restart()'s).
inline __attribute__((always_inline)) void load_lane(Lanes& s, int i, const RaySetUp<LaneMath>& r, int j, int u,
                                                     int v) {
  s.t[i] = r.t0[j];
  s.t_max[i] = r.t1[j];
  s.dgx[i] = r.dg[0][j];
  s.dgy[i] = r.dg[1][j];
  s.dgz[i] = r.dg[2][j];
  s.inv_x[i] = r.inv_dg[0][j];
  s.inv_y[i] = r.inv_dg[1][j];
  s.inv_z[i] = r.inv_dg[2][j];
  s.dirx[i] = r.dir[0][j];
  s.diry[i] = r.dir[1][j];
  s.dirz[i] = r.dir[2][j];
  s.u[i] = u;
  s.v[i] = v;
  s.previous[i] = 0;
  s.have_previous[i] = 0;
  s.previous_checked[i] = 0;
  s.running[i] = -1;
}

// Every pixel's ray, raycast_q15_detail::kLanes at a time (raycast_q15_lanes.hpp); rays sets
// them up and writes their pixels.
inline void march_lanes(const LaneVolume& vol, const LaneConstants& k, int width, int height, Rays& rays) {
  constexpr int kLanes = raycast_q15_detail::kLanes;
  // Two independent groups of lanes, stepped in turn: a step waits on its own gathers, and the
  // other group's step overlaps that wait (one group alone was 35% slower than the scalar
  // interleaved march on x86).
  constexpr int kGroups = 2;
  TileOrder order(width, height);
  Lanes s[kGroups] = {};
  // Rays are set up a group of pixels at a time (Rays::set_up_group) and handed out to lanes one
  // by one, straight from the set-up's vectors.
  RaySetUp<LaneMath> pending;
  int pending_u0 = 0, pending_v = 0, pending_count = 0, pending_next = 0;
  // Lane i of `lanes` takes the next ray that needs marching; false when the pixels are used up.
  const auto refill = [&](Lanes& lanes, int i) {
    for (;;) {
      if (pending_next == pending_count) {
        if (!order.next(pending_u0, pending_v, pending_count)) return false;
        pending_next = 0;
        if (!rays.set_up_group(pending_u0, pending_v, pending_count, pending)) {
          for (int j = 0; j < pending_count; ++j) rays.finish_miss(pending_u0 + j, pending_v);
          pending_next = pending_count;
          continue;
        }
      }
      const int j = pending_next++;
      if (pending.marched[j]) {
        load_lane(lanes, i, pending, j, pending_u0 + j, pending_v);
        return true;
      }
      rays.finish_miss(pending_u0 + j, pending_v);
    }
  };
  // Lanes of a group whose ray ended: the pixel is written and the lane takes the next ray.
  const auto retire = [&](Lanes& lanes) {
#pragma GCC unroll 4
    for (int i = 0; i < kLanes; ++i) {
      if (!(lanes.hit[i] | lanes.miss[i])) continue;
      rays.finish(lanes.u[i], lanes.v[i], lanes.hit[i] != 0, lanes.t_hit[i],
                  Eigen::Vector3f(lanes.dirx[i], lanes.diry[i], lanes.dirz[i]));
      lanes.running[i] = 0;
      refill(lanes, i);
    }
  };
  for (int g = 0; g < kGroups; ++g)
#pragma GCC unroll 4
    for (int i = 0; i < kLanes; ++i) refill(s[g], i);
  for (;;) {
    raycast_q15_detail::LaneI running{};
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
    march_lanes(lane_volume, k, out.width(), out.height(), rays);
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
