#include "hal/synthetic/synthetic_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace sf::hal::synthetic {

namespace {

using Eigen::Vector3d;

constexpr double kTMin = 1e-9;          // hits nearer than this along the ray are ignored
constexpr double kTraceEpsilon = 1e-7;  // sphere tracing stops this close to the torus
constexpr int kTraceMaxSteps = 256;
constexpr double kInf = std::numeric_limits<double>::infinity();

double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }

// The per-pixel geometry works on this plain struct rather than Eigen: it is as fast when
// optimised and many times faster in unoptimised (Debug, sanitizer) builds.
struct V3 {
  double x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 to_v3(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline Vector3d to_eigen(V3 v) { return {v.x, v.y, v.z}; }

double sdf_box(V3 p, V3 half) {
  const double qx = std::abs(p.x) - half.x, qy = std::abs(p.y) - half.y, qz = std::abs(p.z) - half.z;
  const double ox = std::max(qx, 0.0), oy = std::max(qy, 0.0), oz = std::max(qz, 0.0);
  return std::sqrt(ox * ox + oy * oy + oz * oz) + std::min(std::max(qx, std::max(qy, qz)), 0.0);
}

double sdf_cylinder(V3 p, double radius, double half_height) {
  const double dr = std::sqrt(p.x * p.x + p.y * p.y) - radius;
  const double dz = std::abs(p.z) - half_height;
  const double odr = std::max(dr, 0.0), odz = std::max(dz, 0.0);
  return std::min(std::max(dr, dz), 0.0) + std::sqrt(odr * odr + odz * odz);
}

double sdf_torus(V3 p, double major, double minor) {
  const double ring = std::sqrt(p.x * p.x + p.y * p.y) - major;
  return std::sqrt(ring * ring + p.z * p.z) - minor;
}

double sdf_local(const SyntheticScene::Primitive& prim, V3 p) {
  switch (prim.kind) {
    case SyntheticScene::Kind::box: return sdf_box(p, to_v3(prim.size));
    case SyntheticScene::Kind::sphere: return std::sqrt(dot(p, p)) - prim.size.x();
    case SyntheticScene::Kind::cylinder: return sdf_cylinder(p, prim.size.x(), prim.size.y());
    case SyntheticScene::Kind::torus: return sdf_torus(p, prim.size.x(), prim.size.y());
  }
  return kInf;
}

// Entry and exit of the ray o + t d through the sphere |p| = radius; false if it misses.
bool sphere_span(V3 o, V3 d, double radius, double& t_in, double& t_out) {
  const double a = dot(d, d);
  const double b = dot(o, d);
  const double c = dot(o, o) - radius * radius;
  const double disc = b * b - a * c;
  if (disc < 0.0 || a <= 0.0) return false;
  const double root = std::sqrt(disc);
  t_in = (-b - root) / a;
  t_out = (-b + root) / a;
  return true;
}

bool hit_box(V3 half, V3 o, V3 d, double t_max, double& t, V3& n) {
  const double oc[3] = {o.x, o.y, o.z}, dc[3] = {d.x, d.y, d.z}, hc[3] = {half.x, half.y, half.z};
  double t_near = -kInf;
  double t_far = kInf;
  int axis = -1;
  for (int i = 0; i < 3; ++i) {
    if (dc[i] == 0.0) {
      if (std::abs(oc[i]) > hc[i]) return false;
      continue;
    }
    double t1 = (-hc[i] - oc[i]) / dc[i];
    double t2 = (hc[i] - oc[i]) / dc[i];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_near) {
      t_near = t1;
      axis = i;
    }
    t_far = std::min(t_far, t2);
  }
  if (axis < 0 || t_near > t_far || t_near <= kTMin || t_near > t_max) return false;
  t = t_near;
  const double outward = dc[axis] > 0.0 ? -1.0 : 1.0;
  n = {axis == 0 ? outward : 0.0, axis == 1 ? outward : 0.0, axis == 2 ? outward : 0.0};
  return true;
}

bool hit_sphere(double radius, V3 o, V3 d, double t_max, double& t, V3& n) {
  double t_in = 0.0, t_out = 0.0;
  if (!sphere_span(o, d, radius, t_in, t_out) || t_in <= kTMin || t_in > t_max) return false;
  t = t_in;
  n = (1.0 / radius) * (o + t_in * d);
  return true;
}

bool hit_cylinder(double radius, double half_height, V3 o, V3 d, double t_max, double& t, V3& n) {
  bool found = false;
  double best = t_max;
  // Side wall: the entering root of the infinite cylinder, kept if it lies between the caps.
  const double a = d.x * d.x + d.y * d.y;
  if (a > 0.0) {
    const double b = o.x * d.x + o.y * d.y;
    const double c = o.x * o.x + o.y * o.y - radius * radius;
    const double disc = b * b - a * c;
    if (disc >= 0.0) {
      const double ts = (-b - std::sqrt(disc)) / a;
      const double z = o.z + ts * d.z;
      if (ts > kTMin && ts <= best && std::abs(z) <= half_height) {
        best = ts;
        n = {(o.x + ts * d.x) / radius, (o.y + ts * d.y) / radius, 0.0};
        found = true;
      }
    }
  }
  // The cap the ray enters through.
  if (d.z != 0.0) {
    const double cap_z = d.z < 0.0 ? half_height : -half_height;
    const double tc = (cap_z - o.z) / d.z;
    const double x = o.x + tc * d.x;
    const double y = o.y + tc * d.y;
    if (tc > kTMin && tc <= best && x * x + y * y <= radius * radius) {
      best = tc;
      n = {0.0, 0.0, d.z < 0.0 ? 1.0 : -1.0};
      found = true;
    }
  }
  if (found) t = best;
  return found;
}

// The torus has no cheap closed-form hit (a quartic), so sphere-trace its exact SDF inside the
// bounding sphere. Steps never overshoot, so the hit is at most kTraceEpsilon outside.
bool hit_torus(double major, double minor, V3 o, V3 d, double t_max, double& t, V3& n) {
  double t_in = 0.0, t_out = 0.0;
  if (!sphere_span(o, d, major + minor, t_in, t_out)) return false;
  t_out = std::min(t_out, t_max);
  double ts = std::max(t_in, kTMin);
  const double inv_len = 1.0 / std::sqrt(dot(d, d));
  for (int step = 0; step < kTraceMaxSteps && ts <= t_out; ++step) {
    const V3 p = o + ts * d;
    const double s = sdf_torus(p, major, minor);
    if (s < kTraceEpsilon) {
      const double ring = std::sqrt(p.x * p.x + p.y * p.y);
      if (ring <= 0.0) return false;
      const V3 radial = p - V3{p.x * major / ring, p.y * major / ring, 0.0};
      t = ts;
      n = (1.0 / std::sqrt(dot(radial, radial))) * radial;
      return true;
    }
    ts += s * inv_len;
  }
  return false;
}

bool hit_local(SyntheticScene::Kind kind, V3 size, V3 o, V3 d, double t_max, double& t, V3& n) {
  switch (kind) {
    case SyntheticScene::Kind::box: return hit_box(size, o, d, t_max, t, n);
    case SyntheticScene::Kind::sphere: return hit_sphere(size.x, o, d, t_max, t, n);
    case SyntheticScene::Kind::cylinder: return hit_cylinder(size.x, size.y, o, d, t_max, t, n);
    case SyntheticScene::Kind::torus: return hit_torus(size.x, size.y, o, d, t_max, t, n);
  }
  return false;
}

// Half-widths of a primitive's world AABB, from its local-to-world rotation.
Vector3d world_extent(const SyntheticScene::Primitive& prim) {
  const Eigen::Matrix3d R = prim.T_local_from_world.linear().transpose();
  const Vector3d axis = R.col(2);
  Vector3d e = Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const double across = std::sqrt(std::max(0.0, 1.0 - axis[i] * axis[i]));
    switch (prim.kind) {
      case SyntheticScene::Kind::box: e[i] = R.row(i).cwiseAbs().transpose().dot(prim.size); break;
      case SyntheticScene::Kind::sphere: e[i] = prim.size.x(); break;
      case SyntheticScene::Kind::cylinder: e[i] = std::abs(axis[i]) * prim.size.y() + prim.size.x() * across; break;
      case SyntheticScene::Kind::torus: e[i] = prim.size.x() * across + prim.size.y(); break;
    }
  }
  return e;
}

