// The synthetic scenes' geometry and trajectories: exact signed distance, ray casts that agree
// with it, scenes that fit the default TSDF volume, and camera motion that ICP can follow.
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "hal/synthetic/synthetic_scene.hpp"

namespace sf::hal::synthetic {
namespace {

using Eigen::Vector3d;

pipe::Pose pose_at(const Vector3d& t, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  pipe::Pose T = pipe::Pose::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

SyntheticScene built_in(std::string_view name) {
  SyntheticScene scene;
  const Status s = SyntheticScene::make(name, scene);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return scene;
}

double rotation_deg(const pipe::Pose& T) { return Eigen::AngleAxisd(T.linear()).angle() * 180.0 / std::numbers::pi; }

TEST(SyntheticScene, SignedDistanceOfEachPrimitiveMatchesClosedForm) {
  const Vector3d offset(0.3, -0.2, 1.0);
  SyntheticScene box, sphere, cylinder, torus;
  ASSERT_TRUE(box.add_box(pose_at(offset), {0.1, 0.2, 0.3}).is_ok());
  ASSERT_TRUE(sphere.add_sphere(offset, 0.25).is_ok());
  // Axis along world x, to check the local frame is honoured.
  const Eigen::Matrix3d z_to_x = Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitY()).toRotationMatrix();
  ASSERT_TRUE(cylinder.add_cylinder(pose_at(offset, z_to_x), 0.1, 0.2).is_ok());
  ASSERT_TRUE(torus.add_torus(pose_at(offset), 0.3, 0.05).is_ok());

  EXPECT_NEAR(box.signed_distance(offset + Vector3d(0.5, 0.0, 0.0)), 0.4, 1e-12);
  EXPECT_NEAR(box.signed_distance(offset + Vector3d(0.4, 0.6, 0.0)), 0.5, 1e-12);  // edge: 3-4-5
  EXPECT_NEAR(box.signed_distance(offset + Vector3d(0.05, 0.0, 0.0)), -0.05, 1e-12);
  EXPECT_NEAR(box.signed_distance(offset + Vector3d(0.1, 0.2, 0.3)), 0.0, 1e-12);  // corner

  EXPECT_NEAR(sphere.signed_distance(offset + Vector3d(0.0, 0.0, -0.75)), 0.5, 1e-12);
  EXPECT_NEAR(sphere.signed_distance(offset), -0.25, 1e-12);

  EXPECT_NEAR(cylinder.signed_distance(offset + Vector3d(0.0, 0.4, 0.0)), 0.3, 1e-12);  // side
  EXPECT_NEAR(cylinder.signed_distance(offset + Vector3d(0.5, 0.0, 0.0)), 0.3, 1e-12);  // past the cap
  EXPECT_NEAR(cylinder.signed_distance(offset + Vector3d(0.5, 0.4, 0.0)), std::hypot(0.3, 0.3), 1e-12);
  EXPECT_NEAR(cylinder.signed_distance(offset + Vector3d(0.15, 0.0, 0.05)), -0.05, 1e-12);

  EXPECT_NEAR(torus.signed_distance(offset + Vector3d(0.3, 0.0, 0.0)), -0.05, 1e-12);  // tube centre
  EXPECT_NEAR(torus.signed_distance(offset), std::hypot(0.3, 0.0) - 0.05, 1e-12);      // hole centre
  EXPECT_NEAR(torus.signed_distance(offset + Vector3d(0.0, 0.3, 0.2)), 0.15, 1e-12);
}

TEST(SyntheticScene, RejectsDegeneratePrimitives) {
  SyntheticScene scene;
  EXPECT_EQ(scene.add_box(pipe::Pose::Identity(), {0.1, 0.0, 0.1}).code(), StatusCode::invalid_argument);
  EXPECT_EQ(scene.add_sphere(Vector3d::Zero(), -1.0).code(), StatusCode::invalid_argument);
  EXPECT_EQ(scene.add_torus(pipe::Pose::Identity(), 0.05, 0.1).code(), StatusCode::invalid_argument);
  for (std::size_t i = 0; i < SyntheticScene::kMaxPrimitives; ++i) {
    ASSERT_TRUE(scene.add_sphere(Vector3d(0.0, 0.0, 1.0 + static_cast<double>(i)), 0.1).is_ok());
  }
  EXPECT_EQ(scene.add_sphere(Vector3d::Zero(), 0.1).code(), StatusCode::invalid_argument);
}

TEST(SyntheticScene, UnknownSceneIsNotFoundAndNamesTheKnownOnes) {
  SyntheticScene scene;
  const Status s = SyntheticScene::make("kitchen", scene);
  EXPECT_EQ(s.code(), StatusCode::not_found);
  EXPECT_NE(s.message().find("kitchen"), std::string::npos) << s.message();
  for (const std::string_view name : SyntheticScene::names()) {
    EXPECT_NE(s.message().find(std::string(name)), std::string::npos) << s.message();
  }
}

// Rays from the first camera through a grid of pixels: each hit is on the zero set, just in
// front of it the distance is positive and equals the gap, just behind it is negative.
TEST(SyntheticScene, RayHitsLieOnTheZeroSetOfTheSignedDistance) {
  const pipe::Intrinsics K = kinect_intrinsics();
  for (const std::string_view name : SyntheticScene::names()) {
    const SyntheticScene scene = built_in(name);
    const pipe::Pose T = scene.T_world_from_cam(0);
    int hits = 0;
    for (int v = 10; v < K.height; v += 23) {
      for (int u = 10; u < K.width; u += 23) {
        const Vector3d dir_cam((static_cast<double>(u) - K.cx) / K.fx, (static_cast<double>(v) - K.cy) / K.fy, 1.0);
        const Vector3d dir = T.linear() * dir_cam.normalized();
        RayHit hit;
        if (!scene.cast_ray(T.translation(), dir, 10.0, hit)) continue;
        ++hits;
        const Vector3d p = T.translation() + hit.t * dir;
        EXPECT_NEAR(scene.signed_distance(p), 0.0, 1e-6) << name << " pixel " << u << "," << v;
        const double cos_in = -hit.normal.dot(dir);
        if (cos_in < 0.2) continue;  // too grazing for a 1 mm step to say much
        const double gap = 1e-3;
        // The tangent plane is gap * cos away; no surface can be farther than the hit itself.
        const double before = scene.signed_distance(p - gap * dir);
        EXPECT_GT(before, gap * cos_in - 1e-4) << name << " pixel " << u << "," << v;
        EXPECT_LE(before, gap + 1e-9) << name;
        EXPECT_LT(scene.signed_distance(p + gap * dir), 0.0) << name;
      }
    }
    EXPECT_GT(hits, 100) << name;
  }
}

// An exact SDF is a distance: no surface is nearer than it in any direction, and it is
// 1-Lipschitz. Random points around each scene, random directions.
TEST(SyntheticScene, SignedDistanceIsNeverMoreThanTheDistanceToAnySurface) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const std::string_view name : SyntheticScene::names()) {
    const SyntheticScene scene = built_in(name);
    const Eigen::AlignedBox3d box = scene.bounds_world();
    int checked = 0;
    for (int i = 0; i < 200; ++i) {
      const Vector3d p = box.center() + 0.6 * box.sizes().cwiseProduct(Vector3d(unit(rng), unit(rng), unit(rng)));
      const double d = scene.signed_distance(p);
      const Vector3d q = p + 0.05 * Vector3d(unit(rng), unit(rng), unit(rng));
      EXPECT_LE(std::abs(scene.signed_distance(q) - d), (q - p).norm() + 1e-12) << name;
      if (d <= 0.0) continue;
      for (int k = 0; k < 20; ++k) {
        const Vector3d dir = Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
        RayHit hit;
        if (scene.cast_ray(p, dir, 10.0, hit)) {
          EXPECT_GE(hit.t, d - 1e-6) << name;
          ++checked;
        }
      }
    }
    EXPECT_GT(checked, 100) << name;
  }
}

