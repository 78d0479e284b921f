// raycast_q15's dispatch, and its scalar and x86 paths: TileOrder's groups, the rays of a group
// marching interleaved, one step each in turn (a step waits on its own sample's loads, and the
// other rays' steps overlap that wait); the x86 SIMD paths set a group's rays up in vector lanes
// and sample with SSE2. The NEON path is raycast_q15_neon.cpp. Built without FP contraction
// (pipeline/CMakeLists.txt), so that a ray set up in a lane rounds as one set up alone.
#include "pipeline/fixed/raycast_q15.hpp"

#include <utility>

#include "pipeline/fixed/maps_fast.hpp"

#include "raycast_q15_march.hpp"
#include "raycast_q15_paths.hpp"
#include "raycast_q15_rays.hpp"
#include "raycast_q15_tile_order.hpp"

namespace sf::pipe {
namespace {

using raycast_q15_detail::March;
using raycast_q15_detail::MarchParams;
using raycast_q15_detail::Rays;
using raycast_q15_detail::TileOrder;
using raycast_q15_detail::Volume;

#if defined(__aarch64__) && defined(__AARCH64EL__)
constexpr bool kNeonLanes = true;  // raycast_q15_neon.cpp is built
#else
constexpr bool kNeonLanes = false;
#endif

// Every pixel's ray, a tile row's group at a time; vector: set up in lanes and sampled with the
// vector unit (Volume::sample_vector).
void march_interleaved(Rays& rays, const MarchParams& mp, bool vector, int width, int height) {
  const Volume& vol = rays.volume();
  TileOrder order(width, height);
  March lanes[TileOrder::kGroup];
  March* const lane_slots[TileOrder::kGroup] = {&lanes[0], &lanes[1], &lanes[2], &lanes[3]};
  static_assert(TileOrder::kGroup == 4);
  int u0 = 0, v = 0, count = 0;
  while (order.next(u0, v, count)) {
    if (vector) rays.start_lanes(u0, v, count, lane_slots);
    else
      for (int i = 0; i < count; ++i) rays.start(u0 + i, v, lanes[i]);
    bool running = true;
    while (running) {
      running = false;
      for (int i = 0; i < count; ++i) {
        if (lanes[i].state != March::kRunning) continue;
        if (vector) advance<true>(vol, mp, lanes[i]);
        else advance<false>(vol, mp, lanes[i]);
        running = running || lanes[i].state == March::kRunning;
      }
    }
    for (int i = 0; i < count; ++i) rays.finish(lanes[i]);
  }
}

}  // namespace

RaycastQ15Stats raycast_q15(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                            const Pose& T_volume_from_cam, float near_m, float far_m, const RaycastConfig& config,
                            SurfaceMaps& out, SimdPath path, const RayDepthHint* hint, bool bound_by_bricks) {
  if constexpr (kNeonLanes) {
    RaycastQ15Stats stats;
    if (path == SimdPath::neon &&
        raycast_q15_detail::raycast_q15_neon(volume, bricks, K, T_volume_from_cam, near_m, far_m, config, hint,
                                             bound_by_bricks, out, stats))
      return stats;
  }
  const MarchParams mp = raycast_q15_detail::march_params(volume, config);
  Rays rays(volume, bricks, K, T_volume_from_cam, near_m, far_m, hint, bound_by_bricks, out);
  march_interleaved(rays, mp, path != SimdPath::scalar && Volume::has_vector_sample(), out.width(), out.height());
  compute_normal_map_fast(std::as_const(out.vertices).view(), out.normals.view(), path,
                          raycast_q15_detail::kNormalSpacing);
  raycast_q15_detail::drop_vertices_without_normal(out, 0);
  return rays.stats();
}

}  // namespace sf::pipe
