// tsdf_integrate_q15's driver: brick culling, the row set-up and the path dispatch. Built without
// FP contraction (pipeline/CMakeLists.txt), as its SIMD bodies are, so that every path rounds alike.
#include "pipeline/fixed/integrate_q15.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "integrate_q15_depth_tiles.hpp"
#include "integrate_q15_row.hpp"

namespace sf::pipe {
namespace {

using fixed_detail::BrickRows;
using fixed_detail::DepthTiles;
using fixed_detail::IntegrateBrickFn;
using fixed_detail::IntegrateRowParams;

#if defined(__x86_64__) || defined(__i386__)
IntegrateBrickFn avx2_brick() { return &fixed_detail::integrate_brick_avx2; }
IntegrateBrickFn neon_brick() { return nullptr; }
#elif defined(__aarch64__)
IntegrateBrickFn avx2_brick() { return nullptr; }
IntegrateBrickFn neon_brick() { return &fixed_detail::integrate_brick_neon; }
#else
IntegrateBrickFn avx2_brick() { return nullptr; }
IntegrateBrickFn neon_brick() { return nullptr; }
#endif

// The brick body for path; scalar when the path has none here or this CPU lacks it.
IntegrateBrickFn brick_for(SimdPath path) {
  IntegrateBrickFn fn = nullptr;
  if (path == SimdPath::avx2 && simd_path_available(path)) fn = avx2_brick();
  if (path == SimdPath::neon && simd_path_available(path)) fn = neon_brick();
  return fn ? fn : &fixed_detail::integrate_brick_scalar;
}

// The five half-spaces a voxel must be in to be updated, as linear functions of its camera-frame
// position (x, y, z), positive inside: z > 0, the four image borders (with a pixel of margin, so
// rounding never culls a voxel the per-voxel test would take), and z below the far limit.
struct Frustum {
  Eigen::Matrix<float, 6, 3> a;
  Eigen::Matrix<float, 6, 1> b;
  Frustum(const Intrinsics& K, float z_far) {
    const float w = static_cast<float>(K.width), h = static_cast<float>(K.height);
    constexpr float kMargin = 1.0f;
    a.setZero();
    b.setZero();
    a.row(0) << 0, 0, 1;                              // z > 0
    a.row(1) << K.fx, 0, K.cx + 0.5f + kMargin;       // u > -0.5
    a.row(2) << -K.fx, 0, w - 0.5f + kMargin - K.cx;  // u < w - 0.5
    a.row(3) << 0, K.fy, K.cy + 0.5f + kMargin;       // v > -0.5
    a.row(4) << 0, -K.fy, h - 0.5f + kMargin - K.cy;  // v < h - 0.5
    a.row(5) << 0, 0, -1;                             // z < z_far
    b(5) = z_far;
  }
};

enum class BrickFate { unchanged, visit };

// Whether a brick (corners in the camera frame) can change. Unchanged when all corners are in
// front of the camera and either its nearest corner lies beyond the farthest depth under it plus
// the truncation (no voxel in the band or in front of a surface), or it is saturated free and its
// farthest corner lies a truncation and a voxel (float rounding) in front of the nearest depth
// under it: each voxel then takes +1 at full weight, which it holds already.
BrickFate brick_fate(const Eigen::Vector3f corners[8], bool saturated_free, const Intrinsics& K,
                     const DepthTiles& tiles, float truncation_m, float voxel_m, float metres_per_unit) {
  float u_min = 1e30f, u_max = -1e30f, v_min = 1e30f, v_max = -1e30f, z_min = 1e30f, z_max = -1e30f;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3f& c = corners[i];
    if (!(c.z() > 1e-3f)) return BrickFate::visit;  // reaches behind the camera: no bound from the image
    const float inv_z = 1.0f / c.z();
    const float u = c.x() * K.fx * inv_z + K.cx, v = c.y() * K.fy * inv_z + K.cy;
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
    z_min = std::min(z_min, c.z());
    z_max = std::max(z_max, c.z());
  }
  // A voxel inside takes the pixel nearest to its projection: one pixel of margin.
  const float limit = 1e6f;
  if (u_max < -limit || v_max < -limit || u_min > limit || v_min > limit) return BrickFate::visit;
  int far_unit = 0, near_unit = 0;
  tiles.range(static_cast<int>(std::floor(u_min)) - 1, static_cast<int>(std::floor(v_min)) - 1,
              static_cast<int>(std::ceil(u_max)) + 1, static_cast<int>(std::ceil(v_max)) + 1, far_unit, near_unit);
  if (far_unit == 0 || z_min > static_cast<float>(far_unit) * metres_per_unit + truncation_m)
    return BrickFate::unchanged;
  if (saturated_free && z_max + truncation_m + voxel_m <= static_cast<float>(near_unit) * metres_per_unit)
    return BrickFate::unchanged;
  return BrickFate::visit;
}

// The row bodies' per-frame constants that do not depend on the pose: depth, intrinsics, the
// SDF scale and the valid depth range in depth units.
IntegrateRowParams frame_row_params(const TsdfVolume& volume, ImageView<const std::uint16_t> depth,
                                    float metres_per_unit, const Intrinsics& K, float min_depth_m, float max_depth_m) {
  IntegrateRowParams p;
  p.depth = depth.data;
  p.stride = depth.stride;
  p.fx = K.fx;
  p.fy = K.fy;
  p.cx = K.cx;
  p.cy = K.cy;
  p.u_limit = static_cast<float>(depth.width) - 0.5f;
  p.v_limit = static_cast<float>(depth.height) - 0.5f;
  p.truncation_m = volume.truncation();
  p.raw_per_m = static_cast<float>(Voxel::kMaxRaw) / volume.truncation();
  p.metres_per_unit = metres_per_unit;
  const float units_per_m = 1.0f / metres_per_unit;
  p.min_unit = std::max(1, static_cast<int>(std::ceil(min_depth_m * units_per_m - 1e-3f)));
  p.max_unit = std::min(65535, static_cast<int>(std::floor(max_depth_m * units_per_m + 1e-3f)));
  p.max_weight = volume.config().max_weight;
  return p;
}

// One frame's pass over the bricks: the pose, the frustum's half-spaces in the volume frame and
// how far a super-brick, a brick and a row reach across them, and the bricks visited so far.
class BrickPass {
 public:
  static constexpr int kB = BrickGrid::kSize;
  static constexpr int kS = 1 << BrickGrid::kSuperShift;

