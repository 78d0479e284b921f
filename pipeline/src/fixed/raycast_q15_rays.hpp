#pragma once
// raycast_q15's work per ray around the march (private to the kernel; see raycast_q15.hpp):
// setting a pixel's ray up (start: direction, interval, tile depth bound, box, hint window) and
// writing the pixel's vertex from the march's end (finish). The frame's constants are
// computed once, in the constructor, so that a ray costs only its own arithmetic.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include <Eigen/Core>

#include "pipeline/fixed/raycast_q15.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "raycast_q15_march.hpp"
#include "raycast_q15_ranges.hpp"
#include "raycast_q15_volume.hpp"

namespace sf::pipe::raycast_q15_detail {

// The scalar and the vector forms of the few operations the ray set-up needs, so that one body
// (Rays::set_up) serves a ray and a vector of rays with the same arithmetic. The files that
// include this are built without FP contraction (pipeline/CMakeLists.txt), so a lane rounds as a
// scalar does.
struct ScalarMath {
  using F = float;
  using M = bool;
  static float select(bool m, float a, float b) { return m ? a : b; }
  static float abs(float x) { return std::abs(x); }
  static float sqrt(float x) { return std::sqrt(x); }
  static bool all() { return true; }
  static bool and_not(bool a, bool b) { return a && !b; }
};
struct LaneMath {
  using F = LaneF;
  using M = LaneI;
  static LaneF select(LaneI m, LaneF a, LaneF b) { return pick(m, a, b); }
  static LaneF abs(LaneF x) { return __builtin_bit_cast(LaneF, __builtin_bit_cast(LaneI, x) & 0x7fffffff); }
  static LaneF sqrt(LaneF x) { return lane_sqrt(x); }
  static LaneI all() { return broadcast(-1); }
  static LaneI and_not(LaneI a, LaneI b) { return a & ~b; }
};
// std::max and std::min, as the scalar code uses them.
template <class Math, class F>
F max_of(F a, F b) {
  return Math::select(a < b, b, a);
}
template <class Math, class F>
F min_of(F a, F b) {
  return Math::select(b < a, b, a);
}

// One ray's (or a vector of rays') set-up, before it is written into a March.
template <class Math>
struct RaySetUp {
  using F = typename Math::F;
  using M = typename Math::M;
  F dir[3], dg[3], inv_dg[3];
  F t0, t1;   // the interval to march: the hint window where there is a hint
  M marched;  // inside the box, the depth range and the window, where there is one
  M hinted;
};

class Rays {
 public:
  Rays(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K, const Pose& T_volume_from_cam,
       float near_m, float far_m, const RayDepthHint* hint, bool bound_by_bricks, SurfaceMaps& out)
      : vol_(volume, bricks),
        K_(K),
        R_(T_volume_from_cam.linear().cast<float>()),
        origin_(T_volume_from_cam.translation().cast<float>()),
        box_(volume.config().size_m),
        inv_h_(volume.voxel_size().cwiseInverse()),
        g0_(origin_.cwiseProduct(inv_h_) - Eigen::Vector3f::Constant(0.5f)),
        near_m_(near_m),
        far_m_(far_m),
        range_margin_(volume.voxel_size().maxCoeff()),
        front_(window_front_base(volume.truncation(), volume.voxel_size().minCoeff())),
        back_(window_back_base(volume.voxel_size().minCoeff())),
        bound_by_bricks_(bound_by_bricks),
        out_(out) {
    if (hint != nullptr && hint->depth.width == out.width() && hint->depth.height == out.height()) {
      hint_ = hint->depth.data;
      hint_stride_ = static_cast<std::size_t>(hint->depth.stride);
      metres_per_unit_ = hint->metres_per_unit;
      hint_ranges_.build(hint_, hint_stride_, out.width(), out.height());
    }
    if (bound_by_bricks) ranges_.build(volume, bricks, K, R_, origin_, near_m, far_m);
  }

  const Volume& volume() const { return vol_; }
  const Eigen::Vector3f& grid_origin() const { return g0_; }
  const Eigen::Vector3f& origin() const { return origin_; }
  RaycastQ15Stats& stats() { return stats_; }

