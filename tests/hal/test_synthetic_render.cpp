// The synthetic renderer and its Kinect v1 noise model, one effect at a time. Images are
// 160 x 120 (the Kinect intrinsics scaled by 1/4) so the tests stay quick under qemu.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "hal/synthetic/synthetic_scene.hpp"

namespace sf::hal::synthetic {
namespace {

using Eigen::Vector3d;

constexpr double kBf = kBaselineM * kDisparityFocalPx;

pipe::Intrinsics small_intrinsics() { return kinect_intrinsics().scaled(0.25f); }

pipe::Pose pose_at(const Vector3d& t, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  pipe::Pose T = pipe::Pose::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

// A wall facing the camera (at the world origin, looking along +z), its front face at z_m.
SyntheticScene wall_at(double z_m) {
  SyntheticScene scene;
  EXPECT_TRUE(scene.add_box(pose_at({0.0, 0.0, z_m + 0.05}), {20.0, 20.0, 0.05}).is_ok());
  return scene;
}

struct Rendered {
  pipe::Image<SurfaceSample> exact;
  pipe::DepthImage depth_mm;
};

Rendered render(const SyntheticScene& scene, const NoiseOptions& noise, std::uint32_t seed = 1,
                const pipe::Pose& T_world_from_cam = pipe::Pose::Identity()) {
  const pipe::Intrinsics K = small_intrinsics();
  Rendered r;
  r.exact.allocate(K.width, K.height);
  r.depth_mm.allocate(K.width, K.height);
  NoiseRng rng(seed);
  const Status s = scene.render(T_world_from_cam, K, noise, rng, r.exact, r.depth_mm);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return r;
}

Vector3d pixel_ray(const pipe::Intrinsics& K, int u, int v) {
  return {(static_cast<double>(u) - K.cx) / K.fx, (static_cast<double>(v) - K.cy) / K.fy, 1.0};
}

TEST(SyntheticRender, NoiseFreeDepthOfASphereMatchesTheAnalyticRay) {
  const Vector3d centre(0.1, -0.05, 1.2);
  const double radius = 0.2;
  SyntheticScene scene;
  ASSERT_TRUE(scene.add_sphere(centre, radius).is_ok());
  const Rendered r = render(scene, NoiseOptions::none());
  const pipe::Intrinsics K = small_intrinsics();
  int compared = 0;
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      // Depth z solves |z d - c| = r for the ray d with unit z.
      const Vector3d d = pixel_ray(K, u, v);
      const double a = d.squaredNorm(), b = d.dot(centre), c = centre.squaredNorm() - radius * radius;
      const double disc = b * b - a * c;
      if (disc < 1e-4) continue;  // silhouette: too close to call
      ++compared;
      const double z = (b - std::sqrt(disc)) / a;
      EXPECT_NEAR(r.exact.at(u, v).depth_m, z, 1e-5) << u << "," << v;
      EXPECT_NEAR(r.depth_mm.at(u, v) * 1e-3, z, 1e-3) << u << "," << v;
    }
  }
  EXPECT_GT(compared, 500);
}

// A known point on the tabletop scene's table top, seen from the first camera at full
// resolution: the rendered depth is the analytic ray-plane depth.
TEST(SyntheticRender, NoiseFreeDepthOfATableTopPointMatchesTheAnalyticRay) {
  SyntheticScene scene;
  ASSERT_TRUE(SyntheticScene::make("tabletop", scene).is_ok());
  const pipe::Intrinsics K = kinect_intrinsics();
  // A free spot on the table top, away from every object.
  const Vector3d point = scene.T_world_from_scene() * Vector3d(0.45, -0.3, 0.0);
  const Eigen::Vector2f uv = K.project(point.cast<float>());
  const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
  ASSERT_TRUE(u >= 0 && u < K.width && v >= 0 && v < K.height);

  const Vector3d origin = scene.T_world_from_scene() * Vector3d::Zero();
  const Vector3d up = scene.T_world_from_scene().linear() * Vector3d::UnitZ();
  const Vector3d d = pixel_ray(K, u, v);
  const double z = up.dot(origin) / up.dot(d);  // camera at the world origin

  pipe::Image<SurfaceSample> exact(K.width, K.height);
  pipe::DepthImage depth_mm(K.width, K.height);
  NoiseRng rng(1);
  ASSERT_TRUE(scene.render(scene.T_world_from_cam(0), K, NoiseOptions::none(), rng, exact, depth_mm).is_ok());
  EXPECT_NEAR(exact.at(u, v).depth_m, z, 1e-5);
  EXPECT_NEAR(depth_mm.at(u, v) * 1e-3, z, 1e-3);
  EXPECT_NEAR(exact.at(u, v).cos_incidence, std::abs(up.dot(d.normalized())), 1e-5);
}

// sigma_z(1.5 m) = 3.5 mm and sigma_z(3 m) = 14.0 mm over 19200 pixels of a flat wall; the
// 1 mm output rounding adds 1/12 mm^2 of variance.
TEST(SyntheticRender, AxialNoiseHasTheNguyenSigmaAtEachDepth) {
  NoiseOptions noise = NoiseOptions::none();
  noise.axial = true;
  for (const double z : {1.5, 3.0}) {
    const Rendered r = render(wall_at(z), noise, 11);
    double sum = 0.0, sum_sq = 0.0;
    const std::size_t n = r.depth_mm.size();
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_GT(r.depth_mm.data()[i], 0);
      const double e = r.depth_mm.data()[i] * 1e-3 - z;
      sum += e;
      sum_sq += e * e;
    }
    const double mean = sum / static_cast<double>(n);
    const double sigma = std::sqrt(sum_sq / static_cast<double>(n) - mean * mean);
    const double expected = std::sqrt(std::pow(axial_sigma_m(z), 2) + 1e-6 / 12.0);
    EXPECT_NEAR(sigma, expected, 0.04 * expected) << "z " << z;
    EXPECT_NEAR(mean, 0.0, 5.0 * expected / std::sqrt(static_cast<double>(n))) << "z " << z;
  }
  EXPECT_NEAR(axial_sigma_m(1.5), 0.0012 + 0.0019 * 1.1 * 1.1, 1e-15);
}