  // far_unit: the frame's farthest valid depth. Fills p's per-voxel offsets along a row.
  BrickPass(TsdfVolume& volume, BrickGrid& bricks, const Intrinsics& K, const Pose& T_volume_from_cam,
            const DepthTiles& tiles, int far_unit, IntegrateBrickFn brick_fn, IntegrateRowParams& p)
      : volume_(volume), bricks_(bricks), K_(K), tiles_(tiles), brick_fn_(brick_fn), p_(p), h_(volume.voxel_size()) {
    const Pose T_cam_from_volume = T_volume_from_cam.inverse();
    R_ = T_cam_from_volume.linear().cast<float>();
    t_ = T_cam_from_volume.translation().cast<float>();
    const Eigen::Vector3f step_x = R_.col(0) * h_.x();
    edge_x_ = step_x;
    edge_y_ = R_.col(1) * h_.y();
    edge_z_ = R_.col(2) * h_.z();
    for (int i = 0; i < fixed_detail::kRowMax; ++i) {
      const Eigen::Vector3f o = step_x * static_cast<float>(i);
      p.lane_x[i] = o.x();
      p.lane_y[i] = o.y();
      p.lane_z[i] = o.z();
    }
    // Culling by linear functions f(p_cam) = a . p_cam + b over a box of voxel centres: the box's
    // largest value is f(centre) + sum |a . half-edge|; the box is out when that is negative.
    const Frustum frustum(K, static_cast<float>(far_unit) * p.metres_per_unit + volume.truncation());
    a_vol_ = frustum.a * R_;  // per volume-frame metre
    b_vol_ = frustum.a * t_ + frustum.b;
    const Eigen::Vector3f brick_half = h_ * (0.5f * static_cast<float>(kB - 1));
    brick_reach_ = a_vol_.cwiseAbs() * brick_half;
    row_half_ = 0.5f * static_cast<float>(kB - 1) * h_.x();
    row_reach_ = a_vol_.col(0).cwiseAbs() * row_half_;
    // The same test on each super-brick first, its reach a voxel wider than its voxel centres'
    // box (so that float rounding cannot cull a brick its own test keeps): the frustum holds a
    // small part of the volume, and a super-brick outside it skips 64 bricks' tests at once.
    const Eigen::Vector3f super_half = h_ * (0.5f * static_cast<float>(kS * kB - 1) + 1.0f);
    super_reach_ = a_vol_.cwiseAbs() * super_half;
  }

