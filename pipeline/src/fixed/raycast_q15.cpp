#include "pipeline/fixed/raycast_q15.hpp"

#include <algorithm>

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
// Lane i of s takes ray m's interval and direction, with no previous sample (restart()'s).
inline __attribute__((always_inline)) void load_lane(Lanes& s, int i, const March& m) {
  s.t[i] = m.t;
  s.t_max[i] = m.t_max;
  s.dgx[i] = m.ray.dg.x();
  s.dgy[i] = m.ray.dg.y();
  s.dgz[i] = m.ray.dg.z();
  s.inv_x[i] = m.ray.inv_dg.x();
  s.inv_y[i] = m.ray.inv_dg.y();
  s.inv_z[i] = m.ray.inv_dg.z();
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
  March lane_rays[kGroups][kLanes];
  Lanes s[kGroups] = {};
  // Rays are set up a group of pixels at a time (Rays::start_lanes) and handed out one by one.
  March pending[TileOrder::kGroup];
  int pending_count = 0, pending_next = 0;
  // The next ray that needs marching, into m; false when the pixels are used up.
  const auto refill = [&](March& m) {
    for (;;) {
      if (pending_next == pending_count) {
        int u0 = 0, v = 0;
        if (!order.next(u0, v, pending_count)) return false;
        pending_next = 0;
        rays.start_lanes(u0, v, pending_count, pending);
      }
      const March& ray = pending[pending_next++];
      if (ray.state == March::kRunning) {
        m = ray;
        return true;
      }
      rays.finish(ray);
    }
  };
  // Lanes of a group whose ray ended: the ray is finished and the lane takes the next one.
  const auto retire = [&](Lanes& lanes, March* group) {
#pragma GCC unroll 4
    for (int i = 0; i < kLanes; ++i) {
      if (!(lanes.hit[i] | lanes.miss[i])) continue;
      March& m = group[i];
      m.state = lanes.hit[i] ? March::kHit : March::kMiss;
      m.t_hit = lanes.t_hit[i];
      rays.finish(m);
      lanes.running[i] = 0;
      if (refill(m)) load_lane(lanes, i, m);
    }
  };
  for (int g = 0; g < kGroups; ++g)
#pragma GCC unroll 4
    for (int i = 0; i < kLanes; ++i)
      if (refill(lane_rays[g][i])) load_lane(s[g], i, lane_rays[g][i]);
  for (;;) {
    raycast_q15_detail::LaneI running{};
    for (int g = 0; g < kGroups; ++g) running |= s[g].running;
    if (!raycast_q15_detail::any(running)) break;
    for (int g = 0; g < kGroups; ++g) raycast_q15_detail::step_lanes(vol, k, s[g]);
    for (int g = 0; g < kGroups; ++g)
      if (raycast_q15_detail::any(s[g].hit | s[g].miss)) retire(s[g], lane_rays[g]);
  }
}

#endif  // __ARM_NEON

}  // namespace

RaycastQ15Stats raycast_q15(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                            const Pose& T_volume_from_cam, float near_m, float far_m, const RaycastConfig& config,
                            SurfaceMaps& out, SimdPath path, const RayDepthHint* hint, bool bound_by_bricks) {
  const Eigen::Vector3f& h = volume.voxel_size();
  MarchParams mp;
  mp.far_step = volume.truncation() * config.step_fraction_of_truncation;
  mp.near_step = 0.5f * h.minCoeff();
  mp.nudge = 1e-3f * h.minCoeff();
  Rays rays(volume, bricks, K, T_volume_from_cam, near_m, far_m, hint, bound_by_bricks, path != SimdPath::scalar, out);
  const Volume& vol = rays.volume();
  RaycastQ15Stats& stats = rays.stats();

#if defined(__ARM_NEON)
  // NEON marches a vector of rays (raycast_q15_lanes.hpp).
  if (path == SimdPath::neon && LaneVolume::fits_lanes(volume)) {
    const LaneVolume lane_volume(volume, bricks);
    const Eigen::Vector3f& g0 = rays.grid_origin();
    const LaneConstants k{g0.x(), g0.y(), g0.z(), mp.far_step, mp.near_step, mp.nudge};
    march_lanes(lane_volume, k, out.width(), out.height(), rays);
    return stats;
  }
#endif

  // The scalar and x86 paths: TileOrder's groups, the rays of a group marching interleaved, one
  // step each in turn; the x86 SIMD paths set rays up in vector lanes and sample with SSE2.
  const bool vector = path != SimdPath::scalar && Volume::has_vector_sample();
  TileOrder order(out.width(), out.height());
  March lanes[TileOrder::kGroup];
  int u0 = 0, v = 0, count = 0;
  while (order.next(u0, v, count)) {
    if (vector)
      rays.start_lanes(u0, v, count, lanes);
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
  return stats;
}

}  // namespace sf::pipe
