// raycast_q15 against the float raycast on the same volume (hits, vertex distance, normal angle)
// and every path against the scalar one.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "fixed_scene.hpp"
#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/fixed/integrate_q15.hpp"
#include "pipeline/fixed/raycast_q15.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/raycast.hpp"

namespace sf::pipe {
namespace {

using testing::CornerModel;
using testing::kMaxDepthM;
using testing::kMinDepthM;

struct Agreement {
  std::size_t both = 0, only_reference = 0, only_fixed = 0;
  std::vector<double> distance_mm, angle_deg;
  std::vector<double> smooth_angle_deg;  // where the reference's normals bend by under 5 degrees
  double hit_share() const {
    const std::size_t any = both + only_reference + only_fixed;
    return any == 0 ? 1.0 : static_cast<double>(both) / static_cast<double>(any);
  }
};

// Whether pixel (u, v) and the four pixels two away from it hit in the reference: the hits the
// fixed raycast keeps (its normals come from those four vertices); with `flat`, also their
// normals within 5 degrees of (u, v)'s (a smooth surface, not a crease).
bool neighbours_hit(const SurfaceMaps& reference, int u, int v, bool flat) {
  constexpr int kSpacing = 2;
  if (u < kSpacing || v < kSpacing || u + kSpacing >= reference.width() || v + kSpacing >= reference.height())
    return false;
  const Eigen::Vector3f& n = reference.normals.at(u, v);
  if (!is_valid(n)) return false;
  for (const auto& [du, dv] :
       {std::pair{-kSpacing, 0}, std::pair{kSpacing, 0}, std::pair{0, -kSpacing}, std::pair{0, kSpacing}}) {
    const Eigen::Vector3f& m = reference.normals.at(u + du, v + dv);
    if (!is_valid(m) || (flat && n.dot(m) < std::cos(5.0f * static_cast<float>(M_PI) / 180.0f))) return false;
  }
  return true;
}

void compare(const SurfaceMaps& reference, const SurfaceMaps& fixed, Agreement& a) {
  for (int v = 0; v < reference.height(); ++v)
    for (int u = 0; u < reference.width(); ++u) {
      // r: the reference hits; kept: it does so where the fixed raycast can keep a hit.
      const bool r = is_valid(reference.vertices.at(u, v)), kept = neighbours_hit(reference, u, v, false);
      const bool f = is_valid(fixed.vertices.at(u, v));
      ASSERT_EQ(f, is_valid(fixed.normals.at(u, v)));
      if (r && f) {
        ++a.both;
        a.distance_mm.push_back(1000.0 * (reference.vertices.at(u, v) - fixed.vertices.at(u, v)).norm());
        const double c =
            std::clamp(static_cast<double>(reference.normals.at(u, v).dot(fixed.normals.at(u, v))), -1.0, 1.0);
        a.angle_deg.push_back(std::acos(c) * 180.0 / M_PI);
        if (neighbours_hit(reference, u, v, true)) a.smooth_angle_deg.push_back(a.angle_deg.back());
        EXPECT_NEAR(fixed.normals.at(u, v).norm(), 1.0f, 1e-5f);
      } else if (kept) {
        ++a.only_reference;
      } else if (f && !r) {
        ++a.only_fixed;
      }
    }
}

// Gates, from what the kernel promises: hits in both for 99 % of the pixels either hits (the
// reference's counted where it also hits two pixels away on all four sides, as the fixed
// raycast needs to keep a hit); the median vertex within 1 mm and the 99th percentile within
// half a voxel (a sample after a skip sits elsewhere along the ray; the linear refinement then
// lands within a fraction of a voxel); normals within 2 degrees at the median, and on smooth
// surfaces within 10 at the 99th percentile (from the vertices two pixels apart against the
// reference's central differences of the field; at a crease the two differ by design).
void expect_close(const Agreement& a, double voxel_mm, const std::string& what) {
  ASSERT_GT(a.both, 1000u) << what;
  const double median = testing::percentile(a.distance_mm, 0.5), p99 = testing::percentile(a.distance_mm, 0.99);
  ASSERT_GT(a.smooth_angle_deg.size(), a.both / 2) << what;
  const double angle_median = testing::percentile(a.angle_deg, 0.5);
  const double angle_p99 = testing::percentile(a.smooth_angle_deg, 0.99);
  ::testing::Test::RecordProperty(what + "_hit_share", std::to_string(a.hit_share()));
  ::testing::Test::RecordProperty(what + "_median_mm", std::to_string(median));
  ::testing::Test::RecordProperty(what + "_p99_mm", std::to_string(p99));
  ::testing::Test::RecordProperty(what + "_angle_median_deg", std::to_string(angle_median));
  ::testing::Test::RecordProperty(what + "_smooth_angle_p99_deg", std::to_string(angle_p99));
  EXPECT_GT(a.hit_share(), 0.99) << what << ": both " << a.both << ", only float " << a.only_reference
                                 << ", only fixed " << a.only_fixed;
  EXPECT_LT(median, 1.0) << what;
  EXPECT_LT(p99, 0.5 * voxel_mm) << what;
  EXPECT_LT(angle_median, 2.0) << what;
  EXPECT_LT(angle_p99, 10.0) << what;
}

// The same pixels hit, at the same vertices and normals, bit for bit; how many hit (-1 and a
// test failure where they differ).
int identical_hits(const SurfaceMaps& a, const SurfaceMaps& b, const std::string& what) {
  int hits = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) {
    const bool valid = is_valid(a.vertices.data()[i]);
    hits += valid ? 1 : 0;
    const bool same =
        valid == is_valid(b.vertices.data()[i]) &&
        (!valid || (a.vertices.data()[i] == b.vertices.data()[i] && a.normals.data()[i] == b.normals.data()[i]));
    if (!same) {
      ADD_FAILURE() << what << ": pixel " << i << " differs";
      return -1;
    }
  }
  return hits;
}

// Every voxel observed, its SDF drawn from the extremes (+-32767, 32766, +-16384, +-1, 0), in
// runs along x so that rays also march through smooth stretches; the bricks rebuilt from it.
void fill_with_saturation_values(const CornerModel& model, TsdfVolume& volume, BrickGrid& bricks) {
  volume.init(model.config);
  testing::Lcg rng(4242);
  const std::int16_t values[] = {32767, -32767, 32766, 16384, -16384, 1, -1, 0};
  for (std::size_t i = 0; i < volume.voxel_count(); ++i) {
    volume.sdf_data()[i] = (i % 4 == 0 || rng.below(3) == 0) ? values[rng.below(8)] : volume.sdf_data()[i - 1];
    volume.weight_data()[i] = 1;
  }
  bricks.init(volume);
  bricks.rebuild(volume);
}

// The corner scene at 128^3, five views fused by the float integrate, bricks rebuilt from it.
struct FloatFused {
  CornerModel model{128};
  TsdfVolume volume;
  BrickGrid bricks;
  FloatFused() {
    model.fuse_float(volume, 5);
    bricks.init(volume);
    bricks.rebuild(volume);
  }
};

TEST(FixedRaycast, MatchesTheFloatRaycastOnTheSameVolume) {
  const FloatFused fused;
  const CornerModel& model = fused.model;
  const TsdfVolume& volume = fused.volume;
  const BrickGrid& bricks = fused.bricks;
  SurfaceMaps reference, fixed;
  reference.init(model.K.width, model.K.height);
  fixed.init(model.K.width, model.K.height);
  Agreement a;
  const RaycastConfig config;
  for (int view : {0, 2, 4, 5}) {  // 5 was never integrated: a new pose
    const Pose T = model.T_volume_from_cam(view);
    raycast(volume, model.K, T, kMinDepthM, kMaxDepthM, config, reference);
    raycast_q15(volume, bricks, model.K, T, kMinDepthM, kMaxDepthM, config, fixed, SimdPath::scalar);
    compare(reference, fixed, a);
  }
  expect_close(a, 1000.0 * volume.voxel_size().x(), "float_model");
}

// Six views fused by tsdf_integrate_q15 (which keeps the bricks, as in the engine), each
// raycast by both kernels after its integration; hinted: with the view's depth as the hint, as
// the pipeline raycasts.
struct FusedViews {
  Agreement agreement;
  RaycastQ15Stats stats;
  double voxel_mm = 0;
};
FusedViews raycast_fused_views(bool hinted) {
  const CornerModel model(128);
  TsdfVolume volume;
  volume.init(model.config);
  BrickGrid bricks;
  bricks.init(volume);
  SurfaceMaps reference, fixed;
  reference.init(model.K.width, model.K.height);
  fixed.init(model.K.width, model.K.height);
  FusedViews out;
  out.voxel_mm = 1000.0 * volume.voxel_size().x();
  const RaycastConfig config;
  DepthImage mm;
  Image<float> m;
  for (int view = 0; view < 6; ++view) {
    model.render(view, mm, m);
    const Pose T = model.T_volume_from_cam(view);
    tsdf_integrate_q15(volume, bricks, mm.view(), model.K, T, kMinDepthM, kMaxDepthM, SimdPath::scalar);
    raycast(volume, model.K, T, kMinDepthM, kMaxDepthM, config, reference);
    const RayDepthHint hint{mm.view(), 0.001f};
    const RaycastQ15Stats stats = raycast_q15(volume, bricks, model.K, T, kMinDepthM, kMaxDepthM, config, fixed,
                                              SimdPath::scalar, hinted ? &hint : nullptr);
    out.stats.hinted += stats.hinted;
    out.stats.no_depth_in_tile += stats.no_depth_in_tile;
    compare(reference, fixed, out.agreement);
  }
  return out;
}

TEST(FixedRaycast, MatchesTheFloatRaycastOnAModelFusedByTheQ15Kernel) {
  const FusedViews views = raycast_fused_views(false);
  expect_close(views.agreement, views.voxel_mm, "q15_model");
  EXPECT_EQ(views.stats.hinted, 0);
}

TEST(FixedRaycast, WithTheFramesDepthAsHintStillMatchesTheFloatRaycast) {
  const FusedViews views = raycast_fused_views(true);
  expect_close(views.agreement, views.voxel_mm, "hinted");
  // The hint was used, and its windows held the surface: 99 % of the float raycast's hits are
  // found (expect_close).
  EXPECT_GT(views.stats.hinted, static_cast<int>(views.agreement.both / 2));
}

TEST(FixedRaycast, AHintWindowWithoutSurfaceIsAMiss) {
  // Every window lies in free space, well in front of the walls that the raycast without a hint
  // finds: every hinted ray misses.
  const FloatFused fused;
  const CornerModel& model = fused.model;
  const TsdfVolume& volume = fused.volume;
  const BrickGrid& bricks = fused.bricks;
  SurfaceMaps plain, hinted;
  plain.init(model.K.width, model.K.height);
  hinted.init(model.K.width, model.K.height);
  DepthImage mm;
  Image<float> m;
  model.render(2, mm, m);
  DepthImage near_mm(mm.width(), mm.height(), 0);
  for (std::size_t i = 0; i < mm.size(); ++i)  // well in front of the surface, past the near limit
    if (mm.data()[i] != 0)
      near_mm.data()[i] = static_cast<std::uint16_t>(std::max(1000.0f * kMinDepthM, 0.4f * mm.data()[i]));
  const Pose T = model.T_volume_from_cam(2);
  const RayDepthHint hint{near_mm.view(), 0.001f};
  // Without the tile depth bound, which would clip these windows away before any march.
  raycast_q15(volume, bricks, model.K, T, kMinDepthM, kMaxDepthM, RaycastConfig{}, plain, SimdPath::scalar, nullptr,
              false);
  const RaycastQ15Stats stats = raycast_q15(volume, bricks, model.K, T, kMinDepthM, kMaxDepthM, RaycastConfig{}, hinted,
                                            SimdPath::scalar, &hint, false);
  EXPECT_GT(stats.hinted, 1000);
  int plain_hits = 0, hinted_hits = 0;
  for (std::size_t i = 0; i < plain.vertices.size(); ++i) {
    plain_hits += is_valid(plain.vertices.data()[i]) ? 1 : 0;
    hinted_hits += is_valid(hinted.vertices.data()[i]) ? 1 : 0;
  }
  EXPECT_GT(plain_hits, 1000);
  EXPECT_EQ(hinted_hits, 0);
}

TEST(FixedRaycast, APixelWithoutDepthMarchesItsTilesDepthRangeOrNothing) {
  // Holes in the hint: single pixels and 3x3 blocks without depth inside tiles that have depth
  // hit the walls as the raycast without a hint does (within a fraction of a voxel: the window
  // starts elsewhere); an 8x8 tile without any depth is not marched.
  const FloatFused fused;
  const CornerModel& model = fused.model;
  const int w = model.K.width, h = model.K.height;
  ASSERT_GE(w, 32);
  ASSERT_GE(h, 32);
  DepthImage mm;
  Image<float> m;
  model.render(2, mm, m);
  for (int v = 8; v < 16; ++v)  // tile (1, 1)
    for (int u = 8; u < 16; ++u) mm.at(u, v) = 0;
  int holes = 0;
  for (int v = 16; v + 3 <= h; v += 8)
    for (int u = 16; u + 3 <= w; u += 8)
      if (mm.at(u, v) != 0) {
        ++holes;
        for (int dv = 0; dv < 3; ++dv)
          for (int du = 0; du < (v % 16 == 0 ? 3 : 1); ++du) mm.at(u + 1 + du, v + 1 + dv) = 0;
      }
  ASSERT_GT(holes, 20);
  const Pose T = model.T_volume_from_cam(2);
  SurfaceMaps plain, hinted;
  plain.init(w, h);
  hinted.init(w, h);
  raycast_q15(fused.volume, fused.bricks, model.K, T, kMinDepthM, kMaxDepthM, RaycastConfig{}, plain, SimdPath::scalar);
  const RayDepthHint hint{mm.view(), 0.001f};
  const RaycastQ15Stats stats = raycast_q15(fused.volume, fused.bricks, model.K, T, kMinDepthM, kMaxDepthM,
                                            RaycastConfig{}, hinted, SimdPath::scalar, &hint);
  EXPECT_EQ(stats.no_depth_in_tile, 64);
  for (int v = 8; v < 16; ++v)
    for (int u = 8; u < 16; ++u) ASSERT_FALSE(is_valid(hinted.vertices.at(u, v))) << u << "," << v;
  const double voxel_mm = 1000.0 * fused.volume.voxel_size().x();
  int hole_hits = 0, hole_misses = 0;
  for (int v = 16; v < h; ++v)
    for (int u = 16; u < w; ++u) {
      if (mm.at(u, v) != 0 || !is_valid(plain.vertices.at(u, v))) continue;
      if (!is_valid(hinted.vertices.at(u, v))) {
        ++hole_misses;
        continue;
      }
      EXPECT_LT(1000.0 * (plain.vertices.at(u, v) - hinted.vertices.at(u, v)).norm(), 0.5 * voxel_mm) << u << "," << v;
      ++hole_hits;
    }
  EXPECT_GT(hole_hits, 2 * holes);
  // A ray whose window starts elsewhere samples elsewhere, which can miss a crossing at the edge
  // of the observed surface, where the corner cells' weights decide (as for the tile bound).
  EXPECT_LE(hole_misses, hole_hits / 100) << hole_hits << " hits";
}

TEST(FixedRaycast, TheTileDepthBoundMovesHitsOnlyWithinTheMarchsStep) {
  // Rays start at their tile's depth bound instead of the near limit, so their samples sit
  // elsewhere: the same pixels hit, within a fraction of a voxel. Turned away from the walls,
  // every tile is empty and no ray is marched at all.
  const FloatFused fused;
  const CornerModel& model = fused.model;
  SurfaceMaps bounded, unbounded;
  bounded.init(model.K.width, model.K.height);
  unbounded.init(model.K.width, model.K.height);
  Agreement a;
  for (int view : {1, 3, 5}) {
    const Pose T = model.T_volume_from_cam(view);
    raycast_q15(fused.volume, fused.bricks, model.K, T, kMinDepthM, kMaxDepthM, RaycastConfig{}, unbounded,
                SimdPath::scalar, nullptr, false);
    const RaycastQ15Stats stats = raycast_q15(fused.volume, fused.bricks, model.K, T, kMinDepthM, kMaxDepthM,
                                              RaycastConfig{}, bounded, SimdPath::scalar);
    EXPECT_LT(stats.bounded_out, static_cast<int>(bounded.vertices.size()));
    compare(unbounded, bounded, a);
  }
  const double voxel_mm = 1000.0 * fused.volume.voxel_size().x();
  EXPECT_GT(a.both, 10000u);
  EXPECT_LE(a.only_reference + a.only_fixed, a.both / 1000)
      << "only unbounded " << a.only_reference << ", only bounded " << a.only_fixed;
  EXPECT_LT(testing::percentile(a.distance_mm, 0.99), 0.25 * voxel_mm);

  Pose away = model.T_volume_from_cam(0);
  away.linear() = away.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const RaycastQ15Stats stats = raycast_q15(fused.volume, fused.bricks, model.K, away, kMinDepthM, kMaxDepthM,
                                            RaycastConfig{}, bounded, SimdPath::scalar);
  EXPECT_EQ(stats.bounded_out, static_cast<int>(bounded.vertices.size()));
  for (std::size_t i = 0; i < bounded.vertices.size(); ++i) ASSERT_FALSE(is_valid(bounded.vertices.data()[i])) << i;
}

TEST(FixedRaycast, EmptyVolumeHitsNothing) {
  const CornerModel model(32);
  TsdfVolume volume;
  volume.init(model.config);
  BrickGrid bricks;
  bricks.init(volume);
  SurfaceMaps maps;
  maps.init(model.K.width, model.K.height);
  maps.vertices.fill(Eigen::Vector3f::Zero());
  raycast_q15(volume, bricks, model.K, model.T_volume_from_cam(0), kMinDepthM, kMaxDepthM, RaycastConfig{}, maps,
              SimdPath::scalar);
  for (std::size_t i = 0; i < maps.vertices.size(); ++i) {
    ASSERT_FALSE(is_valid(maps.vertices.data()[i]));
    ASSERT_FALSE(is_valid(maps.normals.data()[i]));
  }
}

TEST(FixedRaycast, SaturatedVolumeOfFreeSpaceHitsNothingAndASignFlipIsFound) {
  // Every voxel observed at +32767 (max weight): all bricks skippable, no hit. Then a slab of
  // -32767 at a known depth: the hit sits at the mid-point between the last + and first - voxel.
  const CornerModel model(64);
  TsdfVolume volume;
  volume.init(model.config);
  for (std::size_t i = 0; i < volume.voxel_count(); ++i) volume.weight_data()[i] = 255;
  BrickGrid bricks;
  bricks.init(volume);
  bricks.rebuild(volume);
  SurfaceMaps maps;
  maps.init(model.K.width, model.K.height);
  const Pose T = model.T_volume_from_cam(0);
  raycast_q15(volume, bricks, model.K, T, kMinDepthM, kMaxDepthM, RaycastConfig{}, maps, SimdPath::scalar);
  for (std::size_t i = 0; i < maps.vertices.size(); ++i) ASSERT_FALSE(is_valid(maps.vertices.data()[i]));
  const int slab = 40;  // voxels at z >= 40 inside; the surface is at z = 39.5 + 0.5 in voxel centres
  for (int z = slab; z < 64; ++z)
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) volume.sdf_raw(x, y, z) = -32767;
  bricks.rebuild(volume);
  raycast_q15(volume, bricks, model.K, T, kMinDepthM, kMaxDepthM, RaycastConfig{}, maps, SimdPath::scalar);
  const float surface_z =
      (static_cast<float>(slab) - 0.5f + 0.5f) * volume.voxel_size().z();  // between centres 39 and 40
  const Eigen::Vector3f& centre = maps.vertices.at(model.K.width / 2, model.K.height / 2);
  ASSERT_TRUE(is_valid(centre));
  EXPECT_NEAR(centre.z(), surface_z, 1e-3f);
  EXPECT_LT(maps.normals.at(model.K.width / 2, model.K.height / 2).z(), -0.99f);  // faces the camera
}