TEST(SyntheticRender, AxialNoiseIsGaussianNotJustTheRightWidth) {
  NoiseOptions noise = NoiseOptions::none();
  noise.axial = true;
  const double z = 2.0;
  const Rendered r = render(wall_at(z), noise, 5);
  const double sigma_mm = axial_sigma_m(z) * 1000.0;
  for (const double k : {1.0, 2.0}) {
    // Outputs are whole millimetres: |e| <= k sigma holds for the Gaussian's |x| < floor(k sigma) + 0.5.
    const double bound_mm = std::floor(k * sigma_mm);
    const double expected = std::erf((bound_mm + 0.5) / sigma_mm / std::numbers::sqrt2);
    std::size_t within = 0;
    for (std::size_t i = 0; i < r.depth_mm.size(); ++i) {
      within += std::abs(static_cast<double>(r.depth_mm.data()[i]) - z * 1000.0) <= bound_mm;
    }
    EXPECT_NEAR(static_cast<double>(within) / static_cast<double>(r.depth_mm.size()), expected, 0.01) << k << " sigma";
  }
}

TEST(SyntheticRender, QuantiseSnapsDepthToTheNearestEighthPixelDisparity) {
  // 1.5 m is exactly disparity 29 px, so it survives; 2 mm off it snaps back.
  EXPECT_DOUBLE_EQ(quantise_depth_m(kBf / 29.0), kBf / 29.0);
  EXPECT_DOUBLE_EQ(quantise_depth_m(1.502), 1.5);
  EXPECT_DOUBLE_EQ(quantise_depth_m(kBf / (29.0 + 1.0 / 8.0) + 1e-4), kBf / (29.0 + 1.0 / 8.0));
  EXPECT_EQ(quantise_depth_m(0.0), 0.0);
  EXPECT_EQ(quantise_depth_m(-1.0), 0.0);
}

