#pragma once
// ATE RMSE after a rigid (no scale) alignment, as the TUM benchmark defines it.
#include <cmath>
#include <vector>

#include <Eigen/Geometry>

namespace sf::testing {

inline double ate_rmse(const std::vector<Eigen::Vector3d>& truth, const std::vector<Eigen::Vector3d>& estimate) {
  const auto n = static_cast<Eigen::Index>(truth.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    src.col(i) = estimate[static_cast<std::size_t>(i)];
    dst.col(i) = truth[static_cast<std::size_t>(i)];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
  double sum = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d aligned = T.topLeftCorner<3, 3>() * src.col(i) + T.topRightCorner<3, 1>();
    sum += (aligned - dst.col(i)).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(n));
}

}  // namespace sf::testing
