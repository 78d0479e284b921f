#include "pipeline/marching_cubes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <random>
#include <utility>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace sf::pipe {
namespace {

TsdfVolume make_volume(const Eigen::Vector3i& resolution, const Eigen::Vector3f& voxel_size_m, float truncation_m) {
  VolumeConfig config;
  config.resolution = resolution;
  config.size_m = resolution.cast<float>().cwiseProduct(voxel_size_m);
  config.truncation_m = truncation_m;
  TsdfVolume volume;
  volume.init(config);
  return volume;
}

// Fills every voxel from a signed distance (metres, positive outside) and marks it observed.
void fill(TsdfVolume& volume, const std::function<float(const Eigen::Vector3f&)>& distance_m) {
  const Eigen::Vector3i& n = volume.resolution();
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const float tsdf = std::clamp(distance_m(volume.voxel_center(x, y, z)) / volume.truncation(), -1.0f, 1.0f);
        volume.sdf_raw(x, y, z) = Voxel::from_tsdf(tsdf);
        volume.weight(x, y, z) = 1;
      }
}

struct Topology {
  std::size_t edges = 0;
  std::size_t boundary_edges = 0;           // used by one triangle
  std::size_t overshared_edges = 0;         // used by three or more
  std::size_t repeated_directed_edges = 0;  // same direction twice: inconsistent orientation
  long euler(const Mesh& m) const {
    return static_cast<long>(m.vertices.size()) - static_cast<long>(edges) + static_cast<long>(m.triangles.size());
  }
};

Topology topology(const Mesh& mesh) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> undirected;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k];
      const std::uint32_t b = t[(k + 1) % 3];
      ++directed[{a, b}];
      ++undirected[{std::min(a, b), std::max(a, b)}];
    }
  Topology result;
  result.edges = undirected.size();
  for (const auto& [edge, count] : undirected) {
    if (count == 1) ++result.boundary_edges;
    if (count > 2) ++result.overshared_edges;
  }
  for (const auto& [edge, count] : directed)
    if (count > 1) ++result.repeated_directed_edges;
  return result;
}

Eigen::Vector3f face_normal(const Mesh& mesh, const std::array<std::uint32_t, 3>& t) {
  const Eigen::Vector3f& a = mesh.vertices[t[0]];
  return (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a);
}

// The set-up: 48^3 voxels of 2 cm, a sphere off the grid's symmetry planes.
constexpr float kVoxel = 0.02f;
const Eigen::Vector3f kCentre(0.483f, 0.471f, 0.492f);
constexpr float kRadius = 0.3f;

class SphereMesh : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    static TsdfVolume volume =
        make_volume(Eigen::Vector3i::Constant(48), Eigen::Vector3f::Constant(kVoxel), 3 * kVoxel);
    fill(volume, [](const Eigen::Vector3f& p) { return (p - kCentre).norm() - kRadius; });
    extract_mesh(volume, mesh_);
  }
  static Mesh mesh_;
};
Mesh SphereMesh::mesh_;

TEST_F(SphereMesh, VerticesLieWithinHalfAVoxelOfTheSphere) {
  ASSERT_GT(mesh_.vertices.size(), 1000u);
  float worst = 0.0f;
  for (const auto& p : mesh_.vertices) worst = std::max(worst, std::abs((p - kCentre).norm() - kRadius));
  EXPECT_LT(worst, 0.5f * kVoxel);
}

TEST_F(SphereMesh, IsClosedAndConsistentlyOriented) {
  ASSERT_FALSE(mesh_.triangles.empty());
  const Topology topo = topology(mesh_);
  EXPECT_EQ(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.overshared_edges, 0u);
  EXPECT_EQ(topo.repeated_directed_edges, 0u);
}

TEST_F(SphereMesh, HasEulerCharacteristicTwo) {
  ASSERT_FALSE(mesh_.triangles.empty());
  EXPECT_EQ(topology(mesh_).euler(mesh_), 2);
}

TEST_F(SphereMesh, NormalsAreUnitAndPointOutward) {
  ASSERT_EQ(mesh_.normals.size(), mesh_.vertices.size());
  float worst_dot = 1.0f;
  for (std::size_t i = 0; i < mesh_.vertices.size(); ++i) {
    EXPECT_NEAR(mesh_.normals[i].norm(), 1.0f, 1e-5f);
    worst_dot = std::min(worst_dot, mesh_.normals[i].dot((mesh_.vertices[i] - kCentre).normalized()));
  }
  EXPECT_GT(worst_dot, 0.9f);
}

TEST_F(SphereMesh, TrianglesAreCounterClockwiseSeenFromOutside) {
  std::size_t inward = 0;
  for (const auto& t : mesh_.triangles) {
    const Eigen::Vector3f centroid = (mesh_.vertices[t[0]] + mesh_.vertices[t[1]] + mesh_.vertices[t[2]]) / 3.0f;
    if (face_normal(mesh_, t).dot(centroid - kCentre) <= 0.0f) ++inward;
  }
  EXPECT_EQ(inward, 0u);
}