pipe::Pose make_pose(const Vector3d& translation, const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity()) {
  pipe::Pose T = pipe::Pose::Identity();
  T.linear() = rotation;
  T.translation() = translation;
  return T;
}

Eigen::Matrix3d rot(double deg, const Vector3d& axis) {
  return Eigen::AngleAxisd(deg_to_rad(deg), axis.normalized()).toRotationMatrix();
}

// Adds parts authored in the scene frame; remembers the first failure.
class Builder {
 public:
  Builder(SyntheticScene& scene, const pipe::Pose& T_world_from_scene)
      : scene_(scene), T_world_from_scene_(T_world_from_scene) {}
  void box(const pipe::Pose& T_scene_from_box, const Vector3d& half) {
    keep(scene_.add_box(T_world_from_scene_ * T_scene_from_box, half));
  }
  void sphere(const Vector3d& centre_scene, double radius) {
    keep(scene_.add_sphere(T_world_from_scene_ * centre_scene, radius));
  }
  void cylinder(const pipe::Pose& T_scene_from_cyl, double radius, double half_height) {
    keep(scene_.add_cylinder(T_world_from_scene_ * T_scene_from_cyl, radius, half_height));
  }
  void torus(const pipe::Pose& T_scene_from_torus, double major, double minor) {
    keep(scene_.add_torus(T_world_from_scene_ * T_scene_from_torus, major, minor));
  }
  Status status() const { return status_; }

