#include "pipeline/maps.hpp"

#include "pipeline/kernels/maps_shared.hpp"

namespace sf::pipe {

void SurfaceMaps::init(int width, int height) {
  vertices.allocate(width, height, invalid_point());
  normals.allocate(width, height, invalid_point());
}

void MapPyramid::init(int width, int height) {
  for (auto& level : levels) {
    level.init(width, height);
    width /= 2;
    height /= 2;
  }
}

void compute_vertex_map(ImageView<const float> depth_m, const Intrinsics& K, ImageView<Eigen::Vector3f> out) {
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) out.at(x, y) = vertex_at(depth_m, K, x, y);
}

void compute_normal_map(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out) {
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) out.at(x, y) = normal_at(vertices, x, y);
}

namespace {
constexpr float kMaxBlockSpread = 0.05f;  // metres
}  // namespace

void downsample_maps(const SurfaceMaps& fine, SurfaceMaps& coarse) {
  for (int y = 0; y < coarse.height(); ++y) {
    for (int x = 0; x < coarse.width(); ++x) {
      Eigen::Vector3f v_sum = Eigen::Vector3f::Zero();
      Eigen::Vector3f n_sum = Eigen::Vector3f::Zero();
      Eigen::Vector3f first = invalid_point();
      int count = 0;
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const Eigen::Vector3f& v = fine.vertices.at(2 * x + dx, 2 * y + dy);
          const Eigen::Vector3f& n = fine.normals.at(2 * x + dx, 2 * y + dy);
          if (!is_valid(v) || !is_valid(n)) continue;
          if (!is_valid(first)) first = v;
          // Averaging across a depth edge would invent a point between the two surfaces.
          if ((v - first).squaredNorm() > kMaxBlockSpread * kMaxBlockSpread) continue;
          v_sum += v;
          n_sum += n;
          ++count;
        }
      const float n_length = n_sum.norm();
      if (count == 0 || !(n_length > 0.0f)) {
        coarse.vertices.at(x, y) = invalid_point();
        coarse.normals.at(x, y) = invalid_point();
      } else {
        coarse.vertices.at(x, y) = v_sum / static_cast<float>(count);
        coarse.normals.at(x, y) = n_sum / n_length;
      }
    }
  }
}

}  // namespace sf::pipe
