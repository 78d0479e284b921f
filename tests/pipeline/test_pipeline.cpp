#include <gtest/gtest.h>

#include "analytic_scene.hpp"
#include "pipeline/pipeline.hpp"

namespace sf::pipe {
namespace {

// A small pipeline (64^3 over 3 m, 160x120 input reduced to 80x60) fed with the analytic corner scene.
struct PipelineFixture {
  PipelineConfig config;
  Intrinsics K = testing::test_intrinsics(160, 120);
  Pipeline pipeline;
  DepthImage depth_mm{160, 120};

  PipelineFixture() {
    config.compute_width = 80;
    config.compute_height = 60;
    config.volume.resolution = {64, 64, 64};
    config.volume.size_m = {3.0f, 3.0f, 3.0f};
    config.volume.first_camera_at = {0.5f, 0.5f, 0.1f};  // the scene reaches 2 m ahead
    config.volume.truncation_m = 0.12f;
    std::string error;
    EXPECT_TRUE(pipeline.init(config, K, &error)) << error;
  }

  void render(const Pose& T_scene_from_cam) {
    Image<float> depth_m;
    testing::CornerScene{}.render(T_scene_from_cam, K, depth_m);
    for (int y = 0; y < K.height; ++y)
      for (int x = 0; x < K.width; ++x)
        depth_mm.at(x, y) = static_cast<std::uint16_t>(std::lround(depth_m.at(x, y) * 1000.0f));
  }
};

TEST(Pipeline, BlankFirstFramesDoNotStartTheModel) {
  PipelineFixture f;
  f.depth_mm.fill(0);
  const FrameResult blank = f.pipeline.process(f.depth_mm.view());
  EXPECT_EQ(blank.track.state, TrackingState::lost);
  EXPECT_FALSE(blank.integrated);
  EXPECT_EQ(f.pipeline.frames_integrated(), 0u);

  f.render(Pose::Identity());
  const FrameResult first = f.pipeline.process(f.depth_mm.view());
  EXPECT_EQ(first.track.state, TrackingState::ok) << first.track.reason;
  EXPECT_TRUE(first.integrated);

  f.render(testing::small_motion(1.0, {0, 1, 0}, {0.01, 0, 0}));
  const FrameResult second = f.pipeline.process(f.depth_mm.view());
  EXPECT_EQ(second.track.state, TrackingState::ok) << second.track.reason;
  EXPECT_EQ(f.pipeline.frames_integrated(), 2u);
}

TEST(Pipeline, BlankFirstFrameDoesNotStartTheModelEvenWithNoInlierMinimum) {
  PipelineFixture f;
  f.config.icp.min_inlier_fraction = 0.0f;
  std::string error;
  ASSERT_TRUE(f.pipeline.init(f.config, f.K, &error)) << error;
  f.depth_mm.fill(0);
  const FrameResult blank = f.pipeline.process(f.depth_mm.view());
  EXPECT_EQ(blank.track.state, TrackingState::lost);
  EXPECT_FALSE(blank.integrated);
  EXPECT_EQ(f.pipeline.frames_integrated(), 0u);
}

TEST(Pipeline, TracksASlowPanOfTheAnalyticScene) {
  PipelineFixture f;
  Pose truth = Pose::Identity();
  for (int i = 0; i < 8; ++i) {
    truth = truth * testing::small_motion(0.8, {0.2, 1, 0}, {0.005, 0.002, 0.0});
    f.render(i == 0 ? Pose::Identity() : truth);
    if (i == 0) truth = Pose::Identity();
    const FrameResult r = f.pipeline.process(f.depth_mm.view());
    ASSERT_EQ(r.track.state, TrackingState::ok) << "frame " << i << ": " << r.track.reason;
  }
  // The world is the first camera, so the estimate compares with the truth directly.
  EXPECT_LT((f.pipeline.T_world_from_cam().translation() - truth.translation()).norm(), 0.01);
  Mesh mesh;
  f.pipeline.extract_mesh(mesh);
  EXPECT_GT(mesh.triangles.size(), 100u);
}

}  // namespace
}  // namespace sf::pipe
