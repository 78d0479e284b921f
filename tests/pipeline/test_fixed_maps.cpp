// The fixed engine's vertex and normal maps: every SIMD path bit-equal to scalar (NaNs
// included) around the vector width, and scalar against the float reference maps.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "analytic_scene.hpp"
#include "pipeline/fixed/maps_fast.hpp"
#include "pipeline/fixed/preprocess_u16_shared.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/maps.hpp"

namespace sf::pipe {
namespace {

constexpr SimdPath kSimdPaths[] = {SimdPath::sse41, SimdPath::avx2, SimdPath::neon};

// A corner-scene depth in quarter millimetres with holes and the saturation value 65535.
Image<std::uint16_t> scene_depth_q(const Intrinsics& K, unsigned seed) {
  const testing::CornerScene scene;
  Image<float> depth_m;
  scene.render(testing::small_motion(3.0, {0, 1, 1}, {0.02, 0.01, 0.0}), K, depth_m);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, 40);
  Image<std::uint16_t> out(K.width, K.height);
  for (int y = 0; y < K.height; ++y)
    for (int x = 0; x < K.width; ++x) {
      const int k = pick(rng);
      const float z = depth_m.at(x, y);
      out.at(x, y) = k == 0 ? 0 : k == 1 ? 65535 : static_cast<std::uint16_t>(std::lround(z / kFilteredMetresPerUnit));
    }
  return out;
}

bool same_bits(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return std::memcmp(a.data(), b.data(), 12) == 0; }

TEST(FixedVertexMap, EverySimdPathEqualsScalarAroundTheVectorWidth) {
  for (const int w : {1, 2, 3, 4, 5, 7, 8, 9, 13}) {
    const Intrinsics K = testing::test_intrinsics(w, 5);
    const Image<std::uint16_t> depth = scene_depth_q(K, static_cast<unsigned>(w));
    VertexLut lut;
    lut.init(K);
    Image<Eigen::Vector3f> scalar(w, 5), simd(w, 5);
    compute_vertex_map_u16(depth.view(), kFilteredMetresPerUnit, lut, scalar.view(), SimdPath::scalar);
    for (const SimdPath path : kSimdPaths) {
      if (!simd_path_available(path)) continue;
      simd.fill(Eigen::Vector3f::Constant(7.0f));
      compute_vertex_map_u16(depth.view(), kFilteredMetresPerUnit, lut, simd.view(), path);
      for (std::size_t i = 0; i < scalar.size(); ++i)
        ASSERT_TRUE(same_bits(simd.data()[i], scalar.data()[i])) << to_string(path) << " w " << w << " " << i;
    }
  }
}

TEST(FixedVertexMap, IsTheFloatVertexMapWithinAFewUlps) {
  const Intrinsics K = testing::test_intrinsics(160, 120);
  const Image<std::uint16_t> depth = scene_depth_q(K, 1);
  Image<float> depth_m(K.width, K.height);
  for (std::size_t i = 0; i < depth.size(); ++i)
    depth_m.data()[i] = static_cast<float>(depth.data()[i]) * kFilteredMetresPerUnit;
  VertexLut lut;
  lut.init(K);
  Image<Eigen::Vector3f> fixed(K.width, K.height), reference(K.width, K.height);
  compute_vertex_map_u16(depth.view(), kFilteredMetresPerUnit, lut, fixed.view(), SimdPath::scalar);
  compute_vertex_map(std::as_const(depth_m).view(), K, reference.view());
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    const Eigen::Vector3f& f = fixed.data()[i];
    const Eigen::Vector3f& r = reference.data()[i];
    ASSERT_EQ(std::isnan(f.x()), std::isnan(r.x())) << i;
    if (std::isnan(f.x())) {
      EXPECT_TRUE(std::isnan(f.y()) && std::isnan(f.z())) << i;
      continue;
    }
    EXPECT_EQ(f.z(), r.z()) << i;
    ASSERT_LE((f - r).norm(), 4e-7f * r.norm()) << i;
  }
}