 private:
  void keep(Status s) {
    if (status_ && !s) status_ = std::move(s);
  }
  SyntheticScene& scene_;
  pipe::Pose T_world_from_scene_;
  Status status_;
};

const Vector3d kZ = Vector3d::UnitZ();

// Scene frame: z up, origin at the centre of the table top. Objects sink 5 mm into whatever
// they stand on so that the union has no zero-thickness seams.
void build_tabletop(Builder& b) {
  b.box(make_pose({0.0, 0.0, -0.02}), {0.60, 0.40, 0.02});                    // table top
  b.box(make_pose({0.0, 0.62, -0.05}), {1.00, 0.02, 0.70});                   // back wall
  b.box(make_pose({-0.25, 0.05, 0.055}, rot(25.0, kZ)), {0.10, 0.07, 0.06});  // box
  b.sphere({0.24, -0.06, 0.085}, 0.09);                                       // ball
  b.cylinder(make_pose({0.06, 0.20, 0.115}), 0.055, 0.12);                    // can
  b.torus(make_pose({-0.05, -0.20, 0.023}), 0.09, 0.028);                     // ring, lying flat
}

// Scene frame: z up, origin at the centre of the turntable's top. The figure has parts on
// every side at different heights so that no rotation maps it onto itself.
void build_turntable(Builder& b) {
  b.cylinder(make_pose({0.0, 0.0, -0.015}), 0.26, 0.015);                               // platter
  b.cylinder(make_pose({0.0, 0.0, -0.12}), 0.14, 0.10);                                 // plinth
  b.box(make_pose({0.0, 0.0, 0.13}), {0.08, 0.055, 0.135});                             // body
  b.sphere({0.015, 0.0, 0.32}, 0.068);                                                  // head
  b.cylinder(make_pose({0.155, 0.0, 0.19}, rot(90.0, Vector3d::UnitY())), 0.03, 0.10);  // arm
  b.torus(make_pose({-0.125, 0.0, 0.16}, rot(90.0, Vector3d::UnitX())), 0.068, 0.019);  // handle
  b.box(make_pose({0.055, -0.095, 0.022}, rot(30.0, kZ)), {0.068, 0.047, 0.027});       // foot
  b.cylinder(make_pose({-0.16, 0.135, 0.083}), 0.027, 0.088);                           // post
}

constexpr std::array<std::string_view, 2> kSceneNames = {"tabletop", "turntable"};

}  // namespace

pipe::Intrinsics kinect_intrinsics() { return {kFocalPx, kFocalPx, kCx, kCy, kWidth, kHeight}; }

pipe::Pose OrbitTrajectory::T_scene_from_cam(double time_s) const {
  const double yaw_swing = yaw_period_s > 0.0 ? std::sin(2.0 * std::numbers::pi * time_s / yaw_period_s) : 0.0;
  const double elev_swing =
      elevation_period_s > 0.0 ? std::sin(2.0 * std::numbers::pi * time_s / elevation_period_s) : 0.0;
  const double yaw = deg_to_rad(yaw_rate_deg_s * time_s + yaw_swing_deg * yaw_swing);
  const double elevation = deg_to_rad(elevation_deg + elevation_swing_deg * elev_swing);
  const Vector3d centre =
      target_scene + distance_m * Vector3d(std::sin(yaw) * std::cos(elevation), -std::cos(yaw) * std::cos(elevation),
                                           std::sin(elevation));
  const Vector3d forward = (target_scene - centre).normalized();
  const Vector3d right = forward.cross(Vector3d::UnitZ()).normalized();
  const Vector3d down = forward.cross(right);
  Eigen::Matrix3d R;
  R << right, down, forward;
  return make_pose(centre, R);
}