  // Sets up pixel (u, v)'s ray; kMiss when it misses the box or the depth range.
  void start(int u, int v, March& m) {
    m.u = u;
    m.v = v;
    m.state = March::kMiss;
    float lo = 0.0f, hi = 0.0f;
    if (bound_by_bricks_ && !ranges_.range(u, v, lo, hi)) {
      ++stats_.bounded_out;
      return;
    }
    float near_units = 0.0f, far_units = 0.0f;
    if (hint_ != nullptr) {
      std::uint16_t tile_near = 0, tile_far = 0;
      const bool tile_has_depth = hint_ranges_.range(u, v, tile_near, tile_far);
      const std::uint16_t units = hint_[static_cast<std::size_t>(v) * hint_stride_ + u];
      if (units == 0 && !tile_has_depth) {
        ++stats_.no_depth_in_tile;
        return;
      }
      near_units = units != 0 ? units : tile_near;
      far_units = units != 0 ? units : tile_far;
    }
    const RaySetUp<ScalarMath> r =
        set_up<ScalarMath>(static_cast<float>(u), row_direction(v), lo, hi, near_units, far_units);
    if (!r.marched) return;
    stats_.hinted += r.hinted ? 1 : 0;
    write(r, 0, m);
  }

  // start() for the pixels (u0 + i, v), i < count <= kLanes, of one tile row, at once: the same
  // set-up in vector lanes (set_up_group).
  void start_lanes(int u0, int v, int count, March* const* m) {
    for (int i = 0; i < count; ++i) {
      m[i]->u = u0 + i;
      m[i]->v = v;
      m[i]->state = March::kMiss;
    }
    RaySetUp<LaneMath> r;
    if (!set_up_group(u0, v, count, r)) return;
    for (int i = 0; i < count; ++i)
      if (r.marched[i]) write(r, i, *m[i]);
  }

  // The set-up of the pixels (u0 + i, v), i < count <= kLanes, of one tile row, in vector lanes
  // (the tiles of TileDepthRanges and TileHintRanges are at least 8 pixels wide, so u0 a
  // multiple of kLanes keeps them in one tile); false, and counted, when none of them can hit.
  // Lane i's ray is to be marched where r.marched[i]; its pixel is the caller's to write.
  bool set_up_group(int u0, int v, int count, RaySetUp<LaneMath>& r) {
    float lo = 0.0f, hi = 0.0f;
    if (bound_by_bricks_ && !ranges_.range(u0, v, lo, hi)) {
      stats_.bounded_out += count;
      return false;
    }
    LaneF u, near_units{}, far_units{};
    std::uint16_t tile_near = 0, tile_far = 0;
    if (hint_ != nullptr && !hint_ranges_.range(u0, v, tile_near, tile_far)) {
      stats_.no_depth_in_tile += count;  // nor has any of these pixels
      return false;
    }
    static_assert(kLanes == 4, "the lane constants below are written out for 4 lanes");
    if (count == kLanes) {  // the usual case: the row's depths as one vector
      u = static_cast<float>(u0) + LaneF{0.0f, 1.0f, 2.0f, 3.0f};
      if (hint_ != nullptr) {
        LaneU16 units;
        std::memcpy(&units, hint_ + static_cast<std::size_t>(v) * hint_stride_ + u0, sizeof(units));
        const LaneI measured = __builtin_convertvector(units, LaneI) != 0;
        const LaneF depth = __builtin_convertvector(units, LaneF);
        near_units = measured ? depth : static_cast<float>(tile_near);
        far_units = measured ? depth : static_cast<float>(tile_far);
      }
    } else {
      for (int i = 0; i < kLanes; ++i) {
        const int column = u0 + std::min(i, count - 1);
        u[i] = static_cast<float>(column);
        if (hint_ == nullptr) continue;
        const std::uint16_t units = hint_[static_cast<std::size_t>(v) * hint_stride_ + column];
        near_units[i] = units != 0 ? units : tile_near;
        far_units[i] = units != 0 ? units : tile_far;
      }
    }
    r = set_up<LaneMath>(u, row_direction(v), lo, hi, near_units, far_units);
    const LaneI hinted = r.hinted & (LaneI{0, 1, 2, 3} < count);
    stats_.hinted += static_cast<int>(-(hinted[0] + hinted[1] + hinted[2] + hinted[3]));  // masks are -1
    return true;
  }

  // Writes m's pixel's vertex: origin() + t_hit * dir where it hit (the NEON lanes form the
  // same in vectors), invalid otherwise; the normals come after the march, from the vertices.
  void finish(const March& m) {
    out_.vertices.at(m.u, m.v) = m.state == March::kHit ? Eigen::Vector3f(origin_ + m.t_hit * m.dir) : invalid_point();
  }

 private:
  // The y of the camera ray through row v (at depth 1).
  float row_direction(int v) const { return (static_cast<float>(v) - K_.cy) / K_.fy; }

