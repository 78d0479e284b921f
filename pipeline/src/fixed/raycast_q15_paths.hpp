#pragma once
// What raycast_q15's paths share after the march, and the NEON body's entry point (private to
// the kernel; raycast_q15.cpp dispatches).
#include <cstddef>

#include "pipeline/config.hpp"
#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/fixed/raycast_q15.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe::raycast_q15_detail {

// The normals come from the vertices kNormalSpacing pixels either side (compute_normal_map_fast).
constexpr int kNormalSpacing = 2;

// Invalidates the vertices from index `first` on that have no normal: the maps' invariant is a
// valid vertex exactly where there is a valid normal.
inline void drop_vertices_without_normal(SurfaceMaps& out, std::size_t first) {
  Eigen::Vector3f* vertices = out.vertices.data();
  const Eigen::Vector3f* normals = out.normals.data();
  for (std::size_t i = first; i < out.vertices.size(); ++i)
    if (!is_valid(normals[i])) vertices[i] = invalid_point();
}

// raycast_q15's NEON path (raycast_q15_neon.cpp, built for little-endian aarch64 only): the rays
// march four at a time in vector lanes. False, doing nothing, when the volume has too many voxels
// for int32 voxel indices in lanes.
bool raycast_q15_neon(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                      const Pose& T_volume_from_cam, float near_m, float far_m, const RaycastConfig& config,
                      const RayDepthHint* hint, bool bound_by_bricks, SurfaceMaps& out, RaycastQ15Stats& stats);

}  // namespace sf::pipe::raycast_q15_detail
