#pragma once
// The float reference's per-voxel TSDF update (integrate.cpp) and the raycast's field gradient
// (raycast.cpp), in metres and float on the volume's int16 voxels (Voxel). The fixed engine's
// tsdf_integrate_q15 keeps tsdf_update_at's rule in Q15 (pipeline/fixed/integrate_q15.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>

#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

// Fuses one measurement into one voxel. p_cam: the voxel centre in camera coordinates.
// The signed distance is measured along the viewing ray, so it does not depend on where the
// surface lies in the image.
inline void tsdf_update_at(ImageView<const float> depth_m, const Intrinsics& K, const Eigen::Vector3f& p_cam,
                           float truncation_m, std::uint8_t max_weight, std::int16_t& sdf_raw, std::uint8_t& weight) {
  if (!(p_cam.z() > 0.0f)) return;
  const float inv_z = 1.0f / p_cam.z();
  const float uf = p_cam.x() * K.fx * inv_z + K.cx;
  const float vf = p_cam.y() * K.fy * inv_z + K.cy;
  // Checked as floats first: a voxel near the camera plane projects far outside int range.
  if (!(uf > -0.5f && vf > -0.5f && uf < static_cast<float>(depth_m.width) - 0.5f &&
        vf < static_cast<float>(depth_m.height) - 0.5f))
    return;
  const int u = static_cast<int>(std::lround(uf));
  const int v = static_cast<int>(std::lround(vf));
  const float depth = depth_m.at(u, v);
  if (!(depth > 0.0f)) return;
  const float ray_scale = p_cam.norm() * inv_z;  // distance along the ray per metre of depth
  const float sdf = (depth - p_cam.z()) * ray_scale;
  if (sdf < -truncation_m) return;  // far behind the surface: unseen, leave it alone
  const float tsdf = std::min(1.0f, sdf / truncation_m);
  const float w_old = static_cast<float>(weight);
  const float fused = (Voxel::to_tsdf(sdf_raw) * w_old + tsdf) / (w_old + 1.0f);
  sdf_raw = Voxel::from_tsdf(fused);
  weight = static_cast<std::uint8_t>(std::min<int>(weight + 1, max_weight));
}

// Gradient of the trilinear field inside the one cell that holds p: needs only that cell's
// eight voxels, so it exists on thin bands (surfaces seen at grazing angles) too.
inline bool tsdf_cell_gradient(const TsdfVolume& volume, const Eigen::Vector3f& p, Eigen::Vector3f& gradient) {
  const Eigen::Vector3f& h = volume.voxel_size();
  const Eigen::Vector3f g = p.cwiseQuotient(h) - Eigen::Vector3f::Constant(0.5f);
  const int x0 = static_cast<int>(std::floor(g.x()));
  const int y0 = static_cast<int>(std::floor(g.y()));
  const int z0 = static_cast<int>(std::floor(g.z()));
  if (!volume.contains(x0, y0, z0) || !volume.contains(x0 + 1, y0 + 1, z0 + 1)) return false;
  float c[2][2][2];
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        if (volume.weight(x0 + dx, y0 + dy, z0 + dz) == 0) return false;
        c[dz][dy][dx] = volume.tsdf(x0 + dx, y0 + dy, z0 + dz);
      }
  const float fx = g.x() - static_cast<float>(x0);
  const float fy = g.y() - static_cast<float>(y0);
  const float fz = g.z() - static_cast<float>(z0);
  const auto lerp = [](float a, float b, float t) { return a + t * (b - a); };
  const auto bilerp = [&](float a, float b, float c2, float d, float s, float t) {
    return lerp(lerp(a, b, s), lerp(c2, d, s), t);
  };
  gradient.x() = bilerp(c[0][0][1] - c[0][0][0], c[0][1][1] - c[0][1][0], c[1][0][1] - c[1][0][0],
                        c[1][1][1] - c[1][1][0], fy, fz) /
                 h.x();
  gradient.y() = bilerp(c[0][1][0] - c[0][0][0], c[0][1][1] - c[0][0][1], c[1][1][0] - c[1][0][0],
                        c[1][1][1] - c[1][0][1], fx, fz) /
                 h.y();
  gradient.z() = bilerp(c[1][0][0] - c[0][0][0], c[1][0][1] - c[0][0][1], c[1][1][0] - c[0][1][0],
                        c[1][1][1] - c[0][1][1], fx, fy) /
                 h.z();
  return true;
}

// TSDF gradient by central differences of the trilinear field (smoother), falling back to the
// gradient inside p's cell where a neighbour is unobserved; false where neither exists.
inline bool tsdf_gradient(const TsdfVolume& volume, const Eigen::Vector3f& p, Eigen::Vector3f& gradient) {
  const Eigen::Vector3f& h = volume.voxel_size();
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Vector3f offset = Eigen::Vector3f::Zero();
    offset[axis] = h[axis];
    float plus = 0.0f, minus = 0.0f;
    if (!volume.interpolate(p + offset, plus) || !volume.interpolate(p - offset, minus))
      return tsdf_cell_gradient(volume, p, gradient);
    gradient[axis] = (plus - minus) / (2.0f * h[axis]);
  }
  return true;
}

}  // namespace sf::pipe