  // The ray through column(s) u of the row whose ray has y = ray_y: direction, interval clipped
  // to the tile's depth range [lo, hi] and the box, slopes in grid units, and the hint window
  // from a depth of near_units to one of far_units, in hint units (0: no window).
  template <class Math>
  RaySetUp<Math> set_up(typename Math::F u, float ray_y, float lo, float hi, typename Math::F near_units,
                        typename Math::F far_units) const {
    using F = typename Math::F;
    constexpr float kTinySlope = 1e-20f;
    RaySetUp<Math> r;
    const F ray_x = (u - K_.cx) / K_.fx;
    const F ray_length_per_depth = Math::sqrt(ray_x * ray_x + ray_y * ray_y + 1.0f);
    F t_min = near_m_ * ray_length_per_depth;
    F t_max = far_m_ * ray_length_per_depth;
    if (bound_by_bricks_) {
      t_min = max_of<Math>(t_min, (lo - range_margin_) * ray_length_per_depth);
      t_max = min_of<Math>(t_max, (hi + range_margin_) * ray_length_per_depth);
    }
    const F cam[3] = {ray_x / ray_length_per_depth, ray_y / ray_length_per_depth, 1.0f / ray_length_per_depth};
    typename Math::M inside = Math::all();
    for (int axis = 0; axis < 3; ++axis) {
      r.dir[axis] = R_(axis, 0) * cam[0] + R_(axis, 1) * cam[1] + R_(axis, 2) * cam[2];
      // Clipped to the box as raycast() clips: an axis the ray does not move along must hold the
      // origin inside the box.
      const typename Math::M parallel = Math::abs(r.dir[axis]) < 1e-9f;
      if (origin_[axis] < 0.0f || origin_[axis] > box_[axis]) inside = Math::and_not(inside, parallel);
      const F a = (0.0f - origin_[axis]) / r.dir[axis], b = (box_[axis] - origin_[axis]) / r.dir[axis];
      const typename Math::M swap = a > b;
      t_min = Math::select(parallel, t_min, max_of<Math>(t_min, Math::select(swap, b, a)));
      t_max = Math::select(parallel, t_max, min_of<Math>(t_max, Math::select(swap, a, b)));
      // An axis the ray does not move along gets a tiny positive slope, so that its brick exit
      // is far ahead rather than 0 * inf.
      const F dg = r.dir[axis] * inv_h_[axis];
      r.dg[axis] = Math::select(Math::abs(dg) < kTinySlope, F{} + kTinySlope, dg);
      r.inv_dg[axis] = 1.0f / r.dg[axis];
    }
    r.marched = inside & (t_min < t_max);
    const F near_m = near_units * metres_per_unit_, far_m = far_units * metres_per_unit_;
    const F window_lo = max_of<Math>(t_min, (near_m - (front_ + window_noise(near_m))) * ray_length_per_depth);
    const F window_hi = min_of<Math>(t_max, (far_m + (back_ + window_noise(far_m))) * ray_length_per_depth);
    // With a window, a ray marches only the window: none left inside the interval, no march.
    const typename Math::M window = far_units != 0.0f, window_empty = Math::and_not(window, window_lo < window_hi);
    r.marched = Math::and_not(r.marched, window_empty);
    r.hinted = r.marched & window;
    r.t0 = Math::select(r.hinted, window_lo, t_min);
    r.t1 = Math::select(r.hinted, window_hi, t_max);
    return r;
  }

  // Lane i of r (0 for a scalar set-up) into m, which is then marched.
  template <class Math>
  void write(const RaySetUp<Math>& r, int i, March& m) {
    const auto lane = [i](const auto& x) {
      if constexpr (std::is_same_v<typename Math::F, float>) {
        (void)i;
        return x;
      } else {
        return x[i];
      }
    };
    m.dir = Eigen::Vector3f(lane(r.dir[0]), lane(r.dir[1]), lane(r.dir[2]));
    m.ray.g0 = g0_;
    m.ray.dg = Eigen::Vector3f(lane(r.dg[0]), lane(r.dg[1]), lane(r.dg[2]));
    m.ray.inv_dg = Eigen::Vector3f(lane(r.inv_dg[0]), lane(r.inv_dg[1]), lane(r.inv_dg[2]));
    restart(m, lane(r.t0), lane(r.t1));
  }

  const Volume vol_;
  const Intrinsics& K_;
  const Eigen::Matrix3f R_;
  const Eigen::Vector3f origin_, box_, inv_h_, g0_;
  const float near_m_, far_m_, range_margin_;  // margin: float rounding of box corners and ray positions
  const float front_, back_;                   // the hint window's reach without the sensor noise
  const bool bound_by_bricks_;
  SurfaceMaps& out_;
  const std::uint16_t* hint_ = nullptr;
  std::size_t hint_stride_ = 0;
  float metres_per_unit_ = 0.0f;
  TileDepthRanges ranges_;
  TileHintRanges hint_ranges_;
  RaycastQ15Stats stats_;
};

}  // namespace sf::pipe::raycast_q15_detail
