#include <gtest/gtest.h>

#include "analytic_scene.hpp"
#include "pipeline/icp.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/pyramid.hpp"

namespace sf::pipe {
namespace {

using testing::CornerScene;

// Live maps (camera frame) and model maps (volume frame) of the analytic scene.
struct IcpFixture {
  CornerScene scene;
  Intrinsics K = testing::test_intrinsics(160, 120);
  MapPyramid live, model;

  void make_live(const Pose& T_scene_from_cam) {
    Image<float> depth;
    scene.render(T_scene_from_cam, K, depth);
    DepthPyramid pyramid;
    ASSERT_TRUE(pyramid.init(K.width, K.height));
    ASSERT_TRUE(build_pyramid(depth.view(), 0.03f, pyramid));
    live.init(K.width, K.height);
    for (int level = 0; level < MapPyramid::kLevels; ++level) {
      compute_vertex_map(pyramid.levels[level].view(), level_intrinsics(K, level), live.levels[level].vertices.view());
      compute_normal_map(live.levels[level].vertices.view(), live.levels[level].normals.view());
    }
  }

  // The model as a raycast would give it: the reference view's maps, moved into the volume.
  void make_model(const Pose& T_scene_from_cam) {
    make_live(T_scene_from_cam);
    model.init(K.width, K.height);
    const Eigen::Matrix3f R = T_scene_from_cam.linear().cast<float>();
    const Eigen::Vector3f t = T_scene_from_cam.translation().cast<float>();
    for (int y = 0; y < K.height; ++y)
      for (int x = 0; x < K.width; ++x) {
        const Eigen::Vector3f& v = live.levels[0].vertices.at(x, y);
        const Eigen::Vector3f& n = live.levels[0].normals.at(x, y);
        model.levels[0].vertices.at(x, y) = is_valid(v) && is_valid(n) ? Eigen::Vector3f(R * v + t) : invalid_point();
        model.levels[0].normals.at(x, y) = is_valid(v) && is_valid(n) ? Eigen::Vector3f(R * n) : invalid_point();
      }
    for (int level = 1; level < MapPyramid::kLevels; ++level)
      downsample_maps(model.levels[level - 1], model.levels[level]);
  }
};

double rotation_error_deg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd((a.inverse() * b).linear()).angle() * 180.0 / M_PI;
}

TEST(Icp, RecoversAKnownMotionWithin1mmAnd0point1Degree) {
  IcpFixture f;
  const Pose T_ref = Pose::Identity();
  const Pose motion = testing::small_motion(2.0, {0.3, 1.0, 0.2}, {0.02, -0.01, 0.015});
  const Pose T_live = T_ref * motion;
  f.make_model(T_ref);
  f.make_live(T_live);
  const TrackResult r = track(f.live, f.model, f.K, T_ref, T_ref, IcpConfig{});
  ASSERT_EQ(r.state, TrackingState::ok) << r.reason;
  EXPECT_LT((r.T_volume_from_cam.translation() - T_live.translation()).norm(), 0.001);
  EXPECT_LT(rotation_error_deg(r.T_volume_from_cam, T_live), 0.1);
  EXPECT_LT(r.residual_rms_m, 0.002f);
  EXPECT_GT(r.inliers, r.valid_pixels / 2);
}

TEST(Icp, StartsFromTheGuessItIsGiven) {
  IcpFixture f;
  const Pose T_ref = testing::small_motion(10.0, {0, 1, 0}, {0.1, 0.0, 0.05});
  const Pose T_live = T_ref * testing::small_motion(1.0, {1, 0, 0}, {0.0, 0.01, 0.0});
  f.make_model(T_ref);
  f.make_live(T_live);
  const TrackResult r = track(f.live, f.model, f.K, T_ref, T_live, IcpConfig{});
  ASSERT_EQ(r.state, TrackingState::ok) << r.reason;
  EXPECT_LT((r.T_volume_from_cam.translation() - T_live.translation()).norm(), 0.001);
  EXPECT_LT(rotation_error_deg(r.T_volume_from_cam, T_live), 0.1);
}

TEST(Icp, IsLostWhenTheLiveFrameShowsSomethingElse) {
  IcpFixture f;
  f.make_model(Pose::Identity());
  // A far wall only: the model's corner and ball are nowhere near it.
  Image<float> depth(f.K.width, f.K.height, 3.5f);
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(f.K.width, f.K.height));
  ASSERT_TRUE(build_pyramid(depth.view(), 0.03f, pyramid));
  for (int level = 0; level < MapPyramid::kLevels; ++level) {
    compute_vertex_map(pyramid.levels[level].view(), level_intrinsics(f.K, level),
                       f.live.levels[level].vertices.view());
    compute_normal_map(f.live.levels[level].vertices.view(), f.live.levels[level].normals.view());
  }
  const TrackResult r = track(f.live, f.model, f.K, Pose::Identity(), Pose::Identity(), IcpConfig{});
  EXPECT_EQ(r.state, TrackingState::lost);
  EXPECT_STRNE(r.reason, "");
}

TEST(Icp, IsLostOnAPlaneThatCannotPinThePose) {
  IcpFixture f;
  f.scene.ball_radius = 0.0;
  f.scene.planes[1] = f.scene.planes[0];  // only the back wall is left
  f.scene.planes[2] = f.scene.planes[0];
  f.make_model(Pose::Identity());
  f.make_live(testing::small_motion(0.5, {0, 1, 0}, {0.01, 0, 0}));
  const TrackResult r = track(f.live, f.model, f.K, Pose::Identity(), Pose::Identity(), IcpConfig{});
  EXPECT_EQ(r.state, TrackingState::lost);
}

}  // namespace
}  // namespace sf::pipe
