#pragma once
// Vertex and normal maps: one 3-D point and unit normal per pixel, in one frame of reference
// (camera for the live frame, volume for the raycast model). Invalid entries are NaN.
#include <array>

#include <Eigen/Core>

#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"

namespace sf::pipe {

struct SurfaceMaps {
  Image<Eigen::Vector3f> vertices;
  Image<Eigen::Vector3f> normals;

  void init(int width, int height);
  int width() const { return vertices.width(); }
  int height() const { return vertices.height(); }
};

struct MapPyramid {
  static constexpr int kLevels = 3;
  std::array<SurfaceMaps, kLevels> levels;
  void init(int width, int height);  // level 0 size; each further level halves it
};

void compute_vertex_map(ImageView<const float> depth_m, const Intrinsics& K, ImageView<Eigen::Vector3f> out);
void compute_normal_map(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out);

// Halves a map: the mean of a 2x2 block's valid entries (normals renormalised). Used to make the
// model's coarse levels from the raycast at the finest one.
void downsample_maps(const SurfaceMaps& fine, SurfaceMaps& coarse);

}  // namespace sf::pipe
