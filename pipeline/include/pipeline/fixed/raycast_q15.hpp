#pragma once
// raycast_q15: the fixed engine's raycast of the int16 TSDF into model vertex and normal maps.
#include <cstdint>

#include "pipeline/config.hpp"
#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

// Where each ray's surface is expected: depth at out's resolution taken at the raycast's pose,
// metres = value * metres_per_unit, 0 = unknown.
struct RayDepthHint {
  ImageView<const std::uint16_t> depth;
  float metres_per_unit = 0.0f;
};

struct RaycastQ15Stats {
  int hinted = 0;            // rays that marched only a hint window
  int no_depth_in_tile = 0;  // rays not marched: the hint has no depth in their tile
  int bounded_out = 0;       // rays not marched: no brick that can hold a hit lies in their tile
};

// @brief Raycasts the volume from a camera pose into the maps raycast() makes (raycast.hpp):
//        vertices in the volume frame, unit normals, NaN where invalid.
//
// A ray is clipped to the volume box and to [near_m, far_m], and marches as raycast() does: steps
// of max(half a voxel, |tsdf| * step_fraction * truncation), the first + to - crossing between two
// observed samples refined linearly, - to + ends the ray. Unlike raycast():
// - bricks, and 32^3-voxel super-bricks, that BrickGrid marks skippable are crossed in one step
//   (so a hit may move by a small fraction of a voxel, and a ray entering one right after a
//   negative sample ends there); each 8x8-pixel tile's rays march only the depth range, plus a
//   voxel, of the bricks that can hold a hit under that tile (bound_by_bricks);
// - with a hint, a ray marches only the window from d - (truncation / 4 + a voxel + 0.006 d^2)
//   to d + (2 voxels + 0.006 d^2) around its pixel's depth d (a model surface outside it would be
//   an outlier to the next ICP); a pixel without depth marches its tile's depth range, or nothing
//   when the tile has none; a window without a surface is a miss;
// - normals are (down - up) x (right - left) of the vertices 2 pixels away, normalised
//   (compute_normal_map_fast); a hit without those four vertices is dropped.
//
// @param volume, bricks  int16 SDF in units of truncation / 32767 (Voxel), uint8 weights; bricks
//                        current (tsdf_integrate_q15 keeps them, else BrickGrid::rebuild()).
// @param K               intrinsics at out's resolution, pixels.
// @param T_volume_from_cam  the camera pose, metres.
// @param near_m, far_m   the depth range along the optical axis, metres.
// @param config          step_fraction_of_truncation.
// @param out             init()ed at K's resolution; every pixel written.
// @param path            a path this CPU runs (simd_path_available).
// @param hint            the depth expected at each pixel (metres = value * metres_per_unit, 0 =
//                        unknown), or nullptr; one of another size is ignored.
// @param bound_by_bricks false: no tile depth bound (tests and benchmarks).
// @return the rays that the hint and the tile bound windowed or left unmarched.
//
// Scaling and overflow: samples are trilinear on raw int16 with Q12 fractions, in int32: a lerp
// forms (b - a) * f with |b - a| <= 65534 and f < 2^12, below 2^28, and lands between a and b, so
// nothing saturates. Cell indices are formed only after the sample point is checked, as a float,
// to lie in [0, n - 1) on every axis. Positions and t are float, as in raycast().
//
// Paths: scalar: four rays of a tile row march interleaved, one step each in turn. sse41, avx2:
// the same, with the rays set up four at a time in vector lanes and an SSE2 trilinear sample.
// neon: four rays march at once, one per vector lane, a lane taking the next pixel when its ray
// ends (lanes hold int32 voxel indices: a volume of 2^31 voxels or more marches interleaved). All
// paths give the same bits. Never allocates.
RaycastQ15Stats raycast_q15(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                            const Pose& T_volume_from_cam, float near_m, float far_m, const RaycastConfig& config,
                            SurfaceMaps& out, SimdPath path, const RayDepthHint* hint = nullptr,
                            bool bound_by_bricks = true);

}  // namespace sf::pipe
