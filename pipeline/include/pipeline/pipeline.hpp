#pragma once
// The KinectFusion pipeline: one call per depth frame.
//   preprocess -> pyramid -> vertex/normal maps -> track (ICP vs model) -> integrate -> raycast
// Two engines run the same stages (PipelineConfig::kernels): the fixed engine (uint16 depth,
// int16 TSDF kernels with SIMD paths, pipeline/fixed/) and the float reference that each of its
// kernels is checked against. Only the chosen engine's buffers are allocated, all in init();
// process() never allocates.
#include <array>
#include <chrono>
#include <cstddef>
#include <string>

#include "pipeline/config.hpp"
#include "pipeline/deadline.hpp"
#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/fixed/icp_fast.hpp"
#include "pipeline/fixed/maps_fast.hpp"
#include "pipeline/fixed/preprocess_u16.hpp"
#include "pipeline/fixed/pyramid_u16.hpp"
#include "pipeline/icp.hpp"
#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/mesh.hpp"
#include "pipeline/preprocess.hpp"
#include "pipeline/pyramid.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

struct StageTimes {
  double preprocess_ms = 0;  // crop, reduce, filter, pyramid, vertex/normal maps
  double track_ms = 0;
  double integrate_ms = 0;
  double raycast_ms = 0;
  double total_ms = 0;
};

struct FrameResult {
  TrackResult track;  // state ok on the first frame, which defines the world
  bool integrated = false;
  bool raycast = false;    // the model maps were raycast from this frame's pose
  int deadline_level = 0;  // the deadline policy's level for this frame (0 = full rate)
  StageTimes times;
};

// Time added to what a stage is measured to take, whenever it runs: how tests make a stage slow
// for the deadline policy, the same on any machine (a real sleep would race the machine's own
// speed: a sanitizer build or an emulator is many times slower).
struct StageDelays {
  double preprocess_ms = 0, track_ms = 0, integrate_ms = 0, raycast_ms = 0;
};

// The stages of process(), for a StageProbe.
enum class Stage { preprocess, track, integrate, raycast };
// Called as each stage of process() ends (a stage that does not run is not reported). For
// instruments that need exact stage boundaries: tests/insn marks them for the qemu counter.
using StageProbe = void (*)(Stage ended);

class Pipeline {
 public:
  // input: intrinsics and size of the frames process() will get. False, with a one-line
  // reason in *error, for sizes that do not fit the config.
  bool init(const PipelineConfig& config, const Intrinsics& input, std::string* error);
  // Empties the model and starts again at the identity pose, without reallocating.
  void reset();

  FrameResult process(DepthView depth_mm);

  // World = the first camera's frame.
  Pose T_world_from_cam() const { return T_world_from_volume_ * T_volume_from_cam_; }
  const Pose& T_world_from_volume() const { return T_world_from_volume_; }
  // The mesh of the model's zero level set, in world coordinates. Allocates: call on STOP.
  void extract_mesh(Mesh& out) const;

  const TsdfVolume& volume() const { return volume_; }
  const PipelineConfig& config() const { return config_; }
  const Intrinsics& compute_intrinsics() const { return K_compute_; }
  const SurfaceMaps& model_maps() const { return model_.levels[0]; }
  std::size_t memory_bytes() const;
  std::size_t frames_integrated() const { return frames_integrated_; }
  // The share of the volume's 8x8x8-voxel bricks that hold an observed voxel at or behind the
  // surface (SDF <= 0), 0..1: how much of the volume the model fills. No allocation; the fixed
  // engine reads its brick grid, the float reference scans the voxels (status rate only).
  float surface_brick_fraction() const;
  const DeadlinePolicy& deadline() const { return deadline_; }
  // What runs the frames, as the run report's `kernels` says it: "float-ref", "fixed-avx2", ...
  const char* kernels_name() const;
  // For tests of the deadline policy: every later frame's stages are measured this much slower.
  void set_stage_delays_for_test(const StageDelays& delays) { test_delays_ = delays; }
  // nullptr (the default) for none.
  void set_stage_probe(StageProbe fn) { stage_probe_ = fn; }

 private:
  // When process()'s stages ended; a stage that did not run ends where the one before it did.
  struct StageClock {
    std::chrono::steady_clock::time_point start, preprocessed, tracked, integrated, raycast;
  };

  bool fixed() const { return config_.kernels == KernelEngine::fixed; }
  bool init_engine(const Intrinsics& input, std::string* error);
  // The steps of process() (pipeline.cpp).
  TrackResult start_model() const;                 // the first frame: whether it has the depth to start on
  TrackResult track_frame(const FramePlan& plan);  // later frames: ICP, or a search while lost
  // Integrates and raycasts as plan says (neither while lost; both on the first frame).
  void update_model(const FramePlan& plan, bool first, FrameResult& result, StageClock& clock);
  // The stage times into result, and the frame's cost into the deadline policy.
  void record_times(const FramePlan& plan, bool first, const StageClock& clock, FrameResult& result);
  // The engine-specific stages (pipeline_stages.cpp).
  bool preprocess_stage(DepthView depth_mm);  // fills live_
  TrackResult track_stage(const Pose& guess, const IcpConfig& icp);
  // A lost frame: ICP from starts around the last good pose; the best one (pipeline.cpp).
  TrackResult search_stage(const IcpConfig& icp);
  void integrate_stage();
  void raycast_stage();  // fills model_ from T_volume_from_cam_
  void probe(Stage ended) const {
    if (stage_probe_ != nullptr) stage_probe_(ended);
  }

  PipelineConfig config_;
  Intrinsics K_compute_;
  SimdPath simd_ = SimdPath::scalar;
  // float reference engine
  Preprocessor preprocessor_;
  DepthPyramid depth_pyramid_;
  // fixed engine
  PreprocessorU16 preprocessor_u16_;
  DepthPyramidU16 depth_pyramid_u16_;
  std::array<VertexLut, MapPyramid::kLevels> vertex_luts_;
  IcpFast icp_fast_;
  BrickGrid bricks_;
  // both
  MapPyramid live_;
  MapPyramid model_;
  TsdfVolume volume_;
  Pose T_world_from_volume_ = Pose::Identity();
  Pose T_volume_from_cam_ = Pose::Identity();
  Pose T_volume_from_model_cam_ = Pose::Identity();  // where model_ was raycast from
  Pose velocity_ = Pose::Identity();                 // last frame's motion, cam_prev_from_cam
  int lost_streak_ = 0;                              // frames lost in a row
  bool model_at_last_pose_ = true;                   // model_ was raycast from T_volume_from_cam_
  DeadlinePolicy deadline_;
  StageDelays test_delays_;
  StageProbe stage_probe_ = nullptr;
  std::size_t frames_integrated_ = 0;
};

}  // namespace sf::pipe
