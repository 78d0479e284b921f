#pragma once
// tsdf_integrate_q15: the fixed engine's TSDF fusion, on the volume's own int16 SDF and uint8
// weight, from millimetre depth. Same update rule as tsdf_update_at (tsdf_shared.hpp): the
// projective SDF along the viewing ray, truncated, fused by a running average capped at
// max_weight; voxels more than a truncation behind the surface are left alone.
//
// How it differs from the float integrate:
// - It walks the volume brick by brick (BrickGrid::kSize^3 voxels) and skips a brick whose box
//   lies wholly outside the frustum, behind the camera, or beyond the frame's farthest depth
//   plus the truncation (none of its voxels could change); inside a brick it skips rows the
//   same way. Then it recomputes each visited brick's BrickGrid entry and the skip flags. The
//   frustum test runs on each super-brick (4^3 bricks, a voxel of margin) first, so a part of
//   the volume the camera does not see costs one test per 64 bricks: on the fr1/rpy clip's
//   NEON integration 7.4 -> 6.3 M aarch64 instructions a frame, the same volume bit for bit.
// - It also skips a saturated free brick (every voxel +1 at max_weight) lying wholly a
//   truncation (plus a voxel for rounding) in front of the nearest depth under it: each voxel
//   would fuse +1 into +1 at full weight and stay bit for bit as it is (fuse_q15 keeps 32767 at
//   any weight >= 1). Exact, so no output changes; on the object scan it leaves about a third of
//   the bricks unvisited once free space has been seen max_weight times.
// - Along a row, voxel i sits at the row start plus a per-frame table i * step (one addition a
//   coordinate). Projection, ray length and SDF are float with IEEE-exact operations only
//   (+, -, *, /, sqrt, no fused multiply-add), so the scalar, AVX2 and NEON paths give the same
//   bits: integer division and reciprocal do not exist in NEON/AVX2, float division does.
// - The new sample is rounded to raw units once (round to nearest even) and fused in Q15:
//   fused = rnd(old * (1 - a)) + rnd(new * a) with a = rnd(2^15 / (w + 1)), rnd(x * y) being the
//   rounding Q15 multiply of _mm_mulhrs_epi16 / vqrdmulhq_s16. Each update is within about 1.5
//   raw LSB (2^-15 of the truncation) of the exact average; the float reference rounds once.
// - depth_mm outside [min_depth_m, max_depth_m] is no measurement (so are 0 and 65535 at any
//   sensible range), which is the preprocessor's crop of the float path.
//
// Overflow behaviour: the raw sample is clamped to [-32767, 32767] in float before conversion
// (the SDF cut at -truncation keeps it >= -32767 up to rounding, min() caps +1); each Q15
// product is |x| <= 32767 times a <= 32768, at most 2^30 in int32 before the shift; the sum of the
// two rounded products is a convex combination plus at most one unit of rounding, and is clamped
// to +-32767 (saturating add in the SIMD paths). The weight is min(w + 1, max_weight) in int, so
// 255 stays 255. Pixel coordinates are range-checked as floats before any conversion to int (a
// voxel near the camera plane projects far outside int range).
//
// SIMD: path selects the row body (8 voxels, one brick row, per step: AVX2 as 8 float lanes,
// NEON as two 4-lane halves; the int16 fusion is 8 lanes in both); sse41 runs the scalar body.
// Shorter rows and tails use the shared per-voxel function, so all paths agree bit for bit.
#include <cstdint>

#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

// depth_mm: millimetres at the resolution of K, 0 = invalid. bricks: init()ed for this volume.
// Never allocates.
void tsdf_integrate_q15(TsdfVolume& volume, BrickGrid& bricks, ImageView<const std::uint16_t> depth_mm,
                        const Intrinsics& K, const Pose& T_volume_from_cam, float min_depth_m, float max_depth_m,
                        SimdPath path);
// The same on depth in another unit: metres = value * metres_per_unit. The pipeline integrates
// the preprocessor's quarter millimetres (kFilteredMetresPerUnit): rounded to whole millimetres,
// the synthetic tabletop's mesh came out 27% further from the true surface than the float
// reference's (1.95 against 1.54 mm); the range check and culling use the same unit.
void tsdf_integrate_q15(TsdfVolume& volume, BrickGrid& bricks, ImageView<const std::uint16_t> depth,
                        float metres_per_unit, const Intrinsics& K, const Pose& T_volume_from_cam, float min_depth_m,
                        float max_depth_m, SimdPath path);

}  // namespace sf::pipe
