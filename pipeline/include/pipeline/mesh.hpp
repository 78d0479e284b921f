#pragma once
// A triangle mesh with shared, indexed vertices and one normal per vertex.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace sf::pipe {

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;                 // unit length, same count as vertices
  std::vector<std::array<std::uint32_t, 3>> triangles;  // counter-clockwise seen from outside

  void clear() {
    vertices.clear();
    normals.clear();
    triangles.clear();
  }
};

}  // namespace sf::pipe
