#include "pipeline/volume.hpp"

#include <algorithm>

namespace sf::pipe {

void TsdfVolume::init(const VolumeConfig& config) {
  config_ = config;
  voxel_size_ = config.size_m.cwiseQuotient(config.resolution.cast<float>());
  const std::size_t n = static_cast<std::size_t>(config.resolution.x()) *
                        static_cast<std::size_t>(config.resolution.y()) *
                        static_cast<std::size_t>(config.resolution.z());
  sdf_.assign(n, Voxel::kMaxRaw);
  weight_.assign(n, 0);
}

void TsdfVolume::reset() {
  std::fill(sdf_.begin(), sdf_.end(), static_cast<std::int16_t>(Voxel::kMaxRaw));
  std::fill(weight_.begin(), weight_.end(), std::uint8_t{0});
}

bool TsdfVolume::interpolate(const Eigen::Vector3f& p_volume, float& tsdf_out) const {
  // Continuous voxel coordinates, with voxel centres at integers.
  const Eigen::Vector3f g = p_volume.cwiseQuotient(voxel_size_) - Eigen::Vector3f::Constant(0.5f);
  const int x0 = static_cast<int>(std::floor(g.x()));
  const int y0 = static_cast<int>(std::floor(g.y()));
  const int z0 = static_cast<int>(std::floor(g.z()));
  if (!contains(x0, y0, z0) || !contains(x0 + 1, y0 + 1, z0 + 1)) return false;
  const float fx = g.x() - static_cast<float>(x0);
  const float fy = g.y() - static_cast<float>(y0);
  const float fz = g.z() - static_cast<float>(z0);
  float c[2][2][2];
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const std::size_t i = index(x0 + dx, y0 + dy, z0 + dz);
        if (weight_[i] == 0) return false;
        c[dz][dy][dx] = Voxel::to_tsdf(sdf_[i]);
      }
  const float c00 = c[0][0][0] + fx * (c[0][0][1] - c[0][0][0]);
  const float c01 = c[0][1][0] + fx * (c[0][1][1] - c[0][1][0]);
  const float c10 = c[1][0][0] + fx * (c[1][0][1] - c[1][0][0]);
  const float c11 = c[1][1][0] + fx * (c[1][1][1] - c[1][1][0]);
  const float c0 = c00 + fy * (c01 - c00);
  const float c1 = c10 + fy * (c11 - c10);
  tsdf_out = c0 + fz * (c1 - c0);
  return true;
}

}  // namespace sf::pipe
