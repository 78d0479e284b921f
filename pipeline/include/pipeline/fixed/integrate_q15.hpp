#pragma once
// tsdf_integrate_q15: the fixed engine's TSDF fusion, into the volume's int16 SDF and uint8 weight.
#include <cstdint>

#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

// @brief Fuses one depth frame into the volume by tsdf_update_at's rule (tsdf_shared.hpp): the
//        projective SDF along each voxel's viewing ray, truncated, averaged over at most
//        max_weight frames; a voxel more than a truncation behind the surface is left alone.
//
// Only bricks (BrickGrid::kSize^3 voxels) that the frame can change are visited: not those outside
// the frustum (tested on each super-brick of 4^3 bricks first, then brick by brick and row by row),
// beyond the farthest depth under them plus the truncation, or saturated free (every voxel +1 at
// max_weight) and a truncation in front of the nearest depth under them, which fusion would leave
// as they are. A visited brick's BrickGrid entry and the skip flags around it are recomputed.
//
// @param volume          int16 SDF in units of truncation / 32767 (Voxel), uint8 weight; updated.
// @param bricks          init()ed for volume; updated.
// @param depth           at K's resolution, metres = value * metres_per_unit, 0 = no measurement.
//                        The pipeline passes quarter millimetres (kFilteredMetresPerUnit).
// @param metres_per_unit > 0; the overload without it takes millimetres (0.001).
// @param K               intrinsics, pixels.
// @param T_volume_from_cam  the camera pose, metres.
// @param min_depth_m, max_depth_m  a depth outside this range is no measurement.
// @param path            a path this CPU runs (simd_path_available).
//
// Scaling and overflow: projection, ray length and SDF are float, with IEEE-exact operations only
// (+, -, *, /, sqrt; no fused multiply-add). The sample is rounded once to raw units, clamped to
// [-32767, 32767] in float before conversion, and fused in Q15: rnd(old * (1 - a)) + rnd(new * a),
// a = rnd(2^15 / (w + 1)), rnd(x * y) the rounding Q15 multiply of vqrdmulhq_s16 and
// _mm_mulhrs_epi16. Each product is at most 32767 * 32768 < 2^30 in int32; the sum lies within
// about 1.5 raw LSB of the exact average and is clamped to +-32767 (a saturating add in the SIMD
// paths). The weight is min(w + 1, max_weight) in int, so 255 stays 255. Pixel coordinates are
// range-checked as floats before any conversion to int.
//
// Paths: avx2 and neon run each brick row (8 voxels) as one step (AVX2: 8 float lanes; NEON: two
// 4-lane halves; the int16 fusion in 8 lanes in both); sse41 runs the scalar body. Shorter rows
// go through the shared per-voxel function, so every path gives the same bits. Never allocates.
void tsdf_integrate_q15(TsdfVolume& volume, BrickGrid& bricks, ImageView<const std::uint16_t> depth,
                        float metres_per_unit, const Intrinsics& K, const Pose& T_volume_from_cam, float min_depth_m,
                        float max_depth_m, SimdPath path);
void tsdf_integrate_q15(TsdfVolume& volume, BrickGrid& bricks, ImageView<const std::uint16_t> depth_mm,
                        const Intrinsics& K, const Pose& T_volume_from_cam, float min_depth_m, float max_depth_m,
                        SimdPath path);

}  // namespace sf::pipe
