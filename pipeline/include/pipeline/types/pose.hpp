#pragma once
// Rigid poses. Names carry direction: T_world_from_cam maps camera coordinates to world ones.
#include <Eigen/Geometry>

namespace sf::pipe {

using Pose = Eigen::Isometry3d;

inline Pose pose_from_tum(double tx, double ty, double tz, double qx, double qy, double qz, double qw) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(tx, ty, tz);
  return T;
}

}  // namespace sf::pipe
