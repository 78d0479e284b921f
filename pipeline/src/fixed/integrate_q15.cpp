// tsdf_integrate_q15's driver: brick culling, the row set-up and the path dispatch. Built without
// FP contraction (pipeline/CMakeLists.txt), as its SIMD bodies are, so that every path rounds alike.
#include "pipeline/fixed/integrate_q15.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "integrate_q15_row.hpp"

namespace sf::pipe {
namespace {

using fixed_detail::BrickRows;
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
    a.row(0) << 0, 0, 1;                                    // z > 0
    a.row(1) << K.fx, 0, K.cx + 0.5f + kMargin;             // u > -0.5
    a.row(2) << -K.fx, 0, w - 0.5f + kMargin - K.cx;        // u < w - 0.5
    a.row(3) << 0, K.fy, K.cy + 0.5f + kMargin;             // v > -0.5
    a.row(4) << 0, -K.fy, h - 0.5f + kMargin - K.cy;        // v < h - 0.5
    a.row(5) << 0, 0, -1;                                   // z < z_far
    b(5) = z_far;
  }
};

// The farthest and the nearest valid depth (depth units) of each tile of pixels: a brick whose
// nearest corner is beyond the farthest depth under it plus the truncation, or that covers only
// tiles without depth, cannot change; nor can a saturated free brick whose farthest corner is a
// truncation in front of the nearest depth under it. Fixed capacity (no allocation): tiles grow
// (16, 32, ... px) until the image fits.
class DepthTiles {
 public:
  static constexpr int kMaxTiles = 4096;
  static constexpr std::uint16_t kNone = 0xFFFF;  // near_ of a tile without valid depth
  void build(ImageView<const std::uint16_t> depth_mm, int min_unit, int max_unit) {
    shift_ = 4;
    while (tiles_for(depth_mm.width, shift_) * tiles_for(depth_mm.height, shift_) > kMaxTiles) ++shift_;
    tw_ = tiles_for(depth_mm.width, shift_);
    th_ = tiles_for(depth_mm.height, shift_);
    std::fill(far_.begin(), far_.begin() + tw_ * th_, std::uint16_t{0});
    std::fill(near_.begin(), near_.begin() + tw_ * th_, kNone);
    if (max_unit < min_unit) return;  // no depth is valid
    // d - min_unit wraps past the span for d < min_unit, so one unsigned compare tests both
    // bounds (and min_unit >= 1 keeps out d = 0, no depth); the tile's loop is branch-free and the
    // compiler vectorises it.
    const auto low = static_cast<std::uint16_t>(min_unit);
    const auto span = static_cast<std::uint16_t>(max_unit - min_unit);
    const int tile = 1 << shift_;
    for (int v = 0; v < depth_mm.height; ++v) {
      const std::uint16_t* row = depth_mm.row(v);
      std::uint16_t* far = far_.data() + (v >> shift_) * tw_;
      std::uint16_t* near = near_.data() + (v >> shift_) * tw_;
      for (int t = 0; t < tw_; ++t) {
        const int u0 = t << shift_, count = std::min(tile, depth_mm.width - u0);
        std::uint16_t f = far[t], n = near[t];
        for (int k = 0; k < count; ++k) {
          const std::uint16_t d = row[u0 + k];
          const bool valid = static_cast<std::uint16_t>(d - low) <= span;
          f = std::max(f, valid ? d : std::uint16_t{0});
          n = std::min(n, valid ? d : kNone);
        }
        far[t] = f;
        near[t] = n;
      }
    }
  }
  // Farthest valid depth of the whole frame (0: none).
  int farthest() const { return *std::max_element(far_.begin(), far_.begin() + tw_ * th_); }
  // Farthest (0 if none) and nearest (kNone if none) depth over the tiles that pixels
  // [u0, u1] x [v0, v1] touch (clamped).
  void range(int u0, int v0, int u1, int v1, int& farthest, int& nearest) const {
    const int tu0 = std::max(0, u0) >> shift_, tu1 = std::min((tw_ << shift_) - 1, u1) >> shift_;
    const int tv0 = std::max(0, v0) >> shift_, tv1 = std::min((th_ << shift_) - 1, v1) >> shift_;
    farthest = 0;
    nearest = kNone;
    for (int tv = tv0; tv <= tv1; ++tv)
      for (int tu = tu0; tu <= tu1; ++tu) {
        const std::size_t i = static_cast<std::size_t>(tv * tw_ + tu);
        farthest = std::max<int>(farthest, far_[i]);
        nearest = std::min<int>(nearest, near_[i]);
      }
  }

