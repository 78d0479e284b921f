#pragma once
// Procedural scenes for the synthetic depth source: a union of analytic primitives, a known
// camera trajectory and a Kinect v1 style renderer. Tests use the exact signed distance and
// the ground-truth poses to measure mesh and trajectory error.
//
// Frames. All units are metres. Cameras follow the pinhole convention of pipe::Intrinsics:
// x right, y down, z forward. The world frame IS the first camera's frame:
// T_world_from_cam(0) == Identity, so a TSDF volume that puts the first camera at the centre of
// its near face looking along +z (VolumeConfig's default: 0.3 m behind the face of a 3 m cube)
// spans x, y in [-1.5, 1.5] and z in [0.3, 3.3] in world coordinates, and every built-in scene
// lies inside that box. Each scene is authored in its own "scene" frame (z up, origin at the
// centre of the table top or turntable top); T_world_from_scene() maps it to the world.
//
// Built-in scenes:
//   "tabletop"  a 1.2 x 0.8 m table top with a back wall, a box, a sphere, a cylinder and a
//               torus on it. The camera looks at the table centre from 1.0 m, swinging
//               yaw = 40 deg * sin(2 pi t / 10 s) while its elevation moves 35 +- 6 deg
//               (period 5 s). 300 frames at 30 fps cover one full swing 0 -> +40 -> -40 -> 0.
//   "turntable" an asymmetric figure (box body, sphere head, cylinder arm, torus handle, a
//               post and a foot) on a turntable disc. The camera orbits it at 0.8 m,
//               1 deg per frame, elevation 25 +- 5 deg (period 6 s); 360 frames = one turn.
// The trajectory is defined for any frame index, so a longer stream keeps moving smoothly.
// Per-frame motion stays below 1.5 cm and 1.5 deg.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "base/status.hpp"
#include "hal/synthetic/kinect_noise.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"

namespace sf::hal::synthetic {

// Kinect v1 depth camera as rendered here: 640 x 480 at 30 fps.
inline constexpr int kWidth = 640;
inline constexpr int kHeight = 480;
inline constexpr int kFps = 30;
inline constexpr float kFocalPx = 525.0f;
inline constexpr float kCx = 319.5f;
inline constexpr float kCy = 239.5f;

pipe::Intrinsics kinect_intrinsics();

// One noise-free sample: depth along the camera z axis (0 = no surface) and |cos| of the angle
// between the view ray and the surface normal.
struct SurfaceSample {
  float depth_m = 0.0f;
  float cos_incidence = 0.0f;
};

struct RayHit {
  double t = 0.0;                                    // origin + t * direction is the hit
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // world frame, unit, facing the ray
};

// A camera that circles a target in the scene frame (z up) and always looks at it.
//   yaw(t)       = yaw_rate_deg_s * t + yaw_swing_deg * sin(2 pi t / yaw_period_s)
//   elevation(t) = elevation_deg + elevation_swing_deg * sin(2 pi t / elevation_period_s)
// At yaw 0 the camera sits on the -y side of the target, looking along +y.
struct OrbitTrajectory {
  Eigen::Vector3d target_scene = Eigen::Vector3d::Zero();
  double distance_m = 1.0;
  double yaw_rate_deg_s = 0.0;
  double yaw_swing_deg = 0.0;
  double yaw_period_s = 1.0;
  double elevation_deg = 30.0;
  double elevation_swing_deg = 0.0;
  double elevation_period_s = 1.0;

  pipe::Pose T_scene_from_cam(double time_s) const;
};

class SyntheticScene {
 public:
  static constexpr std::size_t kMaxPrimitives = 32;

  // The names make() knows, in the order enumerate() lists them.
  static std::span<const std::string_view> names();
  // Builds a built-in scene. Unknown names give not_found with the list of known ones.
  static Status make(std::string_view name, SyntheticScene& out);

  // Building blocks, in world coordinates. Cylinder and torus axes are the local z axis; a
  // cylinder spans local z in [-half_height, half_height]. Allocates: call at set-up only.
  Status add_box(const pipe::Pose& T_world_from_box, const Eigen::Vector3d& half_extents_m);
  Status add_sphere(const Eigen::Vector3d& centre_world, double radius_m);
  Status add_cylinder(const pipe::Pose& T_world_from_cylinder, double radius_m, double half_height_m);
  Status add_torus(const pipe::Pose& T_world_from_torus, double major_radius_m, double minor_radius_m);

  std::string_view name() const { return name_; }
  std::size_t primitive_count() const { return primitives_.size(); }

  // Exact Euclidean signed distance to the union of the primitives, negative inside. Inside,
  // where primitives overlap, |value| may under-estimate the distance (min of exact SDFs); on
  // and outside the surface it is exact.
  double signed_distance(const Eigen::Vector3d& p_world) const;
  // Nearest hit with t in (0, t_max] along origin + t * direction (direction need not be unit).
  bool cast_ray(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& direction_world, double t_max,
                RayHit& hit) const;
  // Tight axis-aligned bounds of all primitives in the world frame.
  Eigen::AlignedBox3d bounds_world() const;

  // Trajectory. Frames past frame_count() still have a pose (the motion continues).
  std::size_t frame_count() const { return frame_count_; }
  void set_frame_count(std::size_t frames) { frame_count_ = frames; }
  double timestamp_s(std::size_t frame) const { return static_cast<double>(frame) / kFps; }
  pipe::Pose T_world_from_cam(std::size_t frame) const;
  const pipe::Pose& T_world_from_scene() const { return T_world_from_scene_; }
  const OrbitTrajectory& trajectory() const { return trajectory_; }
  pipe::Intrinsics intrinsics() const { return kinect_intrinsics(); }

  // Noise-free depth and incidence, one ray through each pixel centre. `out` must already be
  // intrinsics.width x intrinsics.height; the call never allocates.
  Status render_exact(const pipe::Pose& T_world_from_cam, const pipe::Intrinsics& intrinsics,
                      pipe::Image<SurfaceSample>& out) const;
  // What the sensor reports: render_exact() into `scratch`, then the noise model into
  // depth_mm (uint16 millimetres, 0 = missing). Both images must match the intrinsics.
  Status render(const pipe::Pose& T_world_from_cam, const pipe::Intrinsics& intrinsics, const NoiseOptions& noise,
                NoiseRng& rng, pipe::Image<SurfaceSample>& scratch, pipe::DepthImage& depth_mm) const;

  enum class Kind : std::uint8_t { box, sphere, cylinder, torus };
  struct Primitive {
    Kind kind = Kind::box;
    pipe::Pose T_local_from_world = pipe::Pose::Identity();
    // box: half extents; sphere: (radius, -, -); cylinder: (radius, half height, -);
    // torus: (major radius, minor radius, -).
    Eigen::Vector3d size = Eigen::Vector3d::Zero();
    Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();
    double bound_radius = 0.0;  // sphere around centre_world that contains the primitive
  };
  std::span<const Primitive> primitives() const { return primitives_; }

 private:
  Status add(Kind kind, const pipe::Pose& T_world_from_local, const Eigen::Vector3d& size);

  std::string_view name_ = "custom";
  std::vector<Primitive> primitives_;
  OrbitTrajectory trajectory_;
  pipe::Pose T_world_from_scene_ = pipe::Pose::Identity();
  std::size_t frame_count_ = 0;
};

}  // namespace sf::hal::synthetic