  // Visits every brick of every super-brick that the frustum touches.
  void visit_bricks() {
    const Eigen::Vector3i& dims = bricks_.dims();
    const Eigen::Vector3i& super_dims = bricks_.super_dims();
    for (int sz = 0; sz < super_dims.z(); ++sz)
      for (int sy = 0; sy < super_dims.y(); ++sy)
        for (int sx = 0; sx < super_dims.x(); ++sx) {
          if (super_brick_outside(sx, sy, sz)) continue;
          for (int bz = sz * kS; bz < std::min((sz + 1) * kS, dims.z()); ++bz)
            for (int by = sy * kS; by < std::min((sy + 1) * kS, dims.y()); ++by)
              for (int bx = sx * kS; bx < std::min((sx + 1) * kS, dims.x()); ++bx) visit_brick(bx, by, bz);
        }
  }

  // The skip flags around the bricks the pass changed.
  void refresh_skip() {
    if (hi_.x() >= 0) bricks_.refresh_skip(lo_ - Eigen::Vector3i::Ones(), hi_);
  }

 private:
  bool super_brick_outside(int sx, int sy, int sz) const {
    const Eigen::Vector3f super_centre = (Eigen::Vector3i(sx, sy, sz).cast<float>() * static_cast<float>(kS * kB) +
                                          Eigen::Vector3f::Constant(0.5f * static_cast<float>(kS * kB)))
                                             .cwiseProduct(h_);
    return ((a_vol_ * super_centre + b_vol_ + super_reach_).array() < 0.0f).any();
  }

  // Full-brick extents for border bricks too: a larger box only culls less.
  bool brick_outside(const Eigen::Vector3i& v0) const {
    const Eigen::Vector3f centre = (v0.cast<float>() + Eigen::Vector3f::Constant(0.5f * kB)).cwiseProduct(h_);
    return ((a_vol_ * centre + b_vol_ + brick_reach_).array() < 0.0f).any();
  }

  // brick_fate of the brick with voxels v0 .. v1 - 1, whose first voxel is at lo_cam (camera frame).
  BrickFate fate(int bx, int by, int bz, const Eigen::Vector3i& v0, const Eigen::Vector3i& v1,
                 const Eigen::Vector3f& lo_cam) const {
    const Eigen::Vector3i span = v1 - v0 - Eigen::Vector3i::Ones();
    Eigen::Vector3f corners[8];
    for (int k = 0; k < 8; ++k)
      corners[k] = lo_cam + edge_x_ * static_cast<float>((k & 1) ? span.x() : 0) +
                   edge_y_ * static_cast<float>((k & 2) ? span.y() : 0) +
                   edge_z_ * static_cast<float>((k & 4) ? span.z() : 0);
    const bool saturated = bricks_.saturated_free(bricks_.index(bx, by, bz));
    return brick_fate(corners, saturated, K_, tiles_, volume_.truncation(), h_.minCoeff(), p_.metres_per_unit);
  }

  // The brick's rows for a row body. Row set-up by additions from the brick's first row (culling
  // value and camera-frame start), instead of a 6x3 and a 3x3 product per row.
  BrickRows rows_of(const Eigen::Vector3i& v0, const Eigen::Vector3i& v1, const Eigen::Vector3f& lo_cam) const {
    const Eigen::Vector3i& n = volume_.resolution();
    const Eigen::Vector3f c00 = volume_.voxel_center(v0.x(), v0.y(), v0.z());
    const Eigen::Matrix<float, 6, 1> f00 =
        a_vol_ * (c00 + Eigen::Vector3f(row_half_, 0.0f, 0.0f)) + b_vol_ + row_reach_;
    const Eigen::Matrix<float, 6, 1> df_y = a_vol_.col(1) * h_.y(), df_z = a_vol_.col(2) * h_.z();
    BrickRows rows;
    for (int i = 0; i < 3; ++i) {
      rows.start[i] = lo_cam[i];
      rows.edge_y[i] = edge_y_[i];
      rows.edge_z[i] = edge_z_[i];
    }
    for (int i = 0; i < 6; ++i) {
      rows.cull[i] = f00[i];
      rows.cull_y[i] = df_y[i];
      rows.cull_z[i] = df_z[i];
    }
    rows.count = v1.x() - v0.x();
    rows.rows_y = v1.y() - v0.y();
    rows.rows_z = v1.z() - v0.z();
    rows.stride_y = static_cast<std::ptrdiff_t>(n.x());
    rows.stride_z = static_cast<std::ptrdiff_t>(n.x()) * n.y();
    const std::size_t first = volume_.index(v0.x(), v0.y(), v0.z());
    rows.sdf = volume_.sdf_data() + first;
    rows.weight = volume_.weight_data() + first;
    return rows;
  }

