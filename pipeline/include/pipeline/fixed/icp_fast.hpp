#pragma once
// Fast frame-to-model tracker: the reference track() (pipeline/icp.hpp) with its correspondence
// search and normal-equation reduction vectorised (AVX2, SSE4.1, NEON, scalar). Same levels,
// thresholds, depth-noise weights, LOST verdicts and convergence rule (config.converged_increment)
// as the reference.
//
// How it differs from the reference, and why it stays in parity:
// - The live points of each level that have a vertex and a normal are packed once per track()
//   call into SoA scratch (with their depth-noise weight): the live maps do not change between
//   the 19 iterations, so every iteration reads aligned rows and skips holes.
// - The correspondence search does the reference's float operations in the reference's order
//   (Eigen's 3-term sums are p0 + (p1 + p2) on x86), with contraction into FMA switched off in
//   these files: on x86 every path finds the same correspondences as the float reference, bit
//   for bit, and all paths on all targets find the same ones as each other (tested).
// - icp_reduce_f32: 6x6 normal equations in float with FMA, per SIMD lane, over at most
//   kIcpFlushLength terms per lane, then summed in double (see "Overflow behaviour").
//
// Overflow behaviour (icp_reduce_f32): the accumulators are float partial sums of w*a_i*a_j,
// w*a_i*r (NEON: a_i*(w*r), as many roundings), r*r and w, one per SIMD lane, added into
// double totals after at most kIcpFlushLength terms a lane. Nothing overflows: |a| <= |v| + 1
// with v in the volume (metres, < 1e3), w <= ~3 (the weight of a point at 0.4 m), |r| <= the
// distance threshold, so a term is < 1e7 and 64 of them < 1e9, far below FLT_MAX; the double
// totals hold 2^53 of those. Precision: a partial of n <= 64 float terms is within
// (n + 2) * 2^-24 of the sum of the terms' magnitudes, and adding partials in double loses
// nothing measurable; every path is tested against that bound, against all-double sums of the
// same rows (FixedIcp.EveryPathFindsTheSameInliersAndBoundedSumsAtVectorWidths). The sums are
// not bit-exact across paths (lanes group the terms differently); the inlier counts are.
// Why float, not integers (measured, FixedIcp.FloatPartialsSolveAsDoubleDoesAndIntegersDoNot, a
// 320x240 analytic scene, 3.4 cm increment): the solved increment differs from the all-double
// one by 2.6e-9 m with float partials, and by 2.3e-7 m (~90x more) with integer accumulation
// in int64 of Q-format rows (a in Q4.11, r in Q0.15 of 0.1 m, w in Q2.13: three factors of a
// product and 2^17 terms leave int64 no room for finer formats). Float FMA also costs fewer
// instructions than widening integer multiplies on both NEON and AVX2. Float partials summed in
// double keep parity with the reference's double sums.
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
  float R[9] = {};   // volume_from_cam rotation, row-major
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

// Correspondence search and reduction over all points. normal_equations = false fills only
// inliers and residual_sq (the final verdict pass, which IcpFast::track makes only when the
// finest level did not converge: otherwise its last iteration's sums judge the pose). A path this
// CPU lacks runs the scalar body.
IcpSums icp_reduce_f32(SimdPath path, const IcpPoints& points, const IcpModelView& model, const IcpStep& step,
                       bool normal_equations = true);

// lround() for the projected pixel coordinates (x > -0.5): trunc(x + nextafter(0.5, 0)).
// The largest float below 0.5 makes the halves round away from zero and nothing else round up.
inline constexpr float kRoundBias = 0.49999997f;

// downsample_maps() (pipeline/maps.hpp) with a NEON body: the same result, bit for bit, on
// every path (and as downsample_maps() itself on x86). Samples farther than kDownsampleSpread
// from a block's first valid one are left out, as there.
inline constexpr float kDownsampleSpread = 0.05f;  // metres
void downsample_maps_f32(const SurfaceMaps& fine, SurfaceMaps& coarse, SimdPath path);

class IcpFast {
 public:
  void init(int width, int height);  // level-0 size: allocates the scratch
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