std::span<const std::string_view> SyntheticScene::names() { return kSceneNames; }

Status SyntheticScene::make(std::string_view name, SyntheticScene& out) {
  SyntheticScene scene;
  OrbitTrajectory orbit;
  if (name == kSceneNames[0]) {
    orbit.target_scene = {0.0, 0.0, 0.08};
    orbit.distance_m = 1.0;
    orbit.yaw_swing_deg = 40.0;
    orbit.yaw_period_s = 10.0;
    orbit.elevation_deg = 35.0;
    orbit.elevation_swing_deg = 6.0;
    orbit.elevation_period_s = 5.0;
    scene.frame_count_ = 300;
  } else if (name == kSceneNames[1]) {
    orbit.target_scene = {0.0, 0.0, 0.16};
    orbit.distance_m = 0.8;
    orbit.yaw_rate_deg_s = 30.0;
    orbit.elevation_deg = 25.0;
    orbit.elevation_swing_deg = 5.0;
    orbit.elevation_period_s = 6.0;
    scene.frame_count_ = 360;
  } else {
    std::string known;
    for (const std::string_view n : kSceneNames) known += (known.empty() ? "" : ", ") + std::string(n);
    return {StatusCode::not_found, "synthetic: unknown scene '" + std::string(name) + "' (known: " + known + ")"};
  }
  scene.name_ = name == kSceneNames[0] ? kSceneNames[0] : kSceneNames[1];
  scene.trajectory_ = orbit;
  scene.T_world_from_scene_ = orbit.T_scene_from_cam(0.0).inverse();
  Builder builder(scene, scene.T_world_from_scene_);
  if (scene.name_ == kSceneNames[0]) {
    build_tabletop(builder);
  } else {
    build_turntable(builder);
  }
  if (Status s = builder.status(); !s) return s;
  out = std::move(scene);
  return Status::ok();
}

Status SyntheticScene::add(Kind kind, const pipe::Pose& T_world_from_local, const Eigen::Vector3d& size) {
  if (primitives_.size() >= kMaxPrimitives) {
    return {StatusCode::invalid_argument,
            "synthetic scene: more than " + std::to_string(kMaxPrimitives) + " primitives"};
  }
  Primitive prim;
  prim.kind = kind;
  prim.T_local_from_world = T_world_from_local.inverse(Eigen::Isometry);
  prim.size = size;
  prim.centre_world = T_world_from_local.translation();
  switch (kind) {
    case Kind::box: prim.bound_radius = size.norm(); break;
    case Kind::sphere: prim.bound_radius = size.x(); break;
    case Kind::cylinder: prim.bound_radius = std::hypot(size.x(), size.y()); break;
    case Kind::torus: prim.bound_radius = size.x() + size.y(); break;
  }
  primitives_.push_back(prim);
  return Status::ok();
}

Status SyntheticScene::add_box(const pipe::Pose& T_world_from_box, const Eigen::Vector3d& half_extents_m) {
  if (!(half_extents_m.minCoeff() > 0.0)) {
    return {StatusCode::invalid_argument, "synthetic scene: box half extents must be > 0"};
  }
  return add(Kind::box, T_world_from_box, half_extents_m);
}

Status SyntheticScene::add_sphere(const Eigen::Vector3d& centre_world, double radius_m) {
  if (!(radius_m > 0.0)) return {StatusCode::invalid_argument, "synthetic scene: sphere radius must be > 0"};
  return add(Kind::sphere, make_pose(centre_world), {radius_m, 0.0, 0.0});
}

Status SyntheticScene::add_cylinder(const pipe::Pose& T_world_from_cylinder, double radius_m, double half_height_m) {
  if (!(radius_m > 0.0) || !(half_height_m > 0.0)) {
    return {StatusCode::invalid_argument, "synthetic scene: cylinder radius and half height must be > 0"};
  }
  return add(Kind::cylinder, T_world_from_cylinder, {radius_m, half_height_m, 0.0});
}

