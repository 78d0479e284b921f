#pragma once
// Per-element vertex and normal map kernels of the float reference (maps.cpp), and the map's
// invalid entry. Units: depth and points in metres, pixels as in Intrinsics; float throughout.
// The fixed engine's versions (pipeline/fixed/maps_fast_shared.hpp) keep the same neighbours and
// validity rule.
#include <cmath>
#include <limits>

#include <Eigen/Geometry>  // cross()

#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"

namespace sf::pipe {

// An invalid map entry has NaN in x.
inline Eigen::Vector3f invalid_point() { return Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()); }
inline bool is_valid(const Eigen::Vector3f& p) { return !std::isnan(p.x()); }

inline Eigen::Vector3f vertex_at(ImageView<const float> depth_m, const Intrinsics& K, int x, int y) {
  const float z = depth_m.at(x, y);
  if (!(z > 0.0f)) return invalid_point();
  return K.back_project(static_cast<float>(x), static_cast<float>(y), z);
}

// Central differences: exact on planes, and the normal faces the camera (dy x dx, with the
// image's x right and y down, points towards -z for a fronto-parallel plane).
inline Eigen::Vector3f normal_at(ImageView<const Eigen::Vector3f> vertices, int x, int y) {
  if (x <= 0 || y <= 0 || x >= vertices.width - 1 || y >= vertices.height - 1) return invalid_point();
  const Eigen::Vector3f& left = vertices.at(x - 1, y);
  const Eigen::Vector3f& right = vertices.at(x + 1, y);
  const Eigen::Vector3f& up = vertices.at(x, y - 1);
  const Eigen::Vector3f& down = vertices.at(x, y + 1);
  if (!is_valid(left) || !is_valid(right) || !is_valid(up) || !is_valid(down) || !is_valid(vertices.at(x, y)))
    return invalid_point();
  const Eigen::Vector3f n = (down - up).cross(right - left);
  const float length = n.norm();
  if (!(length > 0.0f)) return invalid_point();
  return n / length;
}

}  // namespace sf::pipe
