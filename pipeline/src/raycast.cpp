#include "pipeline/raycast.hpp"

#include <algorithm>
#include <cmath>

#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/kernels/tsdf_shared.hpp"

namespace sf::pipe {
namespace {

// Clips [t_min, t_max] of origin + t * dir to the volume's box; false if the ray misses it.
bool clip_to_box(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, const Eigen::Vector3f& box, float& t_min,
                 float& t_max) {
  for (int axis = 0; axis < 3; ++axis) {
    if (std::abs(dir[axis]) < 1e-9f) {
      if (origin[axis] < 0.0f || origin[axis] > box[axis]) return false;
      continue;
    }
    float t0 = (0.0f - origin[axis]) / dir[axis];
    float t1 = (box[axis] - origin[axis]) / dir[axis];
    if (t0 > t1) std::swap(t0, t1);
    t_min = std::max(t_min, t0);
    t_max = std::min(t_max, t1);
  }
  return t_min < t_max;
}

// The first + to - crossing along one ray, as a distance along the (unit) ray; false if none.
bool march(const TsdfVolume& volume, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_min,
           float t_max, float far_step, float near_step, float& t_hit) {
  float t = t_min;
  float previous = 0.0f;
  bool have_previous = false;
  while (t < t_max) {
    float f = 0.0f;
    if (!volume.interpolate(origin + t * dir, f)) {
      have_previous = false;
      t += far_step;
      continue;
    }
    if (have_previous && previous > 0.0f && f <= 0.0f) {
      // Linear interpolation of the zero between the last two samples.
      const float step = t - t_hit;
      t_hit = t - step * f / (f - previous);
      return true;
    }
    if (have_previous && previous < 0.0f && f > 0.0f) return false;  // left a surface from behind
    previous = f;
    have_previous = true;
    t_hit = t;  // remembers where the previous sample was taken
    // |f| * truncation approximates the distance to the surface (a projective TSDF measures it
    // along camera rays, so it is no strict bound): stride a fraction of it, never less than
    // near_step. Far from any surface (|f| = 1) that is the whole configured step.
    t += std::max(near_step, std::abs(f) * far_step);
  }
  return false;
}

}  // namespace

void raycast(const TsdfVolume& volume, const Intrinsics& K, const Pose& T_volume_from_cam, float near_m, float far_m,
             const RaycastConfig& config, SurfaceMaps& out) {
  const Eigen::Matrix3f R = T_volume_from_cam.linear().cast<float>();
  const Eigen::Vector3f origin = T_volume_from_cam.translation().cast<float>();
  const Eigen::Vector3f& box = volume.config().size_m;
  const float far_step = volume.truncation() * config.step_fraction_of_truncation;
  const float near_step = 0.5f * volume.voxel_size().minCoeff();
  for (int v = 0; v < out.height(); ++v) {
    for (int u = 0; u < out.width(); ++u) {
      Eigen::Vector3f& vertex = out.vertices.at(u, v);
      Eigen::Vector3f& normal = out.normals.at(u, v);
      vertex = invalid_point();
      normal = invalid_point();
      const Eigen::Vector3f ray_cam = K.back_project(static_cast<float>(u), static_cast<float>(v), 1.0f);
      const float ray_length_per_depth = ray_cam.norm();
      const Eigen::Vector3f dir = R * (ray_cam / ray_length_per_depth);
      float t_min = near_m * ray_length_per_depth;
      float t_max = far_m * ray_length_per_depth;
      if (!clip_to_box(origin, dir, box, t_min, t_max)) continue;
      float t_hit = 0.0f;
      if (!march(volume, origin, dir, t_min, t_max, far_step, near_step, t_hit)) continue;
      const Eigen::Vector3f p = origin + t_hit * dir;
      Eigen::Vector3f gradient;
      if (!tsdf_gradient(volume, p, gradient)) continue;
      const float length = gradient.norm();
      if (!(length > 0.0f)) continue;
      vertex = p;
      normal = gradient / length;  // the TSDF grows towards free space, so this faces the camera
    }
  }
}

}  // namespace sf::pipe
