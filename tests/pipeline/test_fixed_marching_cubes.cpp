// extract_mesh_q15 against extract_mesh: same triangles (indices and winding), vertices and
// normals within float rounding, on fused models and on saturated and unobserved inputs.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "fixed_scene.hpp"
#include "pipeline/fixed/marching_cubes_q15.hpp"
#include "pipeline/marching_cubes.hpp"

namespace sf::pipe {
namespace {

// Vertex tolerance: the reference interpolates a / (a - b) on raw / 32767 floats, this kernel on
// the raw integers; both are float divisions of nearly the same numbers, so a vertex moves by a
// few float ulps of a voxel (1e-4 of a voxel is far above that and far below any use).
void expect_same_mesh(const Mesh& reference, const Mesh& fixed, float voxel_m, const std::string& what) {
  ASSERT_EQ(reference.triangles.size(), fixed.triangles.size()) << what;
  ASSERT_EQ(reference.vertices.size(), fixed.vertices.size()) << what;
  for (std::size_t t = 0; t < reference.triangles.size(); ++t)
    ASSERT_EQ(reference.triangles[t], fixed.triangles[t]) << what;
  for (std::size_t i = 0; i < reference.vertices.size(); ++i) {
    ASSERT_LT((reference.vertices[i] - fixed.vertices[i]).norm(), 1e-4f * voxel_m) << what << " vertex " << i;
    ASSERT_GT(reference.normals[i].dot(fixed.normals[i]), 0.99999f) << what << " normal " << i;
    ASSERT_NEAR(fixed.normals[i].norm(), 1.0f, 1e-5f) << what;
  }
}

TEST(FixedMarchingCubes, MatchesTheReferenceOnAFusedModel) {
  const testing::CornerModel model(96);
  TsdfVolume volume;
  model.fuse_float(volume, 4);
  Mesh reference, fixed;
  extract_mesh(volume, reference);
  extract_mesh_q15(volume, fixed);
  ASSERT_GT(reference.triangles.size(), 1000u);
  expect_same_mesh(reference, fixed, volume.voxel_size().x(), "corner model");
}

TEST(FixedMarchingCubes, MatchesTheReferenceOnSaturatedAndPartlyObservedVolumes) {
  // Every voxel +-32767 or in between, weights 0 in places: flat fields (normals from the edge
  // direction), unobserved corners, sign flips between the extremes. Sizes around the 8-voxel brick.
  for (int n : {7, 8, 9, 17}) {
    VolumeConfig config;
    config.resolution = Eigen::Vector3i(n, n + 1, n - 1);
    config.size_m = config.resolution.cast<float>() * 0.01f;
    TsdfVolume volume;
    volume.init(config);
    testing::Lcg rng(static_cast<std::uint32_t>(n));
    const std::int16_t values[] = {32767, -32767, 0, 1, -1, 12000, -12000};
    for (std::size_t i = 0; i < volume.voxel_count(); ++i) {
      volume.sdf_data()[i] = values[rng.below(7)];
      volume.weight_data()[i] = rng.below(5) == 0 ? 0 : 255;
    }
    Mesh reference, fixed;
    extract_mesh(volume, reference);
    extract_mesh_q15(volume, fixed);
    ASSERT_GT(reference.triangles.size(), 0u) << n;
    expect_same_mesh(reference, fixed, 0.01f, "random n " + std::to_string(n));
  }
}

TEST(FixedMarchingCubes, EmptyAndUnobservedVolumesGiveNoMesh) {
  VolumeConfig config;
  config.resolution = Eigen::Vector3i::Constant(24);
  TsdfVolume volume;
  volume.init(config);
  Mesh mesh;
  mesh.vertices.push_back(Eigen::Vector3f::Zero());  // cleared first
  extract_mesh_q15(volume, mesh);
  EXPECT_TRUE(mesh.vertices.empty());
  EXPECT_TRUE(mesh.triangles.empty());
  // Negative but unobserved: still nothing.
  for (std::size_t i = 0; i < volume.voxel_count(); ++i)
    volume.sdf_data()[i] = static_cast<std::int16_t>(i % 2 ? -100 : 100);
  extract_mesh_q15(volume, mesh);
  EXPECT_TRUE(mesh.triangles.empty());
}

}  // namespace
}  // namespace sf::pipe