Status SyntheticScene::add_torus(const pipe::Pose& T_world_from_torus, double major_radius_m, double minor_radius_m) {
  if (!(minor_radius_m > 0.0) || !(major_radius_m > minor_radius_m)) {
    return {StatusCode::invalid_argument, "synthetic scene: torus needs major radius > minor radius > 0"};
  }
  return add(Kind::torus, T_world_from_torus, {major_radius_m, minor_radius_m, 0.0});
}

double SyntheticScene::signed_distance(const Eigen::Vector3d& p_world) const {
  double best = kInf;
  for (const Primitive& prim : primitives_) {
    best = std::min(best, sdf_local(prim, to_v3(prim.T_local_from_world * p_world)));
  }
  return best;
}

bool SyntheticScene::cast_ray(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& direction_world, double t_max,
                              RayHit& hit) const {
  bool found = false;
  double best = t_max;
  for (const Primitive& prim : primitives_) {
    const V3 o = to_v3(prim.T_local_from_world * origin_world);
    const V3 d = to_v3(prim.T_local_from_world.linear() * direction_world);
    double t = 0.0;
    V3 n_local{};
    if (hit_local(prim.kind, to_v3(prim.size), o, d, best, t, n_local)) {
      best = t;
      found = true;
      hit.t = t;
      hit.normal = prim.T_local_from_world.linear().transpose() * to_eigen(n_local);
    }
  }
  if (found && hit.normal.dot(direction_world) > 0.0) hit.normal = -hit.normal;
  return found;
}

Eigen::AlignedBox3d SyntheticScene::bounds_world() const {
  Eigen::AlignedBox3d box;  // starts empty
  for (const Primitive& prim : primitives_) {
    const Vector3d e = world_extent(prim);
    box.extend(prim.centre_world - e);
    box.extend(prim.centre_world + e);
  }
  return box;
}

pipe::Pose SyntheticScene::T_world_from_cam(std::size_t frame) const {
  return T_world_from_scene_ * trajectory_.T_scene_from_cam(timestamp_s(frame));
}

namespace {

// One primitive seen from this frame's camera; filled on the stack per frame.
struct FramePrimitive {
  V3 R_rows[3];     // rows of R_local_from_cam
  V3 origin_local;  // the camera centre in the primitive's frame
  V3 centre_cam;    // bounding-sphere centre in the camera frame
  double bound_radius_sq;
  V3 size;
  SyntheticScene::Kind kind;
};

Status size_mismatch(const char* what, int width, int height, const pipe::Intrinsics& intrinsics) {
  return {StatusCode::invalid_argument, std::string("synthetic render: ") + what + " is " + std::to_string(width) +
                                            "x" + std::to_string(height) + ", intrinsics are " +
                                            std::to_string(intrinsics.width) + "x" + std::to_string(intrinsics.height)};
}

}  // namespace