TEST(FixedRaycast, NormalsComeFromTheVerticesTwoPixelsApartAndAVertexWithoutOneIsDropped) {
  // A normal is (down - up) x (right - left) of the vertices two pixels away, normalised; a hit
  // without all four of them (the image border, the edge of a hole) is no hit. Checked where the
  // four are still valid in the output (a neighbour may itself have been dropped after the
  // normals were formed); the image's 2-pixel border holds no hit.
  const FloatFused fused;
  const CornerModel& model = fused.model;
  SurfaceMaps maps;
  maps.init(model.K.width, model.K.height);
  raycast_q15(fused.volume, fused.bricks, model.K, model.T_volume_from_cam(2), kMinDepthM, kMaxDepthM, RaycastConfig{},
              maps, SimdPath::scalar);
  const int w = model.K.width, h = model.K.height;
  int checked = 0;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const bool valid = is_valid(maps.vertices.at(u, v));
      ASSERT_EQ(valid, is_valid(maps.normals.at(u, v))) << u << "," << v;
      if (u < 2 || v < 2 || u + 2 >= w || v + 2 >= h) {
        ASSERT_FALSE(valid) << u << "," << v;
        continue;
      }
      if (!valid) continue;
      const Eigen::Vector3f &left = maps.vertices.at(u - 2, v), &right = maps.vertices.at(u + 2, v);
      const Eigen::Vector3f &up = maps.vertices.at(u, v - 2), &down = maps.vertices.at(u, v + 2);
      if (!is_valid(left) || !is_valid(right) || !is_valid(up) || !is_valid(down)) continue;
      const Eigen::Vector3f expected = (down - up).cross(right - left).normalized();
      ASSERT_LT((maps.normals.at(u, v) - expected).norm(), 1e-5f) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, w * h / 2);
}