  // One brick: culled, or integrated and its statistics refreshed.
  void visit_brick(int bx, int by, int bz) {
    const Eigen::Vector3i v0(bx * kB, by * kB, bz * kB);
    if (brick_outside(v0)) return;
    const Eigen::Vector3i v1 = (v0 + Eigen::Vector3i::Constant(kB)).cwiseMin(volume_.resolution());
    const Eigen::Vector3f lo_cam = R_ * volume_.voxel_center(v0.x(), v0.y(), v0.z()) + t_;
    if (fate(bx, by, bz, v0, v1, lo_cam) == BrickFate::unchanged) return;
    const bool touched = brick_fn_(p_, rows_of(v0, v1, lo_cam));
    if (!touched) return;  // no row ran: the brick and its skip flags are unchanged
    bricks_.set_brick(bx, by, bz, BrickGrid::scan_brick(volume_, bx, by, bz));
    lo_ = lo_.cwiseMin(Eigen::Vector3i(bx, by, bz));
    hi_ = hi_.cwiseMax(Eigen::Vector3i(bx, by, bz));
  }

  TsdfVolume& volume_;
  BrickGrid& bricks_;
  const Intrinsics& K_;
  const DepthTiles& tiles_;
  const IntegrateBrickFn brick_fn_;
  const IntegrateRowParams& p_;
  const Eigen::Vector3f h_;
  Eigen::Matrix3f R_;  // camera from volume
  Eigen::Vector3f t_;
  Eigen::Vector3f edge_x_, edge_y_, edge_z_;  // a voxel step along each volume axis, camera frame
  Eigen::Matrix<float, 6, 3> a_vol_;
  Eigen::Matrix<float, 6, 1> b_vol_;
  Eigen::Matrix<float, 6, 1> brick_reach_, row_reach_, super_reach_;
  float row_half_ = 0.0f;
  Eigen::Vector3i lo_ = bricks_.dims(), hi_ = Eigen::Vector3i::Constant(-1);  // bricks changed
};

}  // namespace

void tsdf_integrate_q15(TsdfVolume& volume, BrickGrid& bricks, ImageView<const std::uint16_t> depth_mm,
                        const Intrinsics& K, const Pose& T_volume_from_cam, float min_depth_m, float max_depth_m,
                        SimdPath path) {
  tsdf_integrate_q15(volume, bricks, depth_mm, 0.001f, K, T_volume_from_cam, min_depth_m, max_depth_m, path);
}

void tsdf_integrate_q15(TsdfVolume& volume, BrickGrid& bricks, ImageView<const std::uint16_t> depth,
                        float metres_per_unit, const Intrinsics& K, const Pose& T_volume_from_cam, float min_depth_m,
                        float max_depth_m, SimdPath path) {
  if (depth.empty() || bricks.brick_count() == 0 || !(metres_per_unit > 0.0f)) return;
  IntegrateRowParams p = frame_row_params(volume, depth, metres_per_unit, K, min_depth_m, max_depth_m);
  DepthTiles tiles;
  tiles.build(depth, p.min_unit, p.max_unit);
  const int far_unit = tiles.farthest();
  if (far_unit == 0) return;  // nothing measured: no voxel changes
  BrickPass pass(volume, bricks, K, T_volume_from_cam, tiles, far_unit, brick_for(path), p);
  pass.visit_bricks();
  pass.refresh_skip();
}

}  // namespace sf::pipe
