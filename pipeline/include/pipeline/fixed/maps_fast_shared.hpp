#pragma once
// Per-element kernels of the fixed engine's vertex and normal maps (maps_fast.hpp); the SIMD
// bodies do the same float operations in the same order, lane by lane, and call these for tails.
// Bit-equality needs every multiply and add rounded on its own: no fused multiply-add, so every
// file that includes this is built without FP contraction (pipeline/CMakeLists.txt).
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/types/image.hpp"

namespace sf::pipe {

inline Eigen::Vector3f vertex_u16_at(ImageView<const std::uint16_t> depth, float metres_per_unit,
                                     const float* x_factors, const float* y_factors, int x, int y) {
  const std::uint16_t d = depth.at(x, y);
  if (d == 0) return invalid_point();
  const float z = static_cast<float>(d) * metres_per_unit;
  return {x_factors[x] * z, y_factors[y] * z, z};
}

// normal_at's rule: interior pixels whose four neighbours and itself are valid; n = (down - up) x
// (right - left), then n * (1 / sqrt(n . n)); a zero-length n is invalid. The neighbours are
// `spacing` pixels away (normal_at's: 1).
inline Eigen::Vector3f normal_fast_at(ImageView<const Eigen::Vector3f> v, int x, int y, int spacing = 1) {
  if (x < spacing || y < spacing || x >= v.width - spacing || y >= v.height - spacing) return invalid_point();
  const Eigen::Vector3f& left = v.at(x - spacing, y);
  const Eigen::Vector3f& right = v.at(x + spacing, y);
  const Eigen::Vector3f& up = v.at(x, y - spacing);
  const Eigen::Vector3f& down = v.at(x, y + spacing);
  if (std::isnan(left.x()) || std::isnan(right.x()) || std::isnan(up.x()) || std::isnan(down.x()) ||
      std::isnan(v.at(x, y).x()))
    return invalid_point();
  const float ax = down.x() - up.x(), ay = down.y() - up.y(), az = down.z() - up.z();
  const float bx = right.x() - left.x(), by = right.y() - left.y(), bz = right.z() - left.z();
  const float nx = ay * bz - az * by;
  const float ny = az * bx - ax * bz;
  const float nz = ax * by - ay * bx;
  const float length2 = (nx * nx + ny * ny) + nz * nz;
  if (!(length2 > 0.0f)) return invalid_point();
  const float inv = 1.0f / std::sqrt(length2);
  return {nx * inv, ny * inv, nz * inv};
}

}  // namespace sf::pipe