class FixedRaycastPath : public ::testing::TestWithParam<SimdPath> {};

// One view raycast by the scalar path and by `path`.
struct PathPair {
  SurfaceMaps scalar, simd;
  RaycastQ15Stats scalar_stats, simd_stats;
};
PathPair raycast_scalar_and(SimdPath path, const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K,
                            const Pose& T, const RayDepthHint* hint = nullptr) {
  PathPair out;
  out.scalar.init(K.width, K.height);
  out.simd.init(K.width, K.height);
  out.scalar_stats =
      raycast_q15(volume, bricks, K, T, kMinDepthM, kMaxDepthM, RaycastConfig{}, out.scalar, SimdPath::scalar, hint);
  out.simd_stats = raycast_q15(volume, bricks, K, T, kMinDepthM, kMaxDepthM, RaycastConfig{}, out.simd, path, hint);
  return out;
}

TEST_P(FixedRaycastPath, MatchesScalarAtImageWidthsAroundTheVectorWidth) {
  const SimdPath path = GetParam();
  if (!simd_path_available(path)) GTEST_SKIP() << to_string(path) << " is not available on this CPU or build";
  const CornerModel model(64);
  TsdfVolume volume;
  model.fuse_float(volume, 3);
  BrickGrid bricks;
  bricks.init(volume);
  bricks.rebuild(volume);
  // The rays are set up 4 pixels at a time and the normals formed 4 at a time inside the 2-pixel
  // border: widths around both. Images narrower than 7 pixels may keep no hit at all.
  for (int width : {3, 4, 5, 7, 8, 9, 11, 12, 13}) {
    Intrinsics K = testing::test_intrinsics(width, 10);
    K.fx = K.fy = 60.0f;
    const int min_hits = width >= 7 ? 1 : 0;
    const PathPair maps = raycast_scalar_and(path, volume, bricks, K, model.T_volume_from_cam(1));
    EXPECT_GE(identical_hits(maps.scalar, maps.simd, "width " + std::to_string(width)), min_hits);
    // With a depth hint, so that a group narrower than the vector reads its hints lane by lane
    // and the others as one vector: the hits' mean depth give or take 2 mm at every pixel but
    // every third (those take their tile's window, from its nearest to its farthest hint).
    double depth_sum = 0.0;
    int depths = 0;
    const Pose cam_from_volume = model.T_volume_from_cam(1).inverse();
    for (std::size_t i = 0; i < maps.scalar.vertices.size(); ++i) {
      const Eigen::Vector3f& p = maps.scalar.vertices.data()[i];
      if (!is_valid(p)) continue;
      depth_sum += (cam_from_volume * p.cast<double>()).z();
      ++depths;
    }
    if (depths > 0) {
      DepthImage hint_mm(width, K.height, 0);
      for (int i = 0; i < width * K.height; ++i)
        if (i % 3 != 0)
          hint_mm.data()[i] = static_cast<std::uint16_t>(std::lround(1000.0 * depth_sum / depths) + (i % 5 - 2));
      const RayDepthHint hint{hint_mm.view(), 0.001f};
      const PathPair hinted = raycast_scalar_and(path, volume, bricks, K, model.T_volume_from_cam(1), &hint);
      EXPECT_GE(identical_hits(hinted.scalar, hinted.simd, "hinted, width " + std::to_string(width)), 1);
      EXPECT_EQ(hinted.simd_stats.hinted, hinted.scalar_stats.hinted);
      EXPECT_EQ(hinted.scalar_stats.hinted, width * K.height);  // every pixel, a hint or its tile's
    }
    // An axis-aligned camera whose column 2 and row 3 rays have no x or y slope at all (the
    // rays parallel to a box face).
    K.cx = 2.0f;
    K.cy = 3.0f;
    Pose axis_aligned = Pose::Identity();
    axis_aligned.translation() = Eigen::Vector3d(1.28, 1.28, 0.2);
    const PathPair aligned = raycast_scalar_and(path, volume, bricks, K, axis_aligned);
    EXPECT_GE(identical_hits(aligned.scalar, aligned.simd, "axis-aligned, width " + std::to_string(width)), min_hits);
  }
}

