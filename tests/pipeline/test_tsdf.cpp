#include <gtest/gtest.h>

#include "analytic_scene.hpp"
#include "pipeline/integrate.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/raycast.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {
namespace {

// 64^3 voxels of 2 cm; the camera at the middle of the near face, looking along +z.
struct TsdfFixture {
  VolumeConfig config;
  TsdfVolume volume;
  Intrinsics K = testing::test_intrinsics(80, 60);
  Pose T_volume_from_cam = Pose::Identity();

  TsdfFixture() {
    config.resolution = {64, 64, 64};
    config.size_m = {1.28f, 1.28f, 1.28f};
    config.truncation_m = 0.06f;
    volume.init(config);
    T_volume_from_cam.translation() = Eigen::Vector3d(0.64, 0.64, 0.0);
  }
};

TEST(Voxel, EncodingRoundsAndClamps) {
  EXPECT_EQ(Voxel::from_tsdf(0.0f), 0);
  EXPECT_EQ(Voxel::from_tsdf(1.0f), 32767);
  EXPECT_EQ(Voxel::from_tsdf(-1.0f), -32767);
  EXPECT_EQ(Voxel::from_tsdf(7.5f), 32767);
  EXPECT_EQ(Voxel::from_tsdf(-7.5f), -32767);
  EXPECT_EQ(Voxel::from_tsdf(0.4f / 32767.0f), 0);  // below half a step rounds to 0
  EXPECT_EQ(Voxel::from_tsdf(0.6f / 32767.0f), 1);  // above half a step rounds up
  EXPECT_EQ(Voxel::from_tsdf(-0.6f / 32767.0f), -1);
  EXPECT_NEAR(Voxel::to_tsdf(Voxel::from_tsdf(0.123456f)), 0.123456f, 0.5f / 32767.0f);
}

TEST(Volume, StartsUnobservedAndReportsItsSize) {
  TsdfFixture f;
  EXPECT_EQ(f.volume.voxel_count(), 64u * 64u * 64u);
  EXPECT_EQ(f.volume.bytes(), 64u * 64u * 64u * 3u);
  EXPECT_EQ(f.volume.weight(10, 20, 30), 0);
  EXPECT_FLOAT_EQ(f.volume.tsdf(10, 20, 30), 1.0f);
  EXPECT_NEAR(f.volume.voxel_center(0, 0, 0).x(), 0.01f, 1e-6f);
}

TEST(Integrate, PlaneGivesTheSignedDistanceAlongTheAxis) {
  TsdfFixture f;
  const float plane_z = 0.7f;
  Image<float> depth(f.K.width, f.K.height, plane_z);
  integrate(f.volume, depth.view(), f.K, f.T_volume_from_cam);
  // Voxels on the optical axis: x = y = 31 or 32 straddle 0.64; take one next to it.
  int band = 0;
  for (int z = 15; z < 64; ++z) {  // nearer voxels project outside the small image
    const float voxel_z = f.volume.voxel_center(32, 32, z).z();
    const Eigen::Vector3f p_cam = f.volume.voxel_center(32, 32, z) - Eigen::Vector3f(0.64f, 0.64f, 0.0f);
    const float sdf_along_ray = (plane_z - voxel_z) * p_cam.norm() / p_cam.z();
    if (sdf_along_ray < -f.config.truncation_m) {
      EXPECT_EQ(f.volume.weight(32, 32, z), 0) << "behind the band at z=" << voxel_z;
      continue;
    }
    EXPECT_EQ(f.volume.weight(32, 32, z), 1);
    const float expected = std::min(1.0f, sdf_along_ray / f.config.truncation_m);
    EXPECT_NEAR(f.volume.tsdf(32, 32, z), expected, 1e-3f) << "z=" << voxel_z;
    if (std::abs(expected) < 1.0f) ++band;
  }
  EXPECT_GE(band, 5);  // the band is 2 * 6 cm wide, 2 cm voxels
}

TEST(Integrate, IsARunningAverageCappedAtMaxWeight) {
  TsdfFixture f;
  f.config.max_weight = 3;
  f.volume.init(f.config);
  Image<float> near_plane(f.K.width, f.K.height, 0.70f), far_plane(f.K.width, f.K.height, 0.72f);
  integrate(f.volume, near_plane.view(), f.K, f.T_volume_from_cam);
  integrate(f.volume, far_plane.view(), f.K, f.T_volume_from_cam);
  const int z = 35;  // centre at 0.71 m
  const Eigen::Vector3f p = f.volume.voxel_center(32, 32, z) - Eigen::Vector3f(0.64f, 0.64f, 0.0f);
  const float scale = p.norm() / p.z();
  const float expected = 0.5f * ((0.70f - p.z()) + (0.72f - p.z())) * scale / f.config.truncation_m;
  EXPECT_EQ(f.volume.weight(32, 32, z), 2);
  EXPECT_NEAR(f.volume.tsdf(32, 32, z), expected, 1e-3f);
  for (int i = 0; i < 5; ++i) integrate(f.volume, near_plane.view(), f.K, f.T_volume_from_cam);
  EXPECT_EQ(f.volume.weight(32, 32, z), 3);
}

TEST(Integrate, MissingDepthLeavesVoxelsUntouched) {
  TsdfFixture f;
  Image<float> depth(f.K.width, f.K.height, 0.0f);
  integrate(f.volume, depth.view(), f.K, f.T_volume_from_cam);
  for (std::size_t i = 0; i < f.volume.voxel_count(); ++i) ASSERT_EQ(f.volume.weight_data()[i], 0);
}

TEST(Raycast, FindsTheIntegratedPlaneWithin1mmAndItsNormal) {
  TsdfFixture f;
  const float plane_z = 0.7f;
  Image<float> depth(f.K.width, f.K.height, plane_z);
  integrate(f.volume, depth.view(), f.K, f.T_volume_from_cam);
  SurfaceMaps maps;
  maps.init(f.K.width, f.K.height);
  raycast(f.volume, f.K, f.T_volume_from_cam, 0.1f, 2.0f, RaycastConfig{}, maps);
  int hits = 0;
  for (int v = 10; v < 50; ++v)
    for (int u = 10; u < 70; ++u) {
      const Eigen::Vector3f& p = maps.vertices.at(u, v);
      ASSERT_TRUE(is_valid(p)) << u << "," << v;
      EXPECT_NEAR(p.z(), plane_z, 0.001f);
      EXPECT_GT(maps.normals.at(u, v).dot(Eigen::Vector3f(0, 0, -1)), 0.999f);
      ++hits;
    }
  EXPECT_EQ(hits, 40 * 60);
}

TEST(Raycast, RecoversTheAnalyticSceneFromTwoViews) {
  TsdfFixture f;
  testing::CornerScene scene;
  // The scene in camera terms; the volume holds it 0.64 m to the side.
  scene.planes[0].offset = -0.9;
  scene.planes[1].offset = -0.3;
  scene.planes[2].offset = -0.4;
  scene.ball_centre = {0.05, 0.05, 0.6};
  scene.ball_radius = 0.12;
  Image<float> depth;
  scene.render(Pose::Identity(), f.K, depth);
  integrate(f.volume, depth.view(), f.K, f.T_volume_from_cam);
  SurfaceMaps maps;
  maps.init(f.K.width, f.K.height);
  raycast(f.volume, f.K, f.T_volume_from_cam, 0.1f, 2.0f, RaycastConfig{}, maps);
  int compared = 0;
  double sum_abs = 0;
  for (int v = 0; v < f.K.height; ++v)
    for (int u = 0; u < f.K.width; ++u) {
      const Eigen::Vector3f& p = maps.vertices.at(u, v);
      if (!is_valid(p) || !(depth.at(u, v) > 0)) continue;
      sum_abs += std::abs(p.z() - depth.at(u, v));
      ++compared;
    }
  ASSERT_GT(compared, f.K.width * f.K.height * 8 / 10);  // not the image border or silhouettes
  EXPECT_LT(sum_abs / compared, 0.004);                  // a fraction of a 2 cm voxel
}

}  // namespace
}  // namespace sf::pipe
