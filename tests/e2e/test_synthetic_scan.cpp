// End to end on the built-in synthetic scenes, in process: trajectory error against the
// rendered ground truth, and mesh error against the scene's analytic signed distance.
#include <gtest/gtest.h>

#include "base/allocation_counter.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"
#include "pipeline/pipeline.hpp"
#include "trajectory_error.hpp"

namespace sf::testing {
namespace {

struct ScanOutcome {
  double ate_m = 0;
  double mean_mesh_error_m = 0;
  double voxel_m = 0;
  std::size_t frames = 0, tracked = 0, triangles = 0;
  std::uint64_t allocations = 0;
};

ScanOutcome scan_synthetic(const std::string& uri, const pipe::PipelineConfig& config) {
  ScanOutcome out;
  hal::synthetic::SyntheticDepthSensor sensor;
  EXPECT_TRUE(sensor.open(uri).is_ok());
  pipe::Intrinsics K;
  EXPECT_TRUE(sensor.intrinsics(K).is_ok());
  hal::DepthFrame slot;
  slot.allocate(sensor.mode());
  pipe::Pipeline pipeline;
  std::string error;
  EXPECT_TRUE(pipeline.init(config, K, &error)) << error;
  EXPECT_TRUE(sensor.start().is_ok());
  std::vector<Eigen::Vector3d> truth, estimate;
  pipe::Pose T_scene_from_world = pipe::Pose::Identity();
  while (sensor.read(slot).is_ok()) {
    AllocationScope scope;
    const pipe::FrameResult r = pipeline.process(slot.depth_mm.view());
    out.allocations += scope.count();
    out.tracked += r.track.state == pipe::TrackingState::ok;
    if (out.frames++ == 0) T_scene_from_world = slot.T_world_from_cam_truth;  // world = first camera
    truth.push_back(slot.T_world_from_cam_truth.translation());
    estimate.push_back(pipeline.T_world_from_cam().translation());
  }
  out.ate_m = ate_rmse(truth, estimate);
  pipe::Mesh mesh;
  pipeline.extract_mesh(mesh);
  out.triangles = mesh.triangles.size();
  double sum = 0;
  for (const auto& v : mesh.vertices)
    sum += std::abs(sensor.scene().signed_distance(T_scene_from_world * v.cast<double>()));
  out.mean_mesh_error_m = mesh.vertices.empty() ? 1e9 : sum / static_cast<double>(mesh.vertices.size());
  out.voxel_m = pipeline.volume().voxel_size().maxCoeff();
  return out;
}

// The object-scanning volume (config/object.toml's shape): 3 m in front of the first camera.
// 128^3 keeps the run short; the criteria scale with the voxel.
pipe::PipelineConfig test_config() {
  pipe::PipelineConfig config;
  config.volume.resolution = {128, 128, 128};
  config.volume.size_m = {3.0f, 3.0f, 3.0f};
  config.volume.first_camera_at = {0.5f, 0.5f, -0.1f};
  config.volume.truncation_m = 0.06f;
  return config;
}

TEST(SyntheticScan, TabletopTracksWithin5mmAteAndMeshWithinHalfAVoxel) {
  const ScanOutcome r = scan_synthetic("synthetic:tabletop?frames=60", test_config());
  EXPECT_EQ(r.frames, 60u);
  EXPECT_EQ(r.tracked, r.frames);
  EXPECT_LE(r.ate_m, 0.005);
  EXPECT_GT(r.triangles, 1000u);
  EXPECT_LE(r.mean_mesh_error_m, 0.5 * r.voxel_m);
  EXPECT_EQ(r.allocations, 0u) << "the per-frame path allocated";
}

TEST(SyntheticScan, TurntableTracksWithin5mmAteAndMeshWithinHalfAVoxel) {
  const ScanOutcome r = scan_synthetic("synthetic:turntable?frames=60", test_config());
  EXPECT_EQ(r.tracked, r.frames);
  EXPECT_LE(r.ate_m, 0.005);
  EXPECT_LE(r.mean_mesh_error_m, 0.5 * r.voxel_m);
}

// The accuracy target for the fixed engine: its trajectory and mesh errors within 10%
// of the float reference's on the same frames (plus a floor of a tenth of a millimetre, below
// which both are noise-free and the ratio means nothing).
TEST(SyntheticScan, FixedEngineMatchesTheFloatReferenceWithin10Percent) {
  pipe::PipelineConfig fixed = test_config();
  pipe::PipelineConfig reference = test_config();
  reference.kernels = pipe::KernelEngine::float_ref;
  const ScanOutcome f = scan_synthetic("synthetic:tabletop?frames=40", fixed);
  const ScanOutcome r = scan_synthetic("synthetic:tabletop?frames=40", reference);
  std::printf("tabletop, 40 frames: ATE fixed %.5f m, float %.5f m; mean mesh error fixed %.5f m, float %.5f m\n",
              f.ate_m, r.ate_m, f.mean_mesh_error_m, r.mean_mesh_error_m);
  EXPECT_EQ(f.tracked, f.frames);
  EXPECT_EQ(f.allocations, 0u);
  EXPECT_LE(f.ate_m, 1.10 * r.ate_m + 1e-4);
  EXPECT_LE(f.mean_mesh_error_m, 1.10 * r.mean_mesh_error_m + 1e-4);
}

}  // namespace
}  // namespace sf::testing
