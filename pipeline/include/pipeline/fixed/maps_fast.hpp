#pragma once
// Vertex and normal maps of the fixed engine: float metres in the camera frame, NaN = invalid,
// the SurfaceMaps layout the ICP reads (maps.hpp). Per element: pipeline/fixed/maps_fast_shared.hpp.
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

// @brief Back-projects a depth image: z = depth * metres_per_unit, x = z (u - cx) / fx and
//        y = z (v - cy) / fy, the two factors from lut's per-column and per-row tables.
// @param depth            depth in any unit, 0 = none (the pipeline: quarter millimetres).
// @param metres_per_unit  its unit.
// @param lut              VertexLut::init()ed for this level's intrinsics.
// @param out              camera-frame points, metres, NaN where there is no depth.
// @param path             scalar, sse41 and avx2 (one 4-wide SSE4.1 body), or neon.
// Nothing is written unless depth, lut and out are the same size.
// Scaling and overflow: float throughout; depth is at most 65535 units, so z, x and y stay
// finite. Every path gives the scalar path's bits (no fused multiply-add). Never allocates.
void compute_vertex_map_u16(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                            ImageView<Eigen::Vector3f> out, SimdPath path);

// @brief compute_normal_map's rule (maps.hpp) with a weaker numeric contract ("_fast"): n =
//        (down - up) x (right - left) of the neighbours `spacing` pixels away, then
//        n * (1 / sqrt(n . n)), within a few float ulps of n / |n| but not bit-equal to it. A
//        pixel without all four neighbours and itself valid, or with n = 0, is invalid.
// @param vertices  camera- or volume-frame points, metres, NaN = invalid.
// @param out       unit normals, NaN = invalid; the size of vertices, not aliased (else nothing
//                  is written).
// @param path      scalar, sse41 and avx2 (one 4-wide SSE4.1 body), or neon.
// @param spacing   at least 1 (compute_normal_map's).
// Scaling and overflow: float; the squared length of a cross product of differences of points
// within the depth range cannot overflow. Every path gives the scalar path's bits. Never
// allocates.
void compute_normal_map_fast(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out, SimdPath path,
                             int spacing = 1);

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
