#include <vector>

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

std::vector<Stage> g_stages_seen;  // a StageProbe is a plain function pointer
void record_stage(Stage ended) { g_stages_seen.push_back(ended); }

TEST(Pipeline, TheStageProbeSeesEachStageThatRunsInOrder) {
  PipelineFixture f;
  g_stages_seen.clear();
  f.pipeline.set_stage_probe(&record_stage);
  f.depth_mm.fill(0);
  (void)f.pipeline.process(f.depth_mm.view());  // blank: nothing to track or integrate
  EXPECT_EQ(g_stages_seen, std::vector<Stage>({Stage::preprocess}));
  g_stages_seen.clear();
  f.render(Pose::Identity());
  (void)f.pipeline.process(f.depth_mm.view());  // the first frame starts the model: no tracking
  EXPECT_EQ(g_stages_seen, std::vector<Stage>({Stage::preprocess, Stage::integrate, Stage::raycast}));
  g_stages_seen.clear();
  f.render(testing::small_motion(1.0, {0, 1, 0}, {0.01, 0, 0}));
  (void)f.pipeline.process(f.depth_mm.view());
  EXPECT_EQ(g_stages_seen, std::vector<Stage>({Stage::preprocess, Stage::track, Stage::integrate, Stage::raycast}));
  f.pipeline.set_stage_probe(nullptr);
  g_stages_seen.clear();
  (void)f.pipeline.process(f.depth_mm.view());
  EXPECT_TRUE(g_stages_seen.empty());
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

TEST(Pipeline, BothEnginesSeeTheSameShareOfBricksHoldingSurface) {
  float share[2] = {0, 0};
  for (int e = 0; e < 2; ++e) {
    PipelineFixture f;
    f.config.kernels = e == 0 ? KernelEngine::fixed : KernelEngine::float_ref;
    std::string error;
    ASSERT_TRUE(f.pipeline.init(f.config, f.K, &error)) << error;
    EXPECT_EQ(f.pipeline.surface_brick_fraction(), 0.0f);  // nothing seen yet
    f.render(Pose::Identity());
    ASSERT_EQ(f.pipeline.process(f.depth_mm.view()).track.state, TrackingState::ok);
    share[e] = f.pipeline.surface_brick_fraction();
    EXPECT_GT(share[e], 0.0f);
    EXPECT_LT(share[e], 0.5f);  // a corner seen from one side: most bricks are empty space
  }
  EXPECT_NEAR(share[1], share[0], 0.25f * share[0]);
}

// Tracks `frames` steps of a pan, then shows `blank` empty frames while the camera turns by
// turn_deg (about y) and keeps panning, then the scene again until tracked. Returns how many
// frames it took to track again (-1: never, within the search's full round) and the final pose
// error in metres.
struct Recovery {
  int frames_to_recover = -1;
  double error_m = 1e9;
  int states_lost = 0;
};
Recovery lose_and_recover(PipelineFixture& f, int blank, double turn_deg) {
  const Pose step = testing::small_motion(0.8, {0.2, 1, 0}, {0.005, 0.002, 0.0});
  Pose truth = Pose::Identity();
  for (int i = 0; i < 5; ++i) {
    if (i > 0) truth = truth * step;
    f.render(truth);
    EXPECT_EQ(f.pipeline.process(f.depth_mm.view()).track.state, TrackingState::ok) << "frame " << i;
  }
  Recovery out;
  f.depth_mm.fill(0);
  for (int i = 0; i < blank; ++i) {
    truth = truth * step;
    out.states_lost += f.pipeline.process(f.depth_mm.view()).track.state == TrackingState::lost;
  }
  truth = truth * testing::small_motion(turn_deg, {0, 1, 0}, {0, 0, 0});
  f.render(truth);  // the camera holds still while it searches
  for (int k = 1; k <= 20 && out.frames_to_recover < 0; ++k) {
    const FrameResult r = f.pipeline.process(f.depth_mm.view());
    if (r.track.state == TrackingState::ok) out.frames_to_recover = k;
  }
  out.error_m = (f.pipeline.T_world_from_cam().translation() - truth.translation()).norm();
  return out;
}

TEST(Pipeline, TracksAgainAfterBlankFramesWhileTheCameraMoved) {
  PipelineFixture f;
  const Recovery r = lose_and_recover(f, 3, 0.0);
  EXPECT_EQ(r.states_lost, 3);
  EXPECT_GE(r.frames_to_recover, 1);
  EXPECT_LT(r.error_m, 0.01);
}

// From the last good pose alone, ICP slides along the corner's wall into a wrong pose 0.28 m
// off that passes every check (measured); the search's other starts find the right one.
TEST(Pipeline, SearchesAroundTheLastGoodPoseForATurnOneIcpCannotBridge) {
  PipelineFixture f;
  const Recovery r = lose_and_recover(f, 2, 9.0);
  EXPECT_EQ(r.frames_to_recover, 1);
  EXPECT_LT(r.error_m, 0.01) << "recovered after " << r.frames_to_recover << " frames";
}

TEST(Pipeline, ResetAfterALossTracksFromTheStartAgain) {
  PipelineFixture f;
  (void)lose_and_recover(f, 2, 0.0);
  f.pipeline.reset();
  f.render(Pose::Identity());
  EXPECT_EQ(f.pipeline.process(f.depth_mm.view()).track.reason, std::string("first frame"));
}

}  // namespace
}  // namespace sf::pipe