// A floor-like plane tilted away from the camera, spanning about 0.9 to 4.5 m: every output
// is a b f / (k / 8) level (to the millimetre), so the step grows with z^2 as a Kinect's does.
TEST(SyntheticRender, QuantisedDepthsLieOnDisparityLevels) {
  SyntheticScene scene;
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(-60.0 * std::numbers::pi / 180.0, Vector3d::UnitX()).toRotationMatrix();
  ASSERT_TRUE(scene.add_box(pose_at({0.0, 0.0, 1.6}, tilt), {3.0, 3.0, 0.01}).is_ok());
  for (const bool axial : {false, true}) {
    NoiseOptions noise = NoiseOptions::none();
    noise.quantise = true;
    noise.axial = axial;
    const Rendered r = render(scene, noise, 2);
    std::set<int> levels;
    for (std::size_t i = 0; i < r.depth_mm.size(); ++i) {
      const int mm = r.depth_mm.data()[i];
      if (mm == 0) continue;
      const double k = std::round(kBf * kDisparitySubpixels / (mm * 1e-3));
      EXPECT_EQ(mm, std::lround(1000.0 * kBf * kDisparitySubpixels / k)) << "axial " << axial;
      levels.insert(static_cast<int>(k));
    }
    ASSERT_GT(levels.size(), 50u) << "axial " << axial;
    if (!axial) {
      // Without noise each pixel lands on the level nearest its true disparity.
      for (std::size_t i = 0; i < r.depth_mm.size(); ++i) {
        const int mm = r.depth_mm.data()[i];
        if (mm == 0) continue;
        const double true_disparity = kBf / r.exact.data()[i].depth_m;
        // Half a level, plus what the 0.5 mm output rounding moves the disparity (d / z * dz).
        const double slack = true_disparity / r.exact.data()[i].depth_m * 0.5e-3 * 1.01;
        EXPECT_NEAR(kBf / (mm * 1e-3), true_disparity, 0.5 / kDisparitySubpixels + slack) << i;
      }
    }
  }
}

// Near a sphere's silhouette the view ray grazes the surface; those pixels have no depth.
TEST(SyntheticRender, GrazingAnglesDropOut) {
  SyntheticScene scene;
  ASSERT_TRUE(scene.add_sphere({0.0, 0.0, 1.5}, 0.4).is_ok());
  NoiseOptions noise = NoiseOptions::none();
  noise.grazing_dropout = true;
  const Rendered r = render(scene, noise);
  int dropped = 0, kept = 0;
  for (int v = 0; v < r.exact.height(); ++v) {
    for (int u = 0; u < r.exact.width(); ++u) {
      const SurfaceSample s = r.exact.at(u, v);
      if (s.depth_m <= 0.0f) continue;
      const double angle_deg =
          std::acos(std::min(1.0, static_cast<double>(s.cos_incidence))) * 180.0 / std::numbers::pi;
      if (angle_deg > noise.max_incidence_deg + 0.5) {
        EXPECT_EQ(r.depth_mm.at(u, v), 0) << u << "," << v << " at " << angle_deg << " deg";
        ++dropped;
      } else if (angle_deg < noise.max_incidence_deg - 0.5) {
        EXPECT_GT(r.depth_mm.at(u, v), 0) << u << "," << v << " at " << angle_deg << " deg";
        ++kept;
      }
    }
  }
  EXPECT_GT(dropped, 20);
  EXPECT_GT(kept, 1000);
  // Without the effect the same pixels keep their depth.
  const Rendered clean = render(scene, NoiseOptions::none());
  int clean_valid = 0, noisy_valid = 0;
  for (std::size_t i = 0; i < clean.depth_mm.size(); ++i) {
    clean_valid += clean.depth_mm.data()[i] > 0;
    noisy_valid += r.depth_mm.data()[i] > 0;
  }
  EXPECT_GE(clean_valid - noisy_valid, dropped);
}

