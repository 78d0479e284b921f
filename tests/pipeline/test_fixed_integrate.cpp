// tsdf_integrate_q15 against the float integrate (parity with a stated tolerance) and each SIMD
// path against the scalar one (bit for bit), at row lengths around the 8-voxel body.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fixed_scene.hpp"
#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/fixed/integrate_q15.hpp"
#include "pipeline/integrate.hpp"

namespace sf::pipe {
namespace {

using testing::CornerModel;
using testing::kMaxDepthM;
using testing::kMinDepthM;

const SimdPath kSimdPaths[] = {SimdPath::sse41, SimdPath::avx2, SimdPath::neon};

// Fuses views 0..views-1 with the q15 kernel.
void fuse_q15(const CornerModel& model, int views, SimdPath path, TsdfVolume& volume, BrickGrid& bricks) {
  volume.init(model.config);
  bricks.init(volume);
  DepthImage mm;
  Image<float> m;
  for (int i = 0; i < views; ++i) {
    model.render(i, mm, m);
    tsdf_integrate_q15(volume, bricks, mm.view(), model.K, model.T_volume_from_cam(i), kMinDepthM, kMaxDepthM, path);
  }
}

TEST(FixedIntegrate, MatchesTheFloatReferenceWithinFourRawUnitsExceptAtPixelBorders) {
  // Tolerance: each q15 update rounds the new sample once and each of its two Q15 products once
  // (<= 1.5 raw units from the exact average), where the float one rounds the fused value once;
  // voxel positions differ by float rounding (a row starts at its brick, not at x = 0). Five
  // views give differences of at most 4 units (1 unit = truncation / 32767 = 1.8 micrometres
  // here). A voxel whose projection lies within float rounding of a pixel border can take the
  // neighbouring pixel's depth in one path and not the other (then its SDF differs by the depth
  // step, or one path skips it and the weights differ): those are counted, below 0.1 %.
  const CornerModel model(96);
  TsdfVolume reference, fixed;
  BrickGrid bricks;
  model.fuse_float(reference, 5);
  fuse_q15(model, 5, SimdPath::scalar, fixed, bricks);
  std::size_t observed = 0, border = 0, within_one = 0;
  int worst = 0;
  for (std::size_t i = 0; i < reference.voxel_count(); ++i) {
    const int wr = reference.weight_data()[i], wf = fixed.weight_data()[i];
    if (wr == 0 && wf == 0) continue;
    ++observed;
    const int diff = std::abs(reference.sdf_data()[i] - fixed.sdf_data()[i]);
    if (wr != wf || diff > 4) {
      ++border;
      continue;
    }
    worst = std::max(worst, diff);
    within_one += diff <= 1 ? 1 : 0;
  }
  RecordProperty("observed_voxels", std::to_string(observed));
  RecordProperty("border_voxels", std::to_string(border));
  RecordProperty("within_one_unit", std::to_string(within_one));
  ASSERT_GT(observed, 10000u);
  EXPECT_LE(worst, 4);
  EXPECT_LT(static_cast<double>(border), 1e-3 * static_cast<double>(observed)) << border << " of " << observed;
  EXPECT_GT(static_cast<double>(within_one), 0.95 * static_cast<double>(observed));
}

TEST(FixedIntegrate, LeavesVoxelsOutsideTheFrustumAndFarBehindTheSurfaceAlone) {
  const CornerModel model(64);
  TsdfVolume volume;
  BrickGrid bricks;
  fuse_q15(model, 1, SimdPath::scalar, volume, bricks);
  // The scene's camera looks along +z from z = 0.2 m; the volume's first 0.2 m is behind it.
  const int behind = static_cast<int>(0.2f / volume.voxel_size().z()) - 1;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(volume.weight(x, y, behind), 0) << x << "," << y;
  // Beyond the back wall (scene z = 2, volume z = 2.2) plus the truncation nothing is touched.
  const int beyond = static_cast<int>((2.2f + 0.06f) / volume.voxel_size().z()) + 2;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(volume.weight(x, y, beyond), 0) << x << "," << y;
}

TEST(FixedIntegrate, KeepsTheBrickGridExactlyAsARebuildWouldMakeIt) {
  const CornerModel model(64);
  TsdfVolume volume;
  BrickGrid bricks, rebuilt;
  fuse_q15(model, 3, SimdPath::scalar, volume, bricks);
  rebuilt.init(volume);
  rebuilt.rebuild(volume);
  ASSERT_EQ(bricks.brick_count(), rebuilt.brick_count());
  std::size_t skippable = 0, observed = 0;
  for (std::size_t b = 0; b < bricks.brick_count(); ++b) {
    ASSERT_EQ(bricks.observed(b), rebuilt.observed(b)) << b;
    ASSERT_EQ(bricks.min_sdf_raw(b), rebuilt.min_sdf_raw(b)) << b;
    ASSERT_EQ(bricks.negative(b), rebuilt.negative(b)) << b;
    ASSERT_EQ(bricks.skippable(b), rebuilt.skippable(b)) << b;
    ASSERT_EQ(bricks.saturated_free(b), rebuilt.saturated_free(b)) << b;
    skippable += bricks.skippable(b) ? 1 : 0;
    observed += bricks.observed(b) ? 1 : 0;
  }
  EXPECT_GT(observed, 0u);
  EXPECT_GT(skippable, 0u);
  EXPECT_LT(skippable, bricks.brick_count());
}

// Clears every brick's saturated flag, so that tsdf_integrate_q15 visits all of them; returns
// how many were set.
std::size_t forget_saturation(const TsdfVolume& volume, BrickGrid& bricks) {
  std::size_t saturated = 0;
  const Eigen::Vector3i& dims = bricks.dims();
  for (int bz = 0; bz < dims.z(); ++bz)
    for (int by = 0; by < dims.y(); ++by)
      for (int bx = 0; bx < dims.x(); ++bx) {
        BrickGrid::BrickState state = BrickGrid::scan_brick(volume, bx, by, bz);
        saturated += state.saturated_free ? 1 : 0;
        state.saturated_free = false;
        bricks.set_brick(bx, by, bz, state);
      }
  return saturated;
}

TEST(FixedIntegrate, SkippingSaturatedFreeBricksChangesNoVoxel) {
  // max_weight 2: free space in front of the walls saturates after two views. A copy whose
  // saturated flags are cleared before every frame is visited in full; both must stay identical.
  // The later views see a flat board ever nearer (something moved into the free space), so that
  // saturated bricks just in front of it must be visited.
  CornerModel model(64);
  model.config.max_weight = 2;
  TsdfVolume skipping;
  BrickGrid skipping_bricks;
  fuse_q15(model, 4, SimdPath::scalar, skipping, skipping_bricks);
  TsdfVolume visiting = skipping;
  BrickGrid visiting_bricks = skipping_bricks;
  DepthImage mm;
  Image<float> m;
  for (int view = 4; view < 8; ++view) {
    ASSERT_GT(forget_saturation(visiting, visiting_bricks), 5u) << "the views must saturate free space";
    model.render(view, mm, m);
    for (int v = 0; v < mm.height(); ++v)
      for (int u = 0; u < mm.width(); ++u) mm.at(u, v) = static_cast<std::uint16_t>(1500 - 100 * view);
    for (auto* run : {&skipping, &visiting})
      tsdf_integrate_q15(*run, run == &skipping ? skipping_bricks : visiting_bricks, mm.view(), model.K,
                         model.T_volume_from_cam(view), kMinDepthM, kMaxDepthM, SimdPath::scalar);
  }
  for (std::size_t i = 0; i < skipping.voxel_count(); ++i) {
    ASSERT_EQ(skipping.sdf_data()[i], visiting.sdf_data()[i]) << i;
    ASSERT_EQ(skipping.weight_data()[i], visiting.weight_data()[i]) << i;
  }
  for (std::size_t b = 0; b < skipping_bricks.brick_count(); ++b) {
    ASSERT_EQ(skipping_bricks.min_sdf_raw(b), visiting_bricks.min_sdf_raw(b)) << b;
    ASSERT_EQ(skipping_bricks.negative(b), visiting_bricks.negative(b)) << b;
  }
}

TEST(FixedIntegrate, EmptyOrOutOfRangeDepthChangesNothing) {
  const CornerModel model(32);
  TsdfVolume volume;
  volume.init(model.config);
  BrickGrid bricks;
  bricks.init(volume);
  DepthImage depth(model.K.width, model.K.height, 0);
  for (std::uint16_t value : {std::uint16_t{0}, std::uint16_t{65535}, std::uint16_t{100}, std::uint16_t{4001}}) {
    depth.fill(value);
    tsdf_integrate_q15(volume, bricks, depth.view(), model.K, model.T_volume_from_cam(0), kMinDepthM, kMaxDepthM,
                       SimdPath::scalar);
    for (std::size_t i = 0; i < volume.voxel_count(); ++i) ASSERT_EQ(volume.weight_data()[i], 0) << value;
  }
}

// --- SIMD paths against the scalar path ---------------------------------------------------

// A volume of nx x 24 x 24 voxels of 5 cm around the ball and the back wall, preset with
// saturation values (sdf +-32767 and in between, weights 0, 1, max_weight - 1, max_weight, 255),
// and depth frames with holes (0), 65535, too-near and too-far samples.
struct SaturationCase {
  VolumeConfig config;
  TsdfVolume volume;
  BrickGrid bricks;
  testing::CornerScene scene;
  Intrinsics K;