TEST_F(SphereMesh, EnclosesTheSphereVolume) {
  // Divergence theorem: a closed, outward mesh encloses sum(a . (b x c)) / 6.
  double enclosed = 0.0;
  for (const auto& t : mesh_.triangles)
    enclosed += static_cast<double>((mesh_.vertices[t[0]] - kCentre)
                                        .dot((mesh_.vertices[t[1]] - kCentre).cross(mesh_.vertices[t[2]] - kCentre))) /
                6.0;
  const double expected = 4.0 / 3.0 * M_PI * std::pow(static_cast<double>(kRadius), 3.0);
  EXPECT_NEAR(enclosed, expected, 0.01 * expected);
}

TEST(MarchingCubes, AnisotropicVoxelsStillGiveTheSphereAndOutwardNormals) {
  const Eigen::Vector3f voxel(0.02f, 0.017f, 0.025f);
  TsdfVolume volume = make_volume(Eigen::Vector3i(40, 44, 34), voxel, 0.06f);
  const Eigen::Vector3f centre = 0.5f * volume.config().size_m + Eigen::Vector3f(0.003f, -0.002f, 0.001f);
  fill(volume, [&](const Eigen::Vector3f& p) { return (p - centre).norm() - 0.25f; });
  Mesh mesh;
  extract_mesh(volume, mesh);
  ASSERT_FALSE(mesh.triangles.empty());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3f radial = mesh.vertices[i] - centre;
    ASSERT_LT(std::abs(radial.norm() - 0.25f), 0.5f * voxel.minCoeff()) << "vertex " << i;
    ASSERT_GT(mesh.normals[i].dot(radial.normalized()), 0.9f) << "vertex " << i;
  }
  const Topology topo = topology(mesh);
  EXPECT_EQ(topo.boundary_edges + topo.overshared_edges + topo.repeated_directed_edges, 0u);
  EXPECT_EQ(topo.euler(mesh), 2);
}

TEST(MarchingCubes, TiltedPlaneGivesAFlatSheetWithThePlaneNormal) {
  TsdfVolume volume = make_volume(Eigen::Vector3i::Constant(24), Eigen::Vector3f::Constant(kVoxel), 3 * kVoxel);
  const Eigen::Vector3f normal = Eigen::Vector3f(0.1f, -0.15f, 1.0f).normalized();
  const float offset_m = 0.2437f;  // plane: normal . p = offset
  fill(volume, [&](const Eigen::Vector3f& p) { return normal.dot(p) - offset_m; });
  Mesh mesh;
  extract_mesh(volume, mesh);
  ASSERT_FALSE(mesh.triangles.empty());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    ASSERT_NEAR(normal.dot(mesh.vertices[i]), offset_m, 1e-4f) << "vertex " << i;
    ASSERT_GT(mesh.normals[i].dot(normal), 0.9999f) << "vertex " << i;
  }
  double area = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f n = face_normal(mesh, t);
    area += 0.5 * static_cast<double>(n.norm());
    ASSERT_GE(n.dot(normal), 0.0f) << "a triangle faces into the plane";
  }
  // The sheet spans the box of voxel centres, 23 voxels a side, seen through the tilt.
  const double side = 23.0 * kVoxel;
  const double expected = side * side / static_cast<double>(normal.z());
  EXPECT_NEAR(area, expected, 0.01 * expected);
  // An open sheet: its rim is the border, every other edge is shared by two triangles.
  const Topology topo = topology(mesh);
  EXPECT_GT(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.overshared_edges, 0u);
  EXPECT_EQ(topo.repeated_directed_edges, 0u);
}

TEST(MarchingCubes, AllPositiveVolumeGivesAnEmptyMesh) {
  TsdfVolume volume = make_volume(Eigen::Vector3i::Constant(16), Eigen::Vector3f::Constant(kVoxel), 3 * kVoxel);
  fill(volume, [](const Eigen::Vector3f&) { return 1.0f; });
  Mesh mesh;
  mesh.vertices.emplace_back(1.0f, 2.0f, 3.0f);  // stale content must go
  extract_mesh(volume, mesh);
  EXPECT_TRUE(mesh.vertices.empty());
  EXPECT_TRUE(mesh.normals.empty());
  EXPECT_TRUE(mesh.triangles.empty());
}

TEST(MarchingCubes, UnobservedVolumeGivesAnEmptyMeshEvenWithASurfaceInIt) {
  TsdfVolume volume = make_volume(Eigen::Vector3i::Constant(24), Eigen::Vector3f::Constant(kVoxel), 3 * kVoxel);
  const Eigen::Vector3f centre = Eigen::Vector3f::Constant(0.241f);
  fill(volume, [&](const Eigen::Vector3f& p) { return (p - centre).norm() - 0.15f; });
  std::fill(volume.weight_data(), volume.weight_data() + volume.voxel_count(), std::uint8_t{0});
  Mesh mesh;
  extract_mesh(volume, mesh);
  EXPECT_TRUE(mesh.triangles.empty());
  EXPECT_TRUE(mesh.vertices.empty());
}

