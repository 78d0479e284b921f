#pragma once
// raycast_q15: the fixed engine's raycast, on the volume's int16 SDF, into the same SurfaceMaps
// as raycast() (raycast.hpp): vertices in the volume frame, unit normals, NaN where invalid; the
// normals from the vertex map, as InfiniTAM forms its ICP normals (below).
//
// Per pixel, the ray is clipped to the volume box and to [near_m, far_m] (depths along the optical
// axis), as in raycast(). Where the cell under the current sample lies in a brick that BrickGrid
// marks skippable (no observed voxel <= 0 among its cells' corners, so no hit is possible
// there), the ray jumps to the exit of the brick, or of its 32^3 super-brick when that is
// skippable too, in one step. Elsewhere it marches like
// raycast(): steps of max(half a voxel, |tsdf| * step_fraction * truncation), the first + to -
// crossing between two valid samples, refined by linear interpolation, and "left a surface from
// behind" (- to +) ends the ray. Samples are trilinear interpolations of the int16 SDF with Q12
// fractions (integer lerps). The eight weights of a cell are looked at only where it matters
// (a sample <= 0, and the sample before a crossing): a positive sample over an unobserved
// corner is stepped past like an observed one, with a step no longer than raycast()'s.
// With a depth hint (the frame just integrated, at this pose and resolution), the raycast
// predicts the model near what the frame saw, and only there. A ray whose pixel has a depth d
// marches only the window from d - (truncation / 4 + a voxel + 0.006 d^2) to
// d + (2 voxels + 0.006 d^2) of its interval: the fused surface sits within the sensor noise of
// the measured one, and the window holds a positive sample before it and a step past it
// (raycast_q15_march.hpp, window_front_base). A pixel without depth marches the
// window from the smallest to the largest depth of its tile (TileHintRanges, 8x8 pixels at
// 320x240), and is not marched when its tile has no depth at all (RaycastQ15Stats::
// no_depth_in_tile). A window without a surface is a miss. A model surface outside the window
// lies more than about 5 cm in front of the live depth or 6 cm behind it (plus the noise term,
// 1.4 cm at 1.5 m): the next frame's ICP could pair it with the live point only as an outlier
// (true matches lie within the sensor noise; the threshold is 10 cm), and the preview shows the
// model where the frame sees it. Until 2026-12 such rays
// marched their whole interval: on the fr1/rpy clip (frames 0-11, scalar march) they were 41% of
// the rays, took 81% of the samples, and 77% of them found no surface at all. Measured: NEON
// raycast 102.0 -> 55.7 M instructions a frame (the clip, frames 2-11); fr1/rpy (360 frames,
// avx2, alternating runs) raycast median 12.2 -> 6.4 ms, ATE 0.02482 -> 0.02504 m, every frame
// tracked. Not marching pixels without depth at all gave 0.02483 m and 5.7 ms, but loses the
// model in every hole of the frame.
// A window twice the truncation in front took 14% more samples; skip flags per 4^3 octant of a
// brick (tried) gave nothing measurable once rays start near the surface.
// Tile depth bound: before marching, every brick that can hold a hit (not skippable) is
// projected into the image, and each 8x8-pixel tile keeps the camera-depth range of the bricks
// over it (raycast_q15_ranges.hpp). A ray marches only its tile's range, plus a voxel, and a ray
// whose tile has none is a miss at once (RaycastQ15Stats::bounded_out). Exact but for sample
// placement: a hit and its positive partner sample always lie in such a brick. It shortened the
// rays that find no surface most (then: pixels without depth, hint windows marched again).
// Counted exactly (x86-64 build under qemu-x86_64 with ../shared/tools/qemu-insn), the fr1/rpy
// clip's raycast went from 214-228 to 187-207 M instructions a frame; BM_RaycastQ15Hinted is
// 5-20% faster.
// Normals: after the march, from the vertices two pixels away on each side,
// (down - up) x (right - left) normalised (compute_normal_map_fast with spacing 2, as InfiniTAM's
// smoothed ICP normals); a hit without all four of those vertices (the image's 2-pixel border,
// the edge of a hole or of the surface) is dropped, so a vertex is valid exactly where its
// normal is. raycast() takes central differences of the field one voxel either side, at 32
// voxels a hit. Measured against those central differences (as this kernel had them until
// 2026-12), one run after the other, avx2: fr1/rpy ATE 0.02504 -> 0.02426 m (the float
// reference 0.0246 m), at 640x480 0.0265 m (359 of 360 frames tracked) -> 0.0230 m (all 360),
// the shipped clip 0.0420 -> 0.0403 m, the synthetic tabletop (e2e) 0.41 -> 0.42 mm (float
// 0.39 mm); fr1/rpy raycast median 6.2 -> 4.7 ms, NEON raycast 53.3 -> 38.6 M instructions a
// frame. Tried: normals from the neighbours one pixel away (0.0245 m, tabletop 0.48 mm), either
// spacing with the field's gradient where a neighbour is missing instead of dropping the hit
// (tabletop 0.52-0.54 mm, past its e2e gate), and the gradient inside the hit's cell
// (tabletop 0.55 mm).
//
// Differences from raycast(), besides the normals and the hint: after a skip the samples sit
// elsewhere along the ray, so hits move by a small fraction of a voxel (linear refinement of a
// near-linear field); a ray that enters a skippable brick right after a negative sample ends
// there (raycast() ends at its next valid positive sample). The bricks must be current:
// integrate with tsdf_integrate_q15, or call BrickGrid::rebuild() after changing the volume any
// other way.
//
// Overflow behaviour: interpolation works on raw int16 values in int32: a lerp forms
// (b - a) * f with |b - a| <= 65534 and f < 2^12, below 2^28, and its result stays between a and
// b, so nothing saturates. Cell indices are formed only after the sample is checked to lie in
// [0, n - 1) on every axis (as floats), so no out-of-range index is computed. Positions and t are
// float, as in raycast().
//
// Speed: pixels go in 8x8 tiles (neighbouring rays share voxels in cache) and four rays of a
// tile row march interleaved, one step each in turn: a step waits on its own sample's loads
// (the next position depends on the sample), and independent rays overlap those waits. Measured
// on the 2-core dev VM: tiles took the 8 m room model from 44 to 29 ms, interleaving to 23 ms;
// eight rays were no faster than four.
//
// SIMD: on NEON the march runs four rays at once, one per vector lane, every lane in the scalar
// march's state machine with the same arithmetic (raycast_q15_lanes.hpp): positions, cells,
// brick indices, the trilinear lerps and the step decisions are vector operations, the voxel
// loads one per lane, and a lane whose ray ends takes the next pixel at once. Same bits as the
// scalar path. Counted on the fr1/rpy clip (aarch64, qemu): 139.3 -> 122.1 M raycast
// instructions a frame, with two groups of four lanes stepped in turn (one group: 119.2 M, but
// each step then waits on its own loads, which cost x86 35%). On x86 the same lanes ran 19%
// fewer instructions but 15-35% longer (16 vector registers spill the lane state), so the x86
// paths keep the scalar interleaved march with a vector trilinear sample: the four x-lerps of a
// cell in one pmaddwd step (SSE2), bit for bit the scalar lerps. Every SIMD path sets its rays
// up four pixels of a tile row at a time in vector lanes, from the same body as the scalar
// set-up (raycast_q15_rays.hpp; raycast_q15.cpp is built without FP contraction, so that a lane
// rounds as a scalar does): 108.7 -> 102.7 M NEON raycast instructions a frame, and
// BM_RaycastQ15Hinted 14-17% faster on x86.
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

// out: init()ed at the resolution of K. hint: optional (nullptr, or one of another size, is
// ignored). bound_by_bricks false: without the tile depth bound (for tests and benchmarks).
// Never allocates.
RaycastQ15Stats raycast_q15(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                            const Pose& T_volume_from_cam, float near_m, float far_m, const RaycastConfig& config,
                            SurfaceMaps& out, SimdPath path, const RayDepthHint* hint = nullptr,
                            bool bound_by_bricks = true);

}  // namespace sf::pipe