TEST(SyntheticScene, InsideObjectsIsNegativeAndCamerasAreOutside) {
  const SyntheticScene tabletop = built_in("tabletop");
  // The centre of the ball on the table, authored at (0.24, -0.06, 0.085) with radius 0.09.
  EXPECT_NEAR(tabletop.signed_distance(tabletop.T_world_from_scene() * Vector3d(0.24, -0.06, 0.085)), -0.09, 1e-12);
  // Inside the table top, 1 cm below its surface, away from objects.
  EXPECT_NEAR(tabletop.signed_distance(tabletop.T_world_from_scene() * Vector3d(0.5, -0.3, -0.01)), -0.01, 1e-12);
  // On the table top's surface.
  EXPECT_NEAR(tabletop.signed_distance(tabletop.T_world_from_scene() * Vector3d(0.5, -0.3, 0.0)), 0.0, 1e-12);
  const SyntheticScene turntable = built_in("turntable");
  EXPECT_NEAR(turntable.signed_distance(turntable.T_world_from_scene() * Vector3d(0.015, 0.0, 0.32)), -0.068, 1e-12);
  for (const SyntheticScene* scene : {&tabletop, &turntable}) {
    for (std::size_t i = 0; i < scene->frame_count(); i += 7) {
      EXPECT_GT(scene->signed_distance(scene->T_world_from_cam(i).translation()), 0.3)
          << scene->name() << " frame " << i;
    }
  }
}