 private:
  static int tiles_for(int pixels, int shift) { return (pixels + (1 << shift) - 1) >> shift; }
  std::array<std::uint16_t, kMaxTiles> far_{}, near_{};
  int shift_ = 4, tw_ = 0, th_ = 0;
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
  if (far_unit == 0 || z_min > static_cast<float>(far_unit) * metres_per_unit + truncation_m) return BrickFate::unchanged;
  if (saturated_free && z_max + truncation_m + voxel_m <= static_cast<float>(near_unit) * metres_per_unit)
    return BrickFate::unchanged;
  return BrickFate::visit;
}

}  // namespace

void tsdf_integrate_q15(TsdfVolume& volume, BrickGrid& bricks, ImageView<const std::uint16_t> depth_mm,
                        const Intrinsics& K, const Pose& T_volume_from_cam, float min_depth_m, float max_depth_m,
                        SimdPath path) {
  tsdf_integrate_q15(volume, bricks, depth_mm, 0.001f, K, T_volume_from_cam, min_depth_m, max_depth_m, path);
}

void tsdf_integrate_q15(TsdfVolume& volume, BrickGrid& bricks, ImageView<const std::uint16_t> depth_mm,
                        float metres_per_unit, const Intrinsics& K, const Pose& T_volume_from_cam, float min_depth_m,
                        float max_depth_m, SimdPath path) {
  if (depth_mm.empty() || bricks.brick_count() == 0 || !(metres_per_unit > 0.0f)) return;
  IntegrateRowParams p;
  p.depth = depth_mm.data;
  p.stride = depth_mm.stride;
  p.fx = K.fx;
  p.fy = K.fy;
  p.cx = K.cx;
  p.cy = K.cy;
  p.u_limit = static_cast<float>(depth_mm.width) - 0.5f;
  p.v_limit = static_cast<float>(depth_mm.height) - 0.5f;
  p.truncation_m = volume.truncation();
  p.raw_per_m = static_cast<float>(Voxel::kMaxRaw) / volume.truncation();
  p.metres_per_unit = metres_per_unit;
  const float units_per_m = 1.0f / metres_per_unit;
  p.min_unit = std::max(1, static_cast<int>(std::ceil(min_depth_m * units_per_m - 1e-3f)));
  p.max_unit = std::min(65535, static_cast<int>(std::floor(max_depth_m * units_per_m + 1e-3f)));
  p.max_weight = volume.config().max_weight;
  DepthTiles tiles;
  tiles.build(depth_mm, p.min_unit, p.max_unit);
  const int far_unit = tiles.farthest();
  if (far_unit == 0) return;  // nothing measured: no voxel changes

  const Pose T_cam_from_volume = T_volume_from_cam.inverse();
  const Eigen::Matrix3f R = T_cam_from_volume.linear().cast<float>();
  const Eigen::Vector3f t = T_cam_from_volume.translation().cast<float>();
  const Eigen::Vector3f& h = volume.voxel_size();
  const Eigen::Vector3f step_x = R.col(0) * h.x();
  const Eigen::Vector3f edge_x = step_x, edge_y = R.col(1) * h.y(), edge_z = R.col(2) * h.z();
  for (int i = 0; i < fixed_detail::kRowMax; ++i) {
    const Eigen::Vector3f o = step_x * static_cast<float>(i);
    p.lane_x[i] = o.x();
    p.lane_y[i] = o.y();
    p.lane_z[i] = o.z();
  }
  const IntegrateBrickFn brick_fn = brick_for(path);

  // Culling by linear functions f(p_cam) = a . p_cam + b over a box of voxel centres: the box's
  // largest value is f(centre) + sum |a . half-edge|; the box is out when that is negative.
  const Frustum frustum(K, static_cast<float>(far_unit) * metres_per_unit + volume.truncation());
  const Eigen::Matrix<float, 6, 3> a_vol = frustum.a * R;  // per volume-frame metre
  const Eigen::Matrix<float, 6, 1> b_vol = frustum.a * t + frustum.b;
  constexpr int kB = BrickGrid::kSize;
  const Eigen::Vector3f brick_half = h * (0.5f * static_cast<float>(kB - 1));
  const Eigen::Matrix<float, 6, 1> brick_reach = a_vol.cwiseAbs() * brick_half;
  const float row_half = 0.5f * static_cast<float>(kB - 1) * h.x();
  const Eigen::Matrix<float, 6, 1> row_reach = a_vol.col(0).cwiseAbs() * row_half;

  // The same test on each super-brick first, its reach a voxel wider than its voxel centres' box
  // (so that float rounding cannot cull a brick its own test keeps): the frustum holds a small
  // part of the volume, and a super-brick outside it skips 64 bricks' tests at once.
  constexpr int kS = 1 << BrickGrid::kSuperShift;
  const Eigen::Vector3f super_half = h * (0.5f * static_cast<float>(kS * kB - 1) + 1.0f);
  const Eigen::Matrix<float, 6, 1> super_reach = a_vol.cwiseAbs() * super_half;

  const Eigen::Vector3i& n = volume.resolution();
  const Eigen::Vector3i& dims = bricks.dims();
  const Eigen::Vector3i& super_dims = bricks.super_dims();
  std::int16_t* sdf = volume.sdf_data();
  std::uint8_t* weight = volume.weight_data();
  Eigen::Vector3i lo = dims, hi = Eigen::Vector3i::Constant(-1);
  // One brick: culled, or integrated and its statistics refreshed.
  const auto visit_brick = [&](int bx, int by, int bz) {
    const Eigen::Vector3i v0(bx * kB, by * kB, bz * kB);
    // Full-brick extents for border bricks too: a larger box only culls less.
    const Eigen::Vector3f centre = (v0.cast<float>() + Eigen::Vector3f::Constant(0.5f * kB)).cwiseProduct(h);
    if (((a_vol * centre + b_vol + brick_reach).array() < 0.0f).any()) return;
    const Eigen::Vector3i v1 = (v0 + Eigen::Vector3i::Constant(kB)).cwiseMin(n);
    const Eigen::Vector3f lo_cam = R * volume.voxel_center(v0.x(), v0.y(), v0.z()) + t;
    const Eigen::Vector3i span = v1 - v0 - Eigen::Vector3i::Ones();
    Eigen::Vector3f corners[8];
    for (int k = 0; k < 8; ++k)
      corners[k] = lo_cam + edge_x * static_cast<float>((k & 1) ? span.x() : 0) +
                   edge_y * static_cast<float>((k & 2) ? span.y() : 0) +
                   edge_z * static_cast<float>((k & 4) ? span.z() : 0);
    const bool saturated = bricks.saturated_free(bricks.index(bx, by, bz));
    if (brick_fate(corners, saturated, K, tiles, volume.truncation(), h.minCoeff(), p.metres_per_unit) ==
        BrickFate::unchanged)
      return;
    // Row setup by additions from the brick's first row (culling value and camera-frame
    // start), instead of a 6x3 and a 3x3 product per row.
    const Eigen::Vector3f c00 = volume.voxel_center(v0.x(), v0.y(), v0.z());
    const Eigen::Matrix<float, 6, 1> f00 =
        a_vol * (c00 + Eigen::Vector3f(row_half, 0.0f, 0.0f)) + b_vol + row_reach;
    const Eigen::Matrix<float, 6, 1> df_y = a_vol.col(1) * h.y(), df_z = a_vol.col(2) * h.z();
    BrickRows rows;
    for (int i = 0; i < 3; ++i) {
      rows.start[i] = lo_cam[i];
      rows.edge_y[i] = edge_y[i];
      rows.edge_z[i] = edge_z[i];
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
    const std::size_t first = volume.index(v0.x(), v0.y(), v0.z());
    rows.sdf = sdf + first;
    rows.weight = weight + first;
    const bool touched = brick_fn(p, rows);
    if (!touched) return;  // no row ran: the brick and its skip flags are unchanged
    bricks.set_brick(bx, by, bz, BrickGrid::scan_brick(volume, bx, by, bz));
    lo = lo.cwiseMin(Eigen::Vector3i(bx, by, bz));
    hi = hi.cwiseMax(Eigen::Vector3i(bx, by, bz));
  };
  for (int sz = 0; sz < super_dims.z(); ++sz)
    for (int sy = 0; sy < super_dims.y(); ++sy)
      for (int sx = 0; sx < super_dims.x(); ++sx) {
        const Eigen::Vector3f super_centre =
            (Eigen::Vector3i(sx, sy, sz).cast<float>() * static_cast<float>(kS * kB) +
             Eigen::Vector3f::Constant(0.5f * static_cast<float>(kS * kB)))
                .cwiseProduct(h);
        if (((a_vol * super_centre + b_vol + super_reach).array() < 0.0f).any()) continue;
        for (int bz = sz * kS; bz < std::min((sz + 1) * kS, dims.z()); ++bz)
          for (int by = sy * kS; by < std::min((sy + 1) * kS, dims.y()); ++by)
            for (int bx = sx * kS; bx < std::min((sx + 1) * kS, dims.x()); ++bx) visit_brick(bx, by, bz);
      }
  if (hi.x() >= 0) bricks.refresh_skip(lo - Eigen::Vector3i::Ones(), hi);
}

}  // namespace sf::pipe
