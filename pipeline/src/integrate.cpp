#include "pipeline/integrate.hpp"

#include "pipeline/kernels/tsdf_shared.hpp"

namespace sf::pipe {

void integrate(TsdfVolume& volume, ImageView<const float> depth_m, const Intrinsics& K, const Pose& T_volume_from_cam) {
  const Pose T_cam_from_volume = T_volume_from_cam.inverse();
  const Eigen::Matrix3f R = T_cam_from_volume.linear().cast<float>();
  const Eigen::Vector3f t = T_cam_from_volume.translation().cast<float>();
  const Eigen::Vector3i& n = volume.resolution();
  const float truncation = volume.truncation();
  const std::uint8_t max_weight = volume.config().max_weight;
  std::int16_t* sdf = volume.sdf_data();
  std::uint8_t* weight = volume.weight_data();
  for (int z = 0; z < n.z(); ++z) {
    for (int y = 0; y < n.y(); ++y) {
      // Walk the row in camera coordinates: each step in x adds the same vector.
      Eigen::Vector3f p_cam = R * volume.voxel_center(0, y, z) + t;
      const Eigen::Vector3f step = R.col(0) * volume.voxel_size().x();
      std::size_t i = volume.index(0, y, z);
      for (int x = 0; x < n.x(); ++x, ++i, p_cam += step)
        tsdf_update_at(depth_m, K, p_cam, truncation, max_weight, sdf[i], weight[i]);
    }
  }
}

}  // namespace sf::pipe