// A 3 m volume with the first camera 0.3 m behind the centre of its near face, looking along +z
// (VolumeConfig's default placement), spans this box in the world (= first camera) frame.
TEST(SyntheticScene, BuiltInScenesFitTheDefaultVolumeAndA2p5MetreCube) {
  const Eigen::AlignedBox3d volume(Vector3d(-1.5, -1.5, 0.3), Vector3d(1.5, 1.5, 3.3));
  for (const std::string_view name : SyntheticScene::names()) {
    const SyntheticScene scene = built_in(name);
    const Eigen::AlignedBox3d bounds = scene.bounds_world();
    ASSERT_FALSE(bounds.isEmpty()) << name;
    EXPECT_TRUE(volume.contains(bounds)) << name << " bounds " << bounds.min().transpose() << " .. "
                                         << bounds.max().transpose();
    EXPECT_LE(bounds.sizes().maxCoeff(), 2.5) << name;
    // The bounds are tight: some surface comes within 2 cm of each of the six faces.
    for (int axis = 0; axis < 3; ++axis) {
      for (const double face : {bounds.min()[axis], bounds.max()[axis]}) {
        const int a = (axis + 1) % 3, b = (axis + 2) % 3;
        double nearest = 1e9;
        for (double s = bounds.min()[a]; s <= bounds.max()[a]; s += 0.025) {
          for (double t = bounds.min()[b]; t <= bounds.max()[b]; t += 0.025) {
            Vector3d p;
            p[axis] = face;
            p[a] = s;
            p[b] = t;
            nearest = std::min(nearest, std::abs(scene.signed_distance(p)));
          }
        }
        EXPECT_LT(nearest, 0.02) << name << " axis " << axis << " face " << face;
      }
    }
  }
}

TEST(SyntheticTrajectory, FirstCameraIsTheWorldFrame) {
  for (const std::string_view name : SyntheticScene::names()) {
    const SyntheticScene scene = built_in(name);
    EXPECT_TRUE(scene.T_world_from_cam(0).isApprox(pipe::Pose::Identity(), 1e-12)) << name;
    EXPECT_GT(scene.frame_count(), 100u) << name;
    EXPECT_DOUBLE_EQ(scene.timestamp_s(30), 1.0);
  }
}

TEST(SyntheticTrajectory, PerFrameMotionIsSmallEnoughForIcp) {
  for (const std::string_view name : SyntheticScene::names()) {
    const SyntheticScene scene = built_in(name);
    double max_step_m = 0.0, max_step_deg = 0.0, total_deg = 0.0;
    for (std::size_t i = 0; i + 1 < scene.frame_count(); ++i) {
      const pipe::Pose step = scene.T_world_from_cam(i).inverse() * scene.T_world_from_cam(i + 1);
      max_step_m = std::max(max_step_m, step.translation().norm());
      max_step_deg = std::max(max_step_deg, rotation_deg(step));
      total_deg += rotation_deg(step);
    }
    EXPECT_LE(max_step_m, 0.015) << name;
    EXPECT_LE(max_step_deg, 1.5) << name;
    EXPECT_GT(total_deg, 150.0) << name;  // it really moves: +-40 deg swing, or a full turn
  }
}

TEST(SyntheticTrajectory, TabletopSwingsFortyDegreesEachWayAroundTheTable) {
  const SyntheticScene scene = built_in("tabletop");
  const Vector3d centre = scene.T_world_from_scene() * Vector3d(0.0, 0.0, 0.0);
  const Vector3d up = scene.T_world_from_scene().linear() * Vector3d::UnitZ();
  auto yaw_deg = [&](std::size_t frame) {
    const Vector3d c0 = scene.T_world_from_cam(0).translation() - centre;
    const Vector3d c = scene.T_world_from_cam(frame).translation() - centre;
    const Vector3d a = c0 - c0.dot(up) * up, b = c - c.dot(up) * up;
    return std::atan2(a.cross(b).dot(up), a.dot(b)) * 180.0 / std::numbers::pi;
  };
  const std::size_t n = scene.frame_count();
  EXPECT_NEAR(yaw_deg(n / 4), 40.0, 1.0);
  EXPECT_NEAR(yaw_deg(3 * n / 4), -40.0, 1.0);
  // The height above the table changes too.
  const double h0 = (scene.T_world_from_cam(0).translation() - centre).dot(up);
  const double h1 = (scene.T_world_from_cam(n / 8).translation() - centre).dot(up);
  EXPECT_GT(std::abs(h1 - h0), 0.03);
}

TEST(SyntheticTrajectory, TurntableMakesOneFullTurnAndComesBack) {
  const SyntheticScene scene = built_in("turntable");
  const pipe::Pose back = scene.T_world_from_cam(scene.frame_count());
  EXPECT_LT(back.translation().norm(), 1e-9);
  EXPECT_LT(rotation_deg(back), 1e-6);
  const pipe::Pose half = scene.T_world_from_cam(scene.frame_count() / 2);
  EXPECT_NEAR(rotation_deg(half), 180.0, 15.0);
}

TEST(SyntheticTrajectory, EveryCameraLooksAtTheScene) {
  for (const std::string_view name : SyntheticScene::names()) {
    const SyntheticScene scene = built_in(name);
    for (std::size_t i = 0; i < scene.frame_count(); i += 5) {
      const pipe::Pose T = scene.T_world_from_cam(i);
      RayHit hit;
      ASSERT_TRUE(scene.cast_ray(T.translation(), T.linear().col(2), 10.0, hit)) << name << " frame " << i;
      EXPECT_GT(hit.t, 0.4) << name;
      EXPECT_LT(hit.t, 2.5) << name;
    }
  }
}

}  // namespace
}  // namespace sf::hal::synthetic