TEST(MarchingCubes, CubesTouchingUnobservedVoxelsProduceNoTriangles) {
  TsdfVolume volume = make_volume(Eigen::Vector3i::Constant(24), Eigen::Vector3f::Constant(kVoxel), 3 * kVoxel);
  const Eigen::Vector3f centre = Eigen::Vector3f::Constant(0.241f);
  fill(volume, [&](const Eigen::Vector3f& p) { return (p - centre).norm() - 0.15f; });
  Mesh full;
  extract_mesh(volume, full);
  // Unobserve the half-space x < voxel 12: only cubes from x = 12 on may produce triangles.
  constexpr int kFirstObserved = 12;
  for (int z = 0; z < 24; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < kFirstObserved; ++x) volume.weight(x, y, z) = 0;
  Mesh half;
  extract_mesh(volume, half);
  ASSERT_FALSE(half.triangles.empty());
  EXPECT_LT(half.triangles.size(), full.triangles.size());
  const float min_x = volume.voxel_center(kFirstObserved, 0, 0).x();
  for (const auto& p : half.vertices) ASSERT_GE(p.x(), min_x - 1e-6f);
  // The cut leaves an open rim, but what remains is still a consistent manifold.
  const Topology topo = topology(half);
  EXPECT_GT(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.overshared_edges, 0u);
  EXPECT_EQ(topo.repeated_directed_edges, 0u);
}

TEST(MarchingCubes, OneUnobservedVoxelOnTheSurfaceOpensAHole) {
  TsdfVolume volume = make_volume(Eigen::Vector3i::Constant(24), Eigen::Vector3f::Constant(kVoxel), 3 * kVoxel);
  const Eigen::Vector3f centre = Eigen::Vector3f::Constant(0.241f);
  fill(volume, [&](const Eigen::Vector3f& p) { return (p - centre).norm() - 0.15f; });
  // Voxel (19, 12, 12) lies just inside the sphere and its +x neighbour outside.
  volume.weight(19, 12, 12) = 0;
  Mesh mesh;
  extract_mesh(volume, mesh);
  ASSERT_FALSE(mesh.triangles.empty());
  const Eigen::Vector3f dead = volume.voxel_center(19, 12, 12);
  for (const auto& p : mesh.vertices) {
    // A vertex on an edge from the dead voxel would lie within one voxel of it along an axis.
    const Eigen::Vector3f d = (p - dead).cwiseAbs();
    const int off_axis = (d.x() > 1e-6f) + (d.y() > 1e-6f) + (d.z() > 1e-6f);
    ASSERT_FALSE(off_axis <= 1 && d.maxCoeff() < 0.999f * kVoxel) << "vertex on an edge of the unobserved voxel";
  }
  const Topology topo = topology(mesh);
  EXPECT_GT(topo.boundary_edges, 0u);
  EXPECT_EQ(topo.overshared_edges, 0u);
  EXPECT_EQ(topo.repeated_directed_edges, 0u);
}

TEST(MarchingCubes, RandomFieldInsideAnOutsideBorderGivesAClosedManifold) {
  // Random signs hit every cube case and every ambiguous face: the table must never crack.
  for (std::uint32_t seed = 1; seed <= 4; ++seed) {
    TsdfVolume volume = make_volume(Eigen::Vector3i::Constant(12), Eigen::Vector3f::Constant(kVoxel), 3 * kVoxel);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> value(-1.0f, 1.0f);
    for (int z = 0; z < 12; ++z)
      for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 12; ++x) {
          const bool border = x == 0 || y == 0 || z == 0 || x == 11 || y == 11 || z == 11;
          volume.sdf_raw(x, y, z) = Voxel::from_tsdf(border ? 1.0f : value(rng));
          volume.weight(x, y, z) = 1;
        }
    Mesh mesh;
    extract_mesh(volume, mesh);
    ASSERT_GT(mesh.triangles.size(), 500u);
    const Topology topo = topology(mesh);
    EXPECT_EQ(topo.boundary_edges, 0u) << "seed " << seed;
    EXPECT_EQ(topo.overshared_edges, 0u) << "seed " << seed;
    EXPECT_EQ(topo.repeated_directed_edges, 0u) << "seed " << seed;
    // Closed orientable surfaces have even Euler characteristic, component by component.
    EXPECT_EQ(topo.euler(mesh) % 2, 0) << "seed " << seed;
    for (const auto& n : mesh.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-5f);
  }
}

TEST(MarchingCubes, VolumeThinnerThanOneCubeGivesAnEmptyMesh) {
  TsdfVolume volume = make_volume(Eigen::Vector3i(8, 8, 1), Eigen::Vector3f::Constant(kVoxel), 3 * kVoxel);
  fill(volume, [](const Eigen::Vector3f& p) { return p.x() - 0.08f; });
  Mesh mesh;
  extract_mesh(volume, mesh);
  EXPECT_TRUE(mesh.triangles.empty());
}

}  // namespace
}  // namespace sf::pipe