TEST_P(FixedRaycastPath, MatchesScalarOnSaturationValues) {
  // Every voxel observed, its SDF drawn from the extremes (+-32767, 32766, +-16384, +-1, 0): sign
  // changes everywhere, and interpolation between the largest differences the int16 holds.
  const SimdPath path = GetParam();
  if (!simd_path_available(path)) GTEST_SKIP() << to_string(path) << " is not available on this CPU or build";
  const CornerModel model(48);
  TsdfVolume volume;
  BrickGrid bricks;
  fill_with_saturation_values(model, volume, bricks);
  const PathPair maps = raycast_scalar_and(path, volume, bricks, model.K, model.T_volume_from_cam(2));
  EXPECT_GT(identical_hits(maps.scalar, maps.simd, "saturation values"),
            static_cast<int>(maps.scalar.vertices.size()) / 2);
}

TEST_P(FixedRaycastPath, MatchesScalarWithHintsHolesAndUnobservedCorners) {
  // Views fused by tsdf_integrate_q15, raycast with the view's depth as the hint, as the
  // pipeline does; a quarter of the hint pixels are moved well in front of the surface, so those
  // rays miss, some have no depth (their tile's window) and one 8x8 tile none at all; the
  // weights of scattered voxels are zeroed after integration, so samples meet unobserved corners
  // inside the band. The same pixels, vertices, normals and counts.
  const SimdPath path = GetParam();
  if (!simd_path_available(path)) GTEST_SKIP() << to_string(path) << " is not available on this CPU or build";
  const CornerModel model(96);
  TsdfVolume volume;
  volume.init(model.config);
  BrickGrid bricks;
  bricks.init(volume);
  DepthImage mm;
  Image<float> m;
  for (int view = 0; view < 3; ++view) {
    model.render(view, mm, m);
    tsdf_integrate_q15(volume, bricks, mm.view(), model.K, model.T_volume_from_cam(view), kMinDepthM, kMaxDepthM,
                       SimdPath::scalar);
  }
  testing::Lcg rng(77);
  for (std::size_t i = 0; i < volume.voxel_count(); ++i)
    if (rng.below(64) == 0) volume.weight_data()[i] = 0;
  bricks.rebuild(volume);
  for (std::size_t i = 0; i < mm.size(); ++i) {
    if (mm.data()[i] != 0 && i % 4 == 0) mm.data()[i] = static_cast<std::uint16_t>(0.6f * mm.data()[i]);
    if (i % 7 == 1) mm.data()[i] = 0;
  }
  for (int v = 16; v < 24; ++v)
    for (int u = 8; u < 16; ++u) mm.at(u, v) = 0;
  const RayDepthHint hint{mm.view(), 0.001f};
  const PathPair maps = raycast_scalar_and(path, volume, bricks, model.K, model.T_volume_from_cam(2), &hint);
  // The moved hints leave gaps, and the gaps' neighbours lose their normals.
  EXPECT_GT(identical_hits(maps.scalar, maps.simd, "hinted, unobserved corners"),
            static_cast<int>(maps.scalar.vertices.size()) / 8);
  const RaycastQ15Stats& want = maps.scalar_stats;
  const RaycastQ15Stats& got = maps.simd_stats;
  EXPECT_GT(want.hinted, static_cast<int>(maps.scalar.vertices.size()) / 2);
  EXPECT_GE(want.no_depth_in_tile, 64);
  EXPECT_EQ(got.hinted, want.hinted);
  EXPECT_EQ(got.no_depth_in_tile, want.no_depth_in_tile);
  EXPECT_EQ(got.bounded_out, want.bounded_out);
}

INSTANTIATE_TEST_SUITE_P(Paths, FixedRaycastPath, ::testing::Values(SimdPath::sse41, SimdPath::avx2, SimdPath::neon),
                         [](const ::testing::TestParamInfo<SimdPath>& p) { return std::string(to_string(p.param)); });

}  // namespace
}  // namespace sf::pipe