Status SyntheticScene::render_exact(const pipe::Pose& T_world_from_cam, const pipe::Intrinsics& intrinsics,
                                    pipe::Image<SurfaceSample>& out) const {
  if (out.width() != intrinsics.width || out.height() != intrinsics.height) {
    return size_mismatch("exact image", out.width(), out.height(), intrinsics);
  }
  std::array<FramePrimitive, kMaxPrimitives> frame_prims;
  const std::size_t count = primitives_.size();
  const Eigen::Matrix3d R_world_from_cam = T_world_from_cam.linear();
  const Vector3d cam_world = T_world_from_cam.translation();
  for (std::size_t k = 0; k < count; ++k) {
    const Primitive& prim = primitives_[k];
    const Eigen::Matrix3d R = prim.T_local_from_world.linear() * R_world_from_cam;
    for (int i = 0; i < 3; ++i) frame_prims[k].R_rows[i] = {R(i, 0), R(i, 1), R(i, 2)};
    frame_prims[k].origin_local = to_v3(prim.T_local_from_world * cam_world);
    frame_prims[k].centre_cam = to_v3(R_world_from_cam.transpose() * (prim.centre_world - cam_world));
    frame_prims[k].bound_radius_sq = prim.bound_radius * prim.bound_radius;
    frame_prims[k].size = to_v3(prim.size);
    frame_prims[k].kind = prim.kind;
  }

  const double fx = intrinsics.fx, fy = intrinsics.fy, cx = intrinsics.cx, cy = intrinsics.cy;
  for (int y = 0; y < intrinsics.height; ++y) {
    SurfaceSample* row = out.data() + static_cast<std::ptrdiff_t>(y) * out.width();
    const double dir_y = (static_cast<double>(y) - cy) / fy;
    for (int x = 0; x < intrinsics.width; ++x) {
      // Direction with unit z, so the ray parameter t is the depth itself.
      const V3 dir{(static_cast<double>(x) - cx) / fx, dir_y, 1.0};
      const double dir_sq = dot(dir, dir);
      double best = kInf;
      double cos_incidence = 0.0;
      for (std::size_t k = 0; k < count; ++k) {
        const FramePrimitive& fp = frame_prims[k];
        // Cheap reject against the bounding sphere, and against anything already nearer.
        const double along = dot(fp.centre_cam, dir);
        const double t_centre = along / dir_sq;
        const double off_axis_sq = dot(fp.centre_cam, fp.centre_cam) - along * t_centre;
        if (off_axis_sq > fp.bound_radius_sq) continue;
        const double half_chord = std::sqrt((fp.bound_radius_sq - off_axis_sq) / dir_sq);
        if (t_centre + half_chord <= 0.0 || t_centre - half_chord >= best) continue;
        const V3 dir_local{dot(fp.R_rows[0], dir), dot(fp.R_rows[1], dir), dot(fp.R_rows[2], dir)};
        double t = 0.0;
        V3 n_local{};
        if (hit_local(fp.kind, fp.size, fp.origin_local, dir_local, best, t, n_local)) {
          best = t;
          cos_incidence = std::abs(dot(n_local, dir_local)) / std::sqrt(dir_sq);
        }
      }
      row[x] =
          best < kInf ? SurfaceSample{static_cast<float>(best), static_cast<float>(cos_incidence)} : SurfaceSample{};
    }
  }
  return Status::ok();
}

Status SyntheticScene::render(const pipe::Pose& T_world_from_cam, const pipe::Intrinsics& intrinsics,
                              const NoiseOptions& noise, NoiseRng& rng, pipe::Image<SurfaceSample>& scratch,
                              pipe::DepthImage& depth_mm) const {
  if (depth_mm.width() != intrinsics.width || depth_mm.height() != intrinsics.height) {
    return size_mismatch("depth image", depth_mm.width(), depth_mm.height(), intrinsics);
  }
  if (Status s = render_exact(T_world_from_cam, intrinsics, scratch); !s) return s;

  const int width = intrinsics.width, height = intrinsics.height;
  const float cos_min = static_cast<float>(std::cos(deg_to_rad(noise.max_incidence_deg)));
  const int r = std::max(0, noise.edge_radius_px);
  const SurfaceSample* exact = scratch.data();
  std::uint16_t* out = depth_mm.data();

  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const std::ptrdiff_t i = static_cast<std::ptrdiff_t>(y) * width + x;
      out[i] = 0;
      const SurfaceSample s = exact[i];
      if (!(s.depth_m > 0.0f)) continue;
      if (noise.grazing_dropout && s.cos_incidence < cos_min) continue;
      if (noise.edge_dropout) {
        // An occlusion boundary: a neighbour with no surface, or one much nearer or farther.
        const float limit = static_cast<float>(noise.edge_fraction) * s.depth_m;
        bool edge = false;
        for (int ny = std::max(0, y - r); ny <= std::min(height - 1, y + r) && !edge; ++ny) {
          const SurfaceSample* nrow = exact + static_cast<std::ptrdiff_t>(ny) * width;
          for (int nx = std::max(0, x - r); nx <= std::min(width - 1, x + r); ++nx) {
            const float nz = nrow[nx].depth_m;
            if (!(nz > 0.0f) || std::abs(nz - s.depth_m) > limit) {
              edge = true;
              break;
            }
          }
        }
        if (edge) continue;
      }
      double z = s.depth_m;
      if (noise.axial) z += axial_sigma_m(s.depth_m) * rng.gaussian();
      if (noise.quantise) z = quantise_depth_m(z);
      if (noise.range_limits && (z < noise.min_depth_m || z > noise.max_depth_m)) continue;
      if (!(z > 0.0)) continue;
      const double mm = std::round(z * 1000.0);
      out[i] = static_cast<std::uint16_t>(std::min(mm, 65535.0));
    }
  }
  return Status::ok();
}

}  // namespace sf::hal::synthetic