TEST(FixedNormalMap, EverySimdPathEqualsScalarAroundTheVectorWidth) {
  // Interior widths (w - 2 spacing) around the 4-wide SSE4.1 and NEON steps, for neighbours 1
  // (the live maps), 2 (raycast_q15's) and 3 pixels away.
  for (const int spacing : {1, 2, 3})
    for (const int interior : {-1, 0, 1, 3, 4, 5, 7, 8, 9, 19}) {
      const int w = interior + 2 * spacing, h = 4 + 2 * spacing;
      const Intrinsics K = testing::test_intrinsics(w, h);
      const Image<std::uint16_t> depth = scene_depth_q(K, static_cast<unsigned>(w) + 100);
      VertexLut lut;
      lut.init(K);
      Image<Eigen::Vector3f> vertices(w, h), scalar(w, h), simd(w, h);
      compute_vertex_map_u16(depth.view(), kFilteredMetresPerUnit, lut, vertices.view(), SimdPath::scalar);
      compute_normal_map_fast(std::as_const(vertices).view(), scalar.view(), SimdPath::scalar, spacing);
      for (const SimdPath path : kSimdPaths) {
        if (!simd_path_available(path)) continue;
        simd.fill(Eigen::Vector3f::Constant(7.0f));
        compute_normal_map_fast(std::as_const(vertices).view(), simd.view(), path, spacing);
        for (std::size_t i = 0; i < scalar.size(); ++i)
          ASSERT_TRUE(same_bits(simd.data()[i], scalar.data()[i]))
              << to_string(path) << " spacing " << spacing << " w " << w << " " << i;
      }
    }
}

TEST(FixedNormalMap, NeighboursSpacingPixelsAwayGiveTheirCrossProduct) {
  const Intrinsics K = testing::test_intrinsics(40, 30);
  const Image<std::uint16_t> depth = scene_depth_q(K, 5);
  VertexLut lut;
  lut.init(K);
  Image<Eigen::Vector3f> vertices(K.width, K.height), normals(K.width, K.height);
  compute_vertex_map_u16(depth.view(), kFilteredMetresPerUnit, lut, vertices.view(), SimdPath::scalar);
  constexpr int kSpacing = 2;
  compute_normal_map_fast(std::as_const(vertices).view(), normals.view(), SimdPath::scalar, kSpacing);
  int checked = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const bool interior = u >= kSpacing && v >= kSpacing && u + kSpacing < K.width && v + kSpacing < K.height;
      if (!interior) {
        ASSERT_FALSE(is_valid(normals.at(u, v))) << u << "," << v;
        continue;
      }
      const Eigen::Vector3f &l = vertices.at(u - kSpacing, v), &r = vertices.at(u + kSpacing, v);
      const Eigen::Vector3f &t = vertices.at(u, v - kSpacing), &b = vertices.at(u, v + kSpacing);
      if (!is_valid(vertices.at(u, v)) || !is_valid(l) || !is_valid(r) || !is_valid(t) || !is_valid(b)) {
        ASSERT_FALSE(is_valid(normals.at(u, v))) << u << "," << v;
        continue;
      }
      ASSERT_LT((normals.at(u, v) - (b - t).cross(r - l).normalized()).norm(), 1e-5f) << u << "," << v;
      ++checked;
    }
  EXPECT_GT(checked, K.width * K.height / 2);
}

TEST(FixedNormalMap, IsTheFloatNormalMapWithTheSameValidity) {
  const Intrinsics K = testing::test_intrinsics(160, 120);
  const Image<std::uint16_t> depth = scene_depth_q(K, 2);
  VertexLut lut;
  lut.init(K);
  Image<Eigen::Vector3f> vertices(K.width, K.height), fixed(K.width, K.height), reference(K.width, K.height);
  compute_vertex_map_u16(depth.view(), kFilteredMetresPerUnit, lut, vertices.view(), SimdPath::scalar);
  compute_normal_map_fast(std::as_const(vertices).view(), fixed.view(), SimdPath::scalar);
  compute_normal_map(std::as_const(vertices).view(), reference.view());
  int valid = 0;
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    const Eigen::Vector3f& f = fixed.data()[i];
    const Eigen::Vector3f& r = reference.data()[i];
    ASSERT_EQ(is_valid(f), is_valid(r)) << i;
    if (!is_valid(f)) continue;
    ++valid;
    // A few ulps of the cross product's cancelling terms; on aarch64 the reference is built with
    // fused multiply-adds, which moves it by up to ~1e-6.
    ASSERT_LE((f - r).norm(), 5e-6f) << i;
  }
  EXPECT_GT(valid, K.width * K.height / 2);
}

TEST(FixedMaps, MismatchedSizesWriteNothing) {
  const Intrinsics K = testing::test_intrinsics(16, 12);
  VertexLut lut;
  lut.init(K);
  const Image<std::uint16_t> depth(15, 12, 4000);
  Image<Eigen::Vector3f> out(16, 12, Eigen::Vector3f::Constant(7.0f));
  compute_vertex_map_u16(depth.view(), kFilteredMetresPerUnit, lut, out.view(), SimdPath::scalar);
  EXPECT_EQ(out.at(3, 3).x(), 7.0f);
  Image<Eigen::Vector3f> normals(15, 12, Eigen::Vector3f::Constant(7.0f));
  compute_normal_map_fast(std::as_const(out).view(), normals.view(), SimdPath::scalar);
  EXPECT_EQ(normals.at(3, 3).x(), 7.0f);
}

}  // namespace
}  // namespace sf::pipe
