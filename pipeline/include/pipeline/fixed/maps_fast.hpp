#pragma once
// Vertex and normal maps of the fixed engine: float metres in the camera frame, NaN = invalid,
// the SurfaceMaps layout the ICP reads (maps.hpp). Per element: pipeline/fixed/maps_fast_shared.hpp.
//
// compute_vertex_map_u16: z = depth * metres_per_unit, x = z (u - cx) / fx and y = z (v - cy) / fy
// with the two factors from per-column and per-row tables (VertexLut), so a pixel costs three
// multiplies. compute_normal_map_fast: compute_normal_map's neighbours and validity rule, the
// cross product, then one reciprocal square root and three multiplies instead of a norm and
// three divisions (the "_fast" contract: within a few float ulps of n / |n|, not bit-equal to it).
//
// Overflow behaviour: float throughout; depth is at most 65535 units, so z and x, y stay finite;
// the squared length of a cross product of differences of such points cannot overflow float.
// Every SIMD path (sse41 and avx2 share a 4-wide SSE4.1 body; neon) gives the scalar path's bits.
#include <vector>

#include <Eigen/Core>

#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"

namespace sf::pipe {

// (u - cx) / fx for every column u and (v - cy) / fy for every row v of a pyramid level.
class VertexLut {
 public:
  // Allocates (init time only): K_level's width and height entries.
  void init(const Intrinsics& K_level);
  const float* x_factors() const { return x_.data(); }
  const float* y_factors() const { return y_.data(); }
  int width() const { return static_cast<int>(x_.size()); }
  int height() const { return static_cast<int>(y_.size()); }

 private:
  std::vector<float> x_;
  std::vector<float> y_;
};

// depth, lut and out the same size (else nothing is written). Never allocates.
void compute_vertex_map_u16(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                            ImageView<Eigen::Vector3f> out, SimdPath path);

// vertices and out the same size (else nothing is written), not aliased. spacing: how many
// pixels away the four neighbours are (at least 1; compute_normal_map's 1). Never allocates.
void compute_normal_map_fast(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out,
                             SimdPath path, int spacing = 1);

namespace detail {
void vertex_map_u16_scalar(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                           ImageView<Eigen::Vector3f> out);
void vertex_map_u16_sse41(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                          ImageView<Eigen::Vector3f> out);
void vertex_map_u16_neon(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                         ImageView<Eigen::Vector3f> out);
void normal_map_fast_scalar(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out, int spacing);
void normal_map_fast_sse41(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out, int spacing);
void normal_map_fast_neon(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out, int spacing);
}  // namespace detail

}  // namespace sf::pipe
