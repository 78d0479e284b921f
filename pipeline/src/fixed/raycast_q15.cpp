#include "pipeline/fixed/raycast_q15.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "pipeline/kernels/maps_shared.hpp"
#include "raycast_q15_lanes.hpp"
#include "raycast_q15_ranges.hpp"
#include "raycast_q15_volume.hpp"

namespace sf::pipe {
namespace {

using raycast_q15_detail::Cell;
using raycast_q15_detail::LaneConstants;
using raycast_q15_detail::Lanes;
using raycast_q15_detail::LaneVolume;
using raycast_q15_detail::TileDepthRanges;
using raycast_q15_detail::Volume;

// Clips [t_min, t_max] of origin + t * dir to the box; false if the ray misses it (raycast()'s).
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

struct Ray {
  Eigen::Vector3f g0;      // origin in grid units
  Eigen::Vector3f dg;      // grid units per metre along the ray
  Eigen::Vector3f inv_dg;  // metres per grid unit
};

// t (metres) where the ray leaves the block of 2^kShift voxels holding cell c, a little past
// its boundary.
template <int kShift>
inline float block_exit(const Ray& ray, const Cell& c, float nudge) {
  constexpr int kB = 1 << kShift;
  const int bx = (c.x >> kShift) * kB, by = (c.y >> kShift) * kB, bz = (c.z >> kShift) * kB;
  const float ex = static_cast<float>(ray.dg.x() > 0.0f ? bx + kB : bx);
  const float ey = static_cast<float>(ray.dg.y() > 0.0f ? by + kB : by);
  const float ez = static_cast<float>(ray.dg.z() > 0.0f ? bz + kB : bz);
  const float tx = (ex - ray.g0.x()) * ray.inv_dg.x();
  const float ty = (ey - ray.g0.y()) * ray.inv_dg.y();
  const float tz = (ez - ray.g0.z()) * ray.inv_dg.z();
  return std::min(tx, std::min(ty, tz)) + nudge;
}

struct MarchParams {
  float far_step, near_step, nudge;
};

// One ray's march, resumable: raycast()'s loop with brick skips and lazy weight checks, one
// iteration per advance(), so that several rays can be interleaved (each step waits on its own
// sample's loads; independent rays overlap those waits).
struct March {
  enum State { kRunning, kHit, kMiss };
  Ray ray;
  Eigen::Vector3f dir;
  int u = 0, v = 0;
  float t = 0, t_max = 0, t_previous = 0, t_hit = 0;
  float t_full_min = 0, t_full_max = 0;  // the whole interval, for a hinted window that misses
  bool hinted = false;                   // marching the depth hint's window, not the whole interval
  int previous = 0;
  bool have_previous = false;
  bool previous_checked = false;  // negative samples are checked when taken, positive ones when needed
  std::size_t previous_base = 0;  // the previous sample's cell (Cell::base), for its weight check
  State state = kMiss;
};

inline void restart(March& m, float t_min, float t_max) {
  m.t = t_min;
  m.t_max = t_max;
  m.have_previous = false;
  m.previous_checked = false;
  m.previous = 0;
  m.state = March::kRunning;
}

// A hinted window around depth d (metres) reaches, on both sides, the depth noise of a
// structured-light sensor (about 3 sigma of the Kinect model, 0.0057 d^2) between the live frame
// and the fused model. Behind d it also spans the truncation band and two voxels for the
// march's step (a fused surface behind the measured one is found by marching through positive
// samples). In front it needs only room for one positive sample before the crossing: a voxel
// and a quarter of the truncation. Measured on the fr1/rpy clip (aarch64): 7.5% fewer raycast
// instructions than the full band in front, fr1/rpy ATE 0.02486 m against 0.02483 m, every frame
// tracked; with no truncation at all in front, 9% fewer but ATE 0.02495 m.
inline float window_front(float d, float truncation, float voxel) {
  return 0.25f * truncation + voxel + 0.006f * d * d;
}
inline float window_back(float d, float truncation, float voxel) {
  return truncation + 2.0f * voxel + 0.006f * d * d;
}

// One step of the march; raycast_q15_lanes.hpp's step_lanes is the same for a vector of rays.
// kVector: samples through Volume::sample_vector (the x86 SIMD paths), else Volume::sample.
template <bool kVector>
inline void advance(const Volume& vol, const MarchParams& mp, March& m) {
  constexpr float kInvRaw = 1.0f / static_cast<float>(Voxel::kMaxRaw);
  if (!(m.t < m.t_max)) {
    m.state = March::kMiss;
    return;
  }
  const Eigen::Vector3f g = m.ray.g0 + m.t * m.ray.dg;
  Cell c;
  if (!vol.cell(g, c)) {
    m.have_previous = false;
    m.t += mp.far_step;
    return;
  }
  if (vol.skippable(c)) {
    if (m.have_previous && m.previous < 0) {  // a valid positive sample comes next in raycast()
      m.state = March::kMiss;
      return;
    }
    m.have_previous = false;
    const float exit = vol.super_skippable(c)
                           ? block_exit<BrickGrid::kShift + BrickGrid::kSuperShift>(m.ray, c, mp.nudge)
                           : block_exit<BrickGrid::kShift>(m.ray, c, mp.nudge);
    m.t = std::max(exit, m.t + mp.nudge);
    return;
  }
  const int f = kVector ? vol.sample_vector(c) : vol.sample(c);
  if (f <= 0) {
    if (!vol.observed(c)) {
      m.have_previous = false;
      m.t += mp.far_step;
      return;
    }
    if (m.have_previous && m.previous > 0 && (m.previous_checked || vol.observed_at(m.previous_base))) {
      m.t_hit = m.t - (m.t - m.t_previous) * static_cast<float>(f) / static_cast<float>(f - m.previous);
      m.state = March::kHit;
      return;
    }
    m.previous_checked = true;
  } else {
    if (m.have_previous && m.previous < 0) {
      if (vol.observed(c)) {  // left a surface from behind
        m.state = March::kMiss;
        return;
      }
      m.have_previous = false;
      m.t += mp.far_step;
      return;
    }
    m.previous_checked = false;
  }
  m.previous = f;
  m.previous_base = c.base;
  m.have_previous = true;
  m.t_previous = m.t;
  m.t += std::max(mp.near_step, static_cast<float>(std::abs(f)) * kInvRaw * mp.far_step);
}

#if defined(__ARM_NEON)
// Pixels in 8x8 tiles, x fastest within a tile, then tiles x fastest: neighbouring rays read
// the same voxels, which then stay in cache (the volume is x-fastest, so a ray's z neighbours
// are a slice apart).
class TileOrder {
 public:
  static constexpr int kTile = 8;
  TileOrder(int width, int height) : width_(width), height_(height) {}
  bool next(int& u, int& v) {
    if (width_ <= 0 || tv_ >= height_) return false;
    u = tu_ + du_;
    v = tv_ + dv_;
    if (++du_ < std::min(kTile, width_ - tu_)) return true;
    du_ = 0;
    if (++dv_ < std::min(kTile, height_ - tv_)) return true;
    dv_ = 0;
    tu_ += kTile;
    if (tu_ >= width_) {
      tu_ = 0;
      tv_ += kTile;
    }
    return true;
  }

