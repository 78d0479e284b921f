#pragma once
// IcpFast: the fixed engine's frame-to-model tracker, the reference track() (pipeline/icp.hpp)
// with its correspondence search and normal-equation reduction vectorised (icp_reduce_f32). Same
// levels, thresholds, depth-noise weights, LOST verdicts and convergence rule
// (config.converged_increment) as the reference. The live points of each level that have a
// vertex and a normal are packed once per track() into SoA scratch, with their depth-noise
// weight: the live maps do not change between iterations, so every iteration reads aligned rows
// and skips holes.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pipeline/config.hpp"
#include "pipeline/icp.hpp"
#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"

namespace sf::pipe {

// Terms a float partial sum takes before it is added into the double total.
inline constexpr int kIcpFlushLength = 64;

// Live points of one level with a valid vertex and normal, camera frame, in raster order (SoA).
struct IcpPoints {
  const float* vx = nullptr;
  const float* vy = nullptr;
  const float* vz = nullptr;
  const float* nx = nullptr;
  const float* ny = nullptr;
  const float* nz = nullptr;
  const float* w = nullptr;  // depth-noise weight, or 1
  int count = 0;
};

// The model maps of one level (volume frame), read in place.
struct IcpModelView {
  const Eigen::Vector3f* vertices = nullptr;
  const Eigen::Vector3f* normals = nullptr;
  int width = 0;
  int height = 0;
};

// Everything one pass needs, in float, as the reference casts it.
struct IcpStep {
  float R[9] = {};  // volume_from_cam rotation, row-major
  float t[3] = {};
  float Rm[9] = {};  // model_cam_from_volume rotation, row-major
  float tm[3] = {};
  float fx = 0, fy = 0, cx = 0, cy = 0;  // intrinsics of this level
  float u_limit = 0, v_limit = 0;        // width - 0.5, height - 0.5 of the model level
  float max_distance_sq = 0;
  float min_normal_cos = 0;
};

// Normal equations of one pass, as the reference's accumulate() forms them.
struct IcpSums {
  double AtA[21] = {};  // upper triangle, row by row: (0,0) (0,1) .. (0,5) (1,1) .. (5,5)
  double Atb[6] = {};
  double residual_sq = 0;  // unweighted, metres^2
  double weight_sum = 0;
  int inliers = 0;
};

// One row of the linearised system, as icp_row_at() forms it.
struct IcpFastRow {
  float a[6];
  float r;
  float w;
};

IcpStep make_icp_step(const Pose& T_volume_from_cam, const Pose& T_model_cam_from_volume, const Intrinsics& K_level,
                      const IcpModelView& model, const IcpConfig& config);

// The per-correspondence kernel (shared by every path; SIMD bodies use it for their tails).
bool icp_fast_row(const IcpPoints& points, int i, const IcpModelView& model, const IcpStep& step, IcpFastRow& row);

// @brief One ICP pass over all points: each point's model correspondence (projective
//        association, distance and normal-angle thresholds) and the point-to-plane normal
//        equations, as the reference's accumulate() forms them.
// @param path     scalar, sse41 (4 points a step), avx2 (8) or neon (4), the tails by the scalar
//                 body; a path this CPU lacks runs the scalar body.
// @param points   live points of one level, camera frame, metres.
// @param model    the model maps of the same level, volume frame, metres.
// @param step     the pass's poses, intrinsics and thresholds (make_icp_step), float.
// @param normal_equations  false fills only inliers and residual_sq: the verdict pass, which
//                 IcpFast::track makes only when the finest level did not converge (otherwise its
//                 last iteration's sums judge the pose).
// The search does the reference's float operations in the reference's order (Eigen's 3-term sums
// are p0 + (p1 + p2) on x86), without FMA contraction: every path finds the same correspondences
// as the others, and on x86 as the float reference, bit for bit (tested).
// Scaling and overflow: the sums are float partials of w*a_i*a_j, w*a_i*r (NEON: a_i*(w*r), as
// many roundings), r*r and w, one per SIMD lane, with FMA, added into double totals after at most
// kIcpFlushLength terms a lane. Nothing overflows: |a| <= |v| + 1 with v in the volume (metres,
// < 1e3), w <= ~3 (a point at 0.4 m), |r| <= the distance threshold, so a term is < 1e7 and 64 of
// them < 1e9, far below FLT_MAX; the double totals hold 2^53 of those. A partial of n <= 64 terms
// is within (n + 2) * 2^-24 of the sum of the terms' magnitudes; every path is tested against
// that bound and all-double sums (FixedIcp.EveryPathFindsTheSameInliersAndBoundedSumsAtVectorWidths).
// The sums are not bit-exact across paths (lanes group the terms differently); inlier counts are.
// Float, not integers: Q-format rows accumulated in int64 (three factors a product, 2^17 terms,
// no room for finer formats) solve the increment far less closely to the all-double one
// (FixedIcp.FloatPartialsSolveAsDoubleDoesAndIntegersDoNot), and FMA costs fewer instructions
// than widening integer multiplies on NEON and AVX2.
IcpSums icp_reduce_f32(SimdPath path, const IcpPoints& points, const IcpModelView& model, const IcpStep& step,
                       bool normal_equations = true);

// lround() for the projected pixel coordinates (x > -0.5): trunc(x + nextafter(0.5, 0)).
// The largest float below 0.5 makes the halves round away from zero and nothing else round up.
inline constexpr float kRoundBias = 0.49999997f;

// @brief downsample_maps() (pipeline/maps.hpp): each coarse pixel the mean vertex and the
//        normalised sum of the normals of its 2x2 fine block's valid pixels within
//        kDownsampleSpread of the first valid one (invalid when none is, or the sum is 0).
// @param fine, coarse  model maps (volume frame, metres), coarse half of fine's size.
// @param path          neon: 4 coarse pixels a step, the row's tail by the scalar body; every
//                      other path runs the scalar body.
// The same float operations in Eigen's x86 order, without FMA contraction: the same maps, bit for
// bit, on every path, and on x86 as downsample_maps() itself. Float throughout; nothing overflows
// (sums of four points in the volume). Never allocates.
inline constexpr float kDownsampleSpread = 0.05f;  // metres
void downsample_maps_f32(const SurfaceMaps& fine, SurfaceMaps& coarse, SimdPath path);

class IcpFast {
 public:
  void init(int width, int height);  // level-0 size: allocates the scratch
  // @brief track()'s contract (icp.hpp): frame (camera frame) against model (volume frame, seen
  //        from T_volume_from_model_cam), from T_volume_from_cam_guess; K is level 0's. Each pass
  //        runs icp_reduce_f32 on path; the normal equations are solved in double. Never allocates.
  TrackResult track(const MapPyramid& frame, const MapPyramid& model, const Intrinsics& K,
                    const Pose& T_volume_from_model_cam, const Pose& T_volume_from_cam_guess, const IcpConfig& config,
                    SimdPath path);
  std::size_t memory_bytes() const { return scratch_.capacity() * sizeof(float); }

  // The packed live points of a level after the last track() (for tests).
  const IcpPoints& points(int level) const { return points_[static_cast<std::size_t>(level)]; }

 private:
  // Packs a level's valid live points into its scratch; returns valid vertices (for the verdict).
  // Every path packs the same floats (NEON has a body of its own, tested against the scalar one).
  int pack_level(const SurfaceMaps& live, int level, bool weight_by_depth, SimdPath path);

  std::vector<float> scratch_;
  std::array<std::size_t, MapPyramid::kLevels> capacity_{};  // points per level
  std::array<std::size_t, MapPyramid::kLevels> offset_{};    // first float of the level
  std::array<IcpPoints, MapPyramid::kLevels> points_{};
};

}  // namespace sf::pipe
