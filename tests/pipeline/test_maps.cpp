#include <gtest/gtest.h>

#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/types/image.hpp"

namespace sf::pipe {
namespace {

// A tilted plane n . p = d, rendered exactly into a depth image.
struct TiltedPlane {
  Eigen::Vector3f normal = Eigen::Vector3f(0.2f, -0.3f, -1.0f).normalized();
  float offset = -1.2f;
  float depth_at(const Intrinsics& K, int u, int v) const {
    const Eigen::Vector3f ray((static_cast<float>(u) - K.cx) / K.fx, (static_cast<float>(v) - K.cy) / K.fy, 1.0f);
    return offset / normal.dot(ray);
  }
};

const Intrinsics kK{80.0f, 80.0f, 31.5f, 23.5f, 64, 48};

TEST(VertexMap, BackProjectsEveryPixelOfAPlaneOntoThePlane) {
  TiltedPlane plane;
  Image<float> depth(kK.width, kK.height);
  for (int v = 0; v < kK.height; ++v)
    for (int u = 0; u < kK.width; ++u) depth.at(u, v) = plane.depth_at(kK, u, v);
  Image<Eigen::Vector3f> vertices(kK.width, kK.height);
  compute_vertex_map(depth.view(), kK, vertices.view());
  for (int v = 0; v < kK.height; ++v)
    for (int u = 0; u < kK.width; ++u) {
      const Eigen::Vector3f& p = vertices.at(u, v);
      ASSERT_NEAR(plane.normal.dot(p), plane.offset, 1e-5f);
      ASSERT_NEAR(p.z(), depth.at(u, v), 1e-6f);
      const Eigen::Vector2f uv = kK.project(p);
      ASSERT_NEAR(uv.x(), static_cast<float>(u), 1e-3f);
      ASSERT_NEAR(uv.y(), static_cast<float>(v), 1e-3f);
    }
}

TEST(NormalMap, IsTheExactPlaneNormalFacingTheCamera) {
  TiltedPlane plane;
  Image<float> depth(kK.width, kK.height);
  for (int v = 0; v < kK.height; ++v)
    for (int u = 0; u < kK.width; ++u) depth.at(u, v) = plane.depth_at(kK, u, v);
  Image<Eigen::Vector3f> vertices(kK.width, kK.height), normals(kK.width, kK.height);
  compute_vertex_map(depth.view(), kK, vertices.view());
  compute_normal_map(vertices.view(), normals.view());
  int checked = 0;
  for (int v = 1; v < kK.height - 1; ++v)
    for (int u = 1; u < kK.width - 1; ++u) {
      const Eigen::Vector3f& n = normals.at(u, v);
      ASSERT_TRUE(is_valid(n));
      // The plane's normal has negative z, towards the camera, as the map's must.
      ASSERT_NEAR((n - plane.normal).norm(), 0.0f, 1e-4f) << u << "," << v;
      ++checked;
    }
  EXPECT_EQ(checked, (kK.width - 2) * (kK.height - 2));
  EXPECT_FALSE(is_valid(normals.at(0, 5)));  // the border has no central difference
}

TEST(NormalMap, IsInvalidNextToAMissingSample) {
  Image<float> depth(kK.width, kK.height, 1.0f);
  depth.at(10, 10) = 0.0f;
  Image<Eigen::Vector3f> vertices(kK.width, kK.height), normals(kK.width, kK.height);
  compute_vertex_map(depth.view(), kK, vertices.view());
  compute_normal_map(vertices.view(), normals.view());
  EXPECT_FALSE(is_valid(vertices.at(10, 10)));
  EXPECT_FALSE(is_valid(normals.at(10, 10)));
  EXPECT_FALSE(is_valid(normals.at(11, 10)));
  EXPECT_FALSE(is_valid(normals.at(10, 9)));
  EXPECT_TRUE(is_valid(normals.at(12, 10)));
}

TEST(DownsampleMaps, AveragesValidEntriesButNotAcrossADepthEdge) {
  SurfaceMaps fine, coarse;
  fine.init(4, 2);
  coarse.init(2, 1);
  const Eigen::Vector3f n(0, 0, -1);
  fine.vertices.at(0, 0) = {0, 0, 1.0f};
  fine.vertices.at(1, 0) = {0.01f, 0, 1.0f};
  fine.vertices.at(0, 1) = {0, 0.01f, 1.0f};
  fine.vertices.at(1, 1) = {0.01f, 0.01f, 2.0f};  // behind an edge: left out of the mean
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) fine.normals.at(x, y) = n;
  downsample_maps(fine, coarse);
  EXPECT_NEAR(coarse.vertices.at(0, 0).z(), 1.0f, 1e-6f);
  EXPECT_NEAR(coarse.vertices.at(0, 0).x(), 0.01f / 3, 1e-6f);
  EXPECT_NEAR((coarse.normals.at(0, 0) - n).norm(), 0.0f, 1e-6f);
  EXPECT_FALSE(is_valid(coarse.vertices.at(1, 0)));  // a block with no valid entries
}

}  // namespace
}  // namespace sf::pipe