 private:
  int width_, height_;
  int tu_ = 0, tv_ = 0, du_ = 0, dv_ = 0;
};

// Lane i of s takes ray m's interval and direction, with no previous sample (restart()'s).
inline __attribute__((always_inline)) void load_lane(Lanes& s, int i, const March& m) {
  s.t[i] = m.t;
  s.t_max[i] = m.t_max;
  s.dgx[i] = m.ray.dg.x();
  s.dgy[i] = m.ray.dg.y();
  s.dgz[i] = m.ray.dg.z();
  s.inv_x[i] = m.ray.inv_dg.x();
  s.inv_y[i] = m.ray.inv_dg.y();
  s.inv_z[i] = m.ray.inv_dg.z();
  s.previous[i] = 0;
  s.have_previous[i] = 0;
  s.previous_checked[i] = 0;
  s.running[i] = -1;
}

// Every pixel's ray, raycast_q15_detail::kLanes at a time (raycast_q15_lanes.hpp). start(u, v,
// m) sets a ray up (kRunning when it is to be marched), finish(m) writes its pixel.
template <class Start, class Finish>
inline __attribute__((always_inline)) void march_lanes(const LaneVolume& vol, const LaneConstants& k, int width,
                                                       int height, const Start& start, const Finish& finish,
                                                       int& fallbacks) {
  constexpr int kLanes = raycast_q15_detail::kLanes;
  // Two independent groups of lanes, stepped in turn: a step waits on its own gathers, and the
  // other group's step overlaps that wait (one group alone was 35% slower than the scalar
  // interleaved march on x86).
  constexpr int kGroups = 2;
  TileOrder order(width, height);
  March rays[kGroups][kLanes];
  Lanes s[kGroups] = {};
  // The next ray that needs marching, into m; false when the pixels are used up.
  const auto refill = [&](March& m) {
    int u = 0, v = 0;
    while (order.next(u, v)) {
      start(u, v, m);
      if (m.state == March::kRunning) return true;
      finish(m);
    }
    return false;
  };
  // Lanes of group g whose ray ended: a hinted window without a surface is marched again over
  // the whole interval, from scratch; any other ray is finished and the lane takes the next one.
  const auto retire = [&](Lanes& lanes, March* group) {
#pragma GCC unroll 4
    for (int i = 0; i < kLanes; ++i) {
      if (!(lanes.hit[i] | lanes.miss[i])) continue;
      March& m = group[i];
      if (lanes.miss[i] && m.hinted) {
        m.hinted = false;
        ++fallbacks;
        restart(m, m.t_full_min, m.t_full_max);
        load_lane(lanes, i, m);
        continue;
      }
      m.state = lanes.hit[i] ? March::kHit : March::kMiss;
      m.t_hit = lanes.t_hit[i];
      finish(m);
      lanes.running[i] = 0;
      if (refill(m)) load_lane(lanes, i, m);
    }
  };
  for (int g = 0; g < kGroups; ++g)
#pragma GCC unroll 4
    for (int i = 0; i < kLanes; ++i)
      if (refill(rays[g][i])) load_lane(s[g], i, rays[g][i]);
  for (;;) {
    raycast_q15_detail::LaneI running{};
    for (int g = 0; g < kGroups; ++g) running |= s[g].running;
    if (!raycast_q15_detail::any(running)) break;
    for (int g = 0; g < kGroups; ++g) raycast_q15_detail::step_lanes(vol, k, s[g]);
    for (int g = 0; g < kGroups; ++g)
      if (raycast_q15_detail::any(s[g].hit | s[g].miss)) retire(s[g], rays[g]);
  }
}


#endif  // __ARM_NEON

}  // namespace

RaycastQ15Stats raycast_q15(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                            const Pose& T_volume_from_cam, float near_m, float far_m, const RaycastConfig& config,
                            SurfaceMaps& out, SimdPath path, const RayDepthHint* hint, bool bound_by_bricks) {
  const Volume vol(volume, bricks);
  const bool vector_gradient = path != SimdPath::scalar;  // Volume::central_differences_vector
  const Eigen::Matrix3f R = T_volume_from_cam.linear().cast<float>();
  const Eigen::Vector3f origin = T_volume_from_cam.translation().cast<float>();
  const Eigen::Vector3f& box = volume.config().size_m;
  const Eigen::Vector3f& h = volume.voxel_size();
  const Eigen::Vector3f inv_h = h.cwiseInverse();
  MarchParams mp;
  mp.far_step = volume.truncation() * config.step_fraction_of_truncation;
  mp.near_step = 0.5f * h.minCoeff();
  mp.nudge = 1e-3f * h.minCoeff();
  constexpr float kTinySlope = 1e-20f;
  const Eigen::Vector3f g0 = origin.cwiseProduct(inv_h) - Eigen::Vector3f::Constant(0.5f);
  const bool use_hint = hint != nullptr && hint->depth.width == out.width() && hint->depth.height == out.height();
  RaycastQ15Stats stats;
  TileDepthRanges ranges;
  if (bound_by_bricks) ranges.build(volume, bricks, K, R, origin, near_m, far_m);
  const float range_margin = h.maxCoeff();  // float rounding of box corners and ray positions

  // Sets up pixel (u, v)'s ray; kMiss when it misses the box or the depth range.
  const auto start = [&](int u, int v, March& m) {
    m.u = u;
    m.v = v;
    m.state = March::kMiss;
    const Eigen::Vector3f ray_cam = K.back_project(static_cast<float>(u), static_cast<float>(v), 1.0f);
    const float ray_length_per_depth = ray_cam.norm();
    m.dir = R * (ray_cam / ray_length_per_depth);
    float t_min = near_m * ray_length_per_depth;
    float t_max = far_m * ray_length_per_depth;
    if (bound_by_bricks) {
      float lo = 0.0f, hi = 0.0f;
      if (!ranges.range(u, v, lo, hi)) {
        ++stats.bounded_out;
        return;
      }
      t_min = std::max(t_min, (lo - range_margin) * ray_length_per_depth);
      t_max = std::min(t_max, (hi + range_margin) * ray_length_per_depth);
    }
    if (!clip_to_box(origin, m.dir, box, t_min, t_max)) return;
    m.ray.g0 = g0;
    m.ray.dg = m.dir.cwiseProduct(inv_h);
    // An axis the ray does not move along gets a tiny positive slope, so that its brick exit is
    // far ahead rather than 0 * inf.
    for (int axis = 0; axis < 3; ++axis) {
      if (std::abs(m.ray.dg[axis]) < kTinySlope) m.ray.dg[axis] = kTinySlope;
      m.ray.inv_dg[axis] = 1.0f / m.ray.dg[axis];
    }
    m.t_full_min = t_min;
    m.t_full_max = t_max;
    m.hinted = false;
    if (use_hint) {
      const std::uint16_t d = hint->depth.at(u, v);
      if (d != 0) {
        const float depth_m = static_cast<float>(d) * hint->metres_per_unit;
        const float voxel = h.minCoeff();
        const float lo =
            std::max(t_min, (depth_m - window_front(depth_m, volume.truncation(), voxel)) * ray_length_per_depth);
        const float hi =
            std::min(t_max, (depth_m + window_back(depth_m, volume.truncation(), voxel)) * ray_length_per_depth);
        if (lo < hi) {
          m.hinted = true;
          ++stats.hinted;
          restart(m, lo, hi);
          return;
        }
      }
    }
    restart(m, t_min, t_max);
  };
  const auto finish = [&](const March& m) {
    Eigen::Vector3f& vertex = out.vertices.at(m.u, m.v);
    Eigen::Vector3f& normal = out.normals.at(m.u, m.v);
    vertex = invalid_point();
    normal = invalid_point();
    if (m.state != March::kHit) return;
    Eigen::Vector3f gradient;
    const Eigen::Vector3f g = m.ray.g0 + m.t_hit * m.ray.dg;
    if (!(vector_gradient ? vol.gradient<true>(g, gradient) : vol.gradient<false>(g, gradient))) return;
    gradient = gradient.cwiseProduct(inv_h);  // per metre: only the direction matters
    const float length = gradient.norm();
    if (!(length > 0.0f)) return;
    vertex = origin + m.t_hit * m.dir;
    normal = gradient / length;
  };

#if defined(__ARM_NEON)
  // NEON marches a vector of rays (raycast_q15_lanes.hpp).
  if (path == SimdPath::neon && LaneVolume::fits_lanes(volume)) {
    const LaneVolume lane_volume(volume, bricks);
    const LaneConstants k{g0.x(), g0.y(), g0.z(), mp.far_step, mp.near_step, mp.nudge};
    march_lanes(lane_volume, k, out.width(), out.height(), start, finish, stats.fallbacks);
    return stats;
  }
#endif

  // The scalar and x86 paths: pixels in tiles (TileOrder's), and within a tile row kLanes rays
  // march interleaved, one step each in turn; the x86 SIMD paths sample with SSE2.
  const bool vector = path != SimdPath::scalar && Volume::has_vector_sample();
  constexpr int kTile = 8;  // TileOrder's tiles
  constexpr int kLanes = 4;
  March lanes[kLanes];
  for (int tv = 0; tv < out.height(); tv += kTile)
    for (int tu = 0; tu < out.width(); tu += kTile)
      for (int v = tv; v < std::min(tv + kTile, out.height()); ++v) {
        const int u_end = std::min(tu + kTile, out.width());
        for (int u0 = tu; u0 < u_end; u0 += kLanes) {
          const int count = std::min(kLanes, u_end - u0);
          for (int i = 0; i < count; ++i) start(u0 + i, v, lanes[i]);
          bool running = true;
          while (running) {
            running = false;
            for (int i = 0; i < count; ++i) {
              if (lanes[i].state != March::kRunning) continue;
              if (vector)
                advance<true>(vol, mp, lanes[i]);
              else
                advance<false>(vol, mp, lanes[i]);
              if (lanes[i].state == March::kMiss && lanes[i].hinted) {  // no surface in the window
                lanes[i].hinted = false;
                ++stats.fallbacks;
                restart(lanes[i], lanes[i].t_full_min, lanes[i].t_full_max);
              }
              running = running || lanes[i].state == March::kRunning;
            }
          }
          for (int i = 0; i < count; ++i) finish(lanes[i]);
        }
      }
  return stats;
}

}  // namespace sf::pipe
