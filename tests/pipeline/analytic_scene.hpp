#pragma once
// A small analytic scene for pipeline tests: three walls of a room corner and a ball, rendered
// exactly by ray intersection. Its geometry pins all six degrees of freedom for ICP.
#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"

namespace sf::pipe::testing {

struct Plane {
  Eigen::Vector3d normal;  // unit, facing the camera side
  double offset;           // normal . p = offset on the plane
};

struct CornerScene {
  // In scene coordinates; the camera at the origin looks along +z.
  Plane planes[3] = {{{0, 0, -1}, -2.0}, {{0, -1, 0}, -0.6}, {{1, 0, 0}, -0.8}};
  Eigen::Vector3d ball_centre{0.2, 0.1, 1.5};
  double ball_radius = 0.25;

  // Distance along the unit ray from origin to the first surface, or infinity.
  double intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Plane& p : planes) {
      const double denom = p.normal.dot(dir);
      if (std::abs(denom) < 1e-12) continue;
      const double t = (p.offset - p.normal.dot(origin)) / denom;
      if (t > 1e-6) best = std::min(best, t);
    }
    const Eigen::Vector3d oc = origin - ball_centre;
    const double b = oc.dot(dir);
    const double c = oc.squaredNorm() - ball_radius * ball_radius;
    const double disc = b * b - c;
    if (disc >= 0) {
      const double t = -b - std::sqrt(disc);
      if (t > 1e-6) best = std::min(best, t);
    }
    return best;
  }

  // Depth (along the optical axis) seen from T_scene_from_cam; 0 where nothing is hit.
  void render(const Pose& T_scene_from_cam, const Intrinsics& K, Image<float>& depth_m) const {
    depth_m.allocate(K.width, K.height);
    for (int v = 0; v < K.height; ++v)
      for (int u = 0; u < K.width; ++u) {
        const Eigen::Vector3d ray_cam((u - double{K.cx}) / K.fx, (v - double{K.cy}) / K.fy, 1.0);
        const Eigen::Vector3d dir = T_scene_from_cam.linear() * ray_cam.normalized();
        const double t = intersect(T_scene_from_cam.translation(), dir);
        depth_m.at(u, v) = std::isfinite(t) ? static_cast<float>(t / ray_cam.norm()) : 0.0f;
      }
  }
};

inline Intrinsics test_intrinsics(int width = 160, int height = 120) {
  const float f = 525.0f * static_cast<float>(width) / 640.0f;
  return {f, f, 0.5f * static_cast<float>(width) - 0.5f, 0.5f * static_cast<float>(height) - 0.5f, width, height};
}

inline Pose small_motion(double angle_deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& translation) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  T.translation() = translation;
  return T;
}

}  // namespace sf::pipe::testing