  SaturationCase(int nx, int image_width, std::uint8_t max_weight) {
    config.resolution = {nx, 24, 24};
    config.size_m = {0.05f * static_cast<float>(nx), 1.2f, 1.2f};
    config.truncation_m = 0.12f;
    config.max_weight = max_weight;
    volume.init(config);
    bricks.init(volume);
    K = testing::test_intrinsics(image_width, image_width * 3 / 4);
    testing::Lcg rng(static_cast<std::uint32_t>(nx * 977 + image_width));
    const std::int16_t sdf_values[] = {32767, -32767, 0, 1, -1, 16384, -16384, 32766};
    const std::uint8_t weights[] = {0, 1, static_cast<std::uint8_t>(max_weight - 1), max_weight, 255, 0};
    for (std::size_t i = 0; i < volume.voxel_count(); ++i) {
      volume.sdf_data()[i] = sdf_values[rng.below(8)];
      volume.weight_data()[i] = weights[rng.below(6)];
    }
    bricks.rebuild(volume);
  }
  // The camera 0.9 m in front of the volume's near face, looking along +z through its middle.
  Pose pose(int frame) const {
    Pose T = testing::scene_view(frame);
    T.translation() += Eigen::Vector3d(0.5 * config.size_m.x(), 0.6, -0.9);
    return T;
  }
  void frame(int frame, DepthImage& depth) const {
    Image<float> exact;
    scene.render(testing::scene_view(frame), K, exact);
    depth.allocate(K.width, K.height);
    testing::Lcg rng(static_cast<std::uint32_t>(frame + 17));
    const std::uint16_t odd[] = {0, 65535, 299, 300, 4000, 4001, 1};
    for (int v = 0; v < K.height; ++v)
      for (int u = 0; u < K.width; ++u) {
        const int pick = rng.below(10);
        depth.at(u, v) = pick < 7 ? odd[pick] : static_cast<std::uint16_t>(std::lround(exact.at(u, v) * 1000.0f));
      }
  }
};

void expect_same_volume(const SaturationCase& a, const SaturationCase& b, const std::string& what) {
  for (std::size_t i = 0; i < a.volume.voxel_count(); ++i) {
    ASSERT_EQ(a.volume.sdf_data()[i], b.volume.sdf_data()[i]) << what << " voxel " << i;
    ASSERT_EQ(a.volume.weight_data()[i], b.volume.weight_data()[i]) << what << " voxel " << i;
  }
  for (std::size_t i = 0; i < a.bricks.brick_count(); ++i) {
    ASSERT_EQ(a.bricks.min_sdf_raw(i), b.bricks.min_sdf_raw(i)) << what << " brick " << i;
    ASSERT_EQ(a.bricks.negative(i), b.bricks.negative(i)) << what << " brick " << i;
    ASSERT_EQ(a.bricks.skippable(i), b.bricks.skippable(i)) << what << " brick " << i;
  }
}

// scan_brick (its SIMD rows on x86-64 and aarch64, scalar rows at a cut border) against the
// voxels themselves, on saturation values and on volumes saturated but for one voxel per brick.
TEST(FixedIntegrate, ScanBrickMatchesTheVoxelsOnSaturationInputs) {
  for (int nx : {7, 8, 9, 15, 16, 17}) {
    for (int pattern = 0; pattern < 3; ++pattern) {
      SaturationCase c(nx, 80, 64);
      TsdfVolume& volume = c.volume;
      if (pattern > 0) {  // all saturated; pattern 2 breaks one voxel in every other brick
        std::fill(volume.sdf_data(), volume.sdf_data() + volume.voxel_count(), std::int16_t{32767});
        std::fill(volume.weight_data(), volume.weight_data() + volume.voxel_count(), std::uint8_t{64});
      }
      const Eigen::Vector3i& dims = c.bricks.dims();
      const Eigen::Vector3i& n = volume.resolution();
      constexpr int kB = BrickGrid::kSize;
      int broken = 0;
      for (int bz = 0; bz < dims.z(); ++bz)
        for (int by = 0; by < dims.y(); ++by)
          for (int bx = 0; bx < dims.x(); ++bx) {
            if (pattern == 2 && (bx + by + bz) % 2 == 0) {
              const int x = std::min(bx * kB + (broken % kB), n.x() - 1), y = by * kB + 3, z = bz * kB + 5;
              const std::size_t i = volume.index(x, y, z);
              if (broken % 3 == 0) volume.weight_data()[i] = 63;
              if (broken % 3 == 1) volume.sdf_data()[i] = 32766;
              if (broken % 3 == 2) volume.sdf_data()[i] = -5;
              ++broken;
            }
          }
      for (int bz = 0; bz < dims.z(); ++bz)
        for (int by = 0; by < dims.y(); ++by)
          for (int bx = 0; bx < dims.x(); ++bx) {
            bool observed = false, negative = false, saturated = true;
            int lowest = 32767;
            for (int z = bz * kB; z < std::min(n.z(), (bz + 1) * kB); ++z)
              for (int y = by * kB; y < std::min(n.y(), (by + 1) * kB); ++y)
                for (int x = bx * kB; x < std::min(n.x(), (bx + 1) * kB); ++x) {
                  const int w = volume.weight(x, y, z), s = volume.sdf_raw(x, y, z);
                  observed = observed || w != 0;
                  if (w != 0) lowest = std::min(lowest, s);
                  negative = negative || (w != 0 && s <= 0);
                  saturated = saturated && w == 64 && s == 32767;
                }
            const BrickGrid::BrickState state = BrickGrid::scan_brick(volume, bx, by, bz);
            const std::string where = "nx " + std::to_string(nx) + " pattern " + std::to_string(pattern) + " brick " +
                                      std::to_string(bx) + "," + std::to_string(by) + "," + std::to_string(bz);
            ASSERT_EQ(state.observed, observed) << where;
            ASSERT_EQ(state.min_sdf_raw, lowest) << where;
            ASSERT_EQ((state.negative & BrickGrid::kWhole) != 0, negative) << where;
            ASSERT_EQ(state.saturated_free, saturated) << where;
          }
    }
  }
}

class FixedIntegratePath : public ::testing::TestWithParam<SimdPath> {};

TEST_P(FixedIntegratePath, MatchesScalarBitForBitAtRowLengthsAroundTheVectorWidth) {
  const SimdPath path = GetParam();
  if (!simd_path_available(path)) GTEST_SKIP() << to_string(path) << " is not available on this CPU or build";
  // The row bodies take 8 voxels (one brick row): rows of 7, 8 and 8 + 1, and 15, 16, 17.
  for (int nx : {7, 8, 9, 15, 16, 17}) {
    for (std::uint8_t max_weight : {std::uint8_t{64}, std::uint8_t{255}}) {
      SaturationCase scalar(nx, 80, max_weight), simd(nx, 80, max_weight);
      DepthImage depth;
      int changed = 0;
      for (int f = 0; f < 3; ++f) {
        scalar.frame(f, depth);
        tsdf_integrate_q15(scalar.volume, scalar.bricks, depth.view(), scalar.K, scalar.pose(f), kMinDepthM, kMaxDepthM,
                           SimdPath::scalar);
        tsdf_integrate_q15(simd.volume, simd.bricks, depth.view(), simd.K, simd.pose(f), kMinDepthM, kMaxDepthM, path);
      }
      SaturationCase untouched(nx, 80, max_weight);
      for (std::size_t i = 0; i < scalar.volume.voxel_count(); ++i)
        changed += scalar.volume.weight_data()[i] != untouched.volume.weight_data()[i] ||
                   scalar.volume.sdf_data()[i] != untouched.volume.sdf_data()[i];
      EXPECT_GT(changed, 50) << "nx " << nx << ": the frames must reach the volume";
      expect_same_volume(scalar, simd, std::string(to_string(path)) + " nx " + std::to_string(nx));
      for (std::size_t i = 0; i < simd.volume.voxel_count(); ++i) {
        ASSERT_GE(simd.volume.sdf_data()[i], -32767);
        ASSERT_LE(simd.volume.weight_data()[i], 255);
      }
    }
  }
}

TEST_P(FixedIntegratePath, MatchesScalarOnTheCornerModel) {
  const SimdPath path = GetParam();
  if (!simd_path_available(path)) GTEST_SKIP() << to_string(path) << " is not available on this CPU or build";
  const CornerModel model(48);
  TsdfVolume a, b;
  BrickGrid ba, bb;
  fuse_q15(model, 3, SimdPath::scalar, a, ba);
  fuse_q15(model, 3, path, b, bb);
  for (std::size_t i = 0; i < a.voxel_count(); ++i) {
    ASSERT_EQ(a.sdf_data()[i], b.sdf_data()[i]) << i;
    ASSERT_EQ(a.weight_data()[i], b.weight_data()[i]) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Paths, FixedIntegratePath, ::testing::ValuesIn(kSimdPaths),
                         [](const ::testing::TestParamInfo<SimdPath>& p) { return std::string(to_string(p.param)); });

}  // namespace
}  // namespace sf::pipe
