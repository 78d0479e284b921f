#pragma once
// The loop bodies behind icp_reduce_f32(), one per path (private to the fast tracker).
#include "pipeline/fixed/icp_fast.hpp"

namespace sf::pipe::icp_fast {

// Float partial sums of one lane, flushed into the double totals (see the header's
// "Overflow behaviour").
struct FloatSums {
  float AtA[21];
  float Atb[6];
  float residual_sq;
  float weight_sum;
};

// Adds partials into the totals in double and clears them.
void flush(FloatSums& partial, IcpSums& total);

// The scalar body over points [begin, end), added into total: the scalar path runs it on all
// points, the SIMD paths on the tail their full vectors leave. Compiled without FMA
// contraction, and not inlined into the SIMD files, so every path rounds its tail alike.
void reduce_scalar(const IcpPoints& points, int begin, int end, const IcpModelView& model, const IcpStep& step,
                   bool normal_equations, IcpSums& total);

IcpSums reduce_avx2(const IcpPoints& points, const IcpModelView& model, const IcpStep& step, bool normal_equations);
IcpSums reduce_sse41(const IcpPoints& points, const IcpModelView& model, const IcpStep& step, bool normal_equations);
IcpSums reduce_neon(const IcpPoints& points, const IcpModelView& model, const IcpStep& step, bool normal_equations);

// IcpFast's packing of a level's live points (vertex and normal valid) into SoA columns out[0..6]
// (vx vy vz nx ny nz w), appended at n; returns the valid vertices seen. The scalar body packs
// pixels [begin, end); the NEON body all of them, 4 at a time, and a group with a hole in it
// by the scalar body (so both compute every weight alike).
int pack_scalar(const SurfaceMaps& live, std::size_t begin, std::size_t end, bool weight_by_depth, float* const out[7],
                std::size_t& n);
int pack_neon(const SurfaceMaps& live, bool weight_by_depth, float* const out[7], std::size_t& n);

// downsample_maps_f32's bodies: coarse pixels [x_begin, x_end) of row y; all rows (NEON).
void downsample_scalar(const SurfaceMaps& fine, SurfaceMaps& coarse, int y, int x_begin, int x_end);
void downsample_neon(const SurfaceMaps& fine, SurfaceMaps& coarse);

}  // namespace sf::pipe::icp_fast