// A box 0.5 m in front of a wall: pixels next to the box's outline (on either side) have no
// depth; pixels with smooth neighbourhoods keep theirs.
TEST(SyntheticRender, OcclusionEdgesDropOut) {
  SyntheticScene scene = wall_at(2.0);
  ASSERT_TRUE(scene.add_box(pose_at({0.1, 0.0, 1.5}), {0.2, 0.15, 0.05}).is_ok());
  NoiseOptions noise = NoiseOptions::none();
  noise.edge_dropout = true;
  const Rendered r = render(scene, noise);
  const int w = r.exact.width(), h = r.exact.height();
  int dropped = 0, kept = 0;
  for (int v = 1; v + 1 < h; ++v) {
    for (int u = 1; u + 1 < w; ++u) {
      const double z = r.exact.at(u, v).depth_m;
      ASSERT_GT(z, 0.0);
      double jump = 0.0;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) jump = std::max(jump, std::abs(r.exact.at(u + du, v + dv).depth_m - z));
      }
      if (jump > 0.1) {
        EXPECT_EQ(r.depth_mm.at(u, v), 0) << u << "," << v;
        ++dropped;
      } else if (jump < 0.01) {
        EXPECT_GT(r.depth_mm.at(u, v), 0) << u << "," << v;
        ++kept;
      }
    }
  }
  EXPECT_GT(dropped, 50);
  EXPECT_GT(kept, 10000);
  // The box's centre and the wall far from it are measured.
  const Eigen::Vector2f box_uv = small_intrinsics().project(Eigen::Vector3f(0.1f, 0.0f, 1.45f));
  EXPECT_EQ(r.depth_mm.at(static_cast<int>(box_uv.x()), static_cast<int>(box_uv.y())), 1450);
  EXPECT_EQ(r.depth_mm.at(2, 2), 2000);
}

TEST(SyntheticRender, DepthOutsideTheSensorRangeIsMissing) {
  for (const double z : {0.3, 4.8}) {
    const Rendered r = render(wall_at(z), NoiseOptions::none());
    EXPECT_GT(r.exact.at(80, 60).depth_m, 0.0f);
    EXPECT_EQ(*std::max_element(r.depth_mm.data(), r.depth_mm.data() + r.depth_mm.size()), 0) << "z " << z;
  }
  NoiseOptions unlimited = NoiseOptions::none();
  unlimited.range_limits = false;
  EXPECT_EQ(render(wall_at(4.8), unlimited).depth_mm.at(80, 60), 4800);
}

TEST(SyntheticRender, SameSeedGivesTheSameNoiseAndAnotherSeedDoesNot) {
  SyntheticScene scene;
  ASSERT_TRUE(SyntheticScene::make("turntable", scene).is_ok());
  const pipe::Pose T = scene.T_world_from_cam(0);
  const Rendered a = render(scene, NoiseOptions{}, 7, T);
  const Rendered b = render(scene, NoiseOptions{}, 7, T);
  const Rendered c = render(scene, NoiseOptions{}, 8, T);
  std::size_t valid = 0, differ = 0;
  for (std::size_t i = 0; i < a.depth_mm.size(); ++i) {
    ASSERT_EQ(a.depth_mm.data()[i], b.depth_mm.data()[i]) << i;
    valid += a.depth_mm.data()[i] > 0;
    differ += a.depth_mm.data()[i] != c.depth_mm.data()[i];
  }
  EXPECT_GT(valid, 1000u);
  EXPECT_GT(differ, valid / 4);
}

TEST(SyntheticRender, NoiseRngIsReproducibleAfterReseed) {
  NoiseRng rng(42);
  std::vector<double> first;
  for (int i = 0; i < 5; ++i) first.push_back(rng.gaussian());
  rng.reseed(42);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(rng.gaussian(), first[static_cast<std::size_t>(i)]);
}

TEST(SyntheticRender, RejectsImagesOfTheWrongSize) {
  const SyntheticScene scene = wall_at(1.0);
  const pipe::Intrinsics K = small_intrinsics();
  pipe::Image<SurfaceSample> exact(K.width, K.height);
  pipe::DepthImage wrong(K.width + 1, K.height);
  NoiseRng rng;
  const Status s = scene.render(pipe::Pose::Identity(), K, NoiseOptions{}, rng, exact, wrong);
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_NE(s.message().find("161x120"), std::string::npos) << s.message();
  pipe::Image<SurfaceSample> wrong_exact(K.width, K.height - 1);
  EXPECT_EQ(scene.render_exact(pipe::Pose::Identity(), K, wrong_exact).code(), StatusCode::invalid_argument);
}

}  // namespace
}  // namespace sf::hal::synthetic
