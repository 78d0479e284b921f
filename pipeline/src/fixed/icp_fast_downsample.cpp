// downsample_maps_f32: the model's coarse levels, as downsample_maps() (maps.cpp) makes them,
// with a NEON body (4 coarse pixels a step); x86 runs the scalar body (a small share of its
// frame there, where on aarch64 the NEON body pays). Bit-exact with
// downsample_maps() on x86 and across paths everywhere: the same float operations in Eigen's
// x86 order, no FMA contraction.
#include <cmath>

#include "fixed/icp_fast_paths.hpp"
#include "pipeline/kernels/maps_shared.hpp"

namespace sf::pipe {
namespace icp_fast {

void downsample_scalar(const SurfaceMaps& fine, SurfaceMaps& coarse, int y, int x_begin, int x_end) {
  for (int x = x_begin; x < x_end; ++x) {
    float vs[3] = {0.0f, 0.0f, 0.0f}, ns[3] = {0.0f, 0.0f, 0.0f};
    const Eigen::Vector3f* first = nullptr;
    int count = 0;
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const Eigen::Vector3f& v = fine.vertices.at(2 * x + dx, 2 * y + dy);
        const Eigen::Vector3f& n = fine.normals.at(2 * x + dx, 2 * y + dy);
        if (std::isnan(v.x()) || std::isnan(n.x())) continue;
        if (first == nullptr) first = &v;
        const float d0 = v.x() - first->x(), d1 = v.y() - first->y(), d2 = v.z() - first->z();
        // Averaging across a depth edge would invent a point between the two surfaces.
        if (d0 * d0 + (d1 * d1 + d2 * d2) > kDownsampleSpread * kDownsampleSpread) continue;
        for (int k = 0; k < 3; ++k) {
          vs[k] += v(k);
          ns[k] += n(k);
        }
        ++count;
      }
    const float n_length = std::sqrt(ns[0] * ns[0] + (ns[1] * ns[1] + ns[2] * ns[2]));
    if (count == 0 || !(n_length > 0.0f)) {
      coarse.vertices.at(x, y) = invalid_point();
      coarse.normals.at(x, y) = invalid_point();
    } else {
      const float c = static_cast<float>(count);
      coarse.vertices.at(x, y) = Eigen::Vector3f(vs[0] / c, vs[1] / c, vs[2] / c);
      coarse.normals.at(x, y) = Eigen::Vector3f(ns[0] / n_length, ns[1] / n_length, ns[2] / n_length);
    }
  }
}

}  // namespace icp_fast

namespace {

#if defined(__aarch64__)
constexpr bool kHaveNeonDownsample = true;
void downsample_neon_rows(const SurfaceMaps& fine, SurfaceMaps& coarse) { icp_fast::downsample_neon(fine, coarse); }
#else
constexpr bool kHaveNeonDownsample = false;
void downsample_neon_rows(const SurfaceMaps&, SurfaceMaps&) {}
#endif

}  // namespace

void downsample_maps_f32(const SurfaceMaps& fine, SurfaceMaps& coarse, SimdPath path) {
  if (path == SimdPath::neon && kHaveNeonDownsample && simd_path_available(path)) {
    downsample_neon_rows(fine, coarse);
    return;
  }
  for (int y = 0; y < coarse.height(); ++y) icp_fast::downsample_scalar(fine, coarse, y, 0, coarse.width());
}

}  // namespace sf::pipe
