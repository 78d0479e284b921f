// Google Benchmark of the fixed engine's volume kernels beside the float reference, on the same
// inputs: TSDF integration, raycast and marching cubes. Float reference, fixed scalar and fixed
// SIMD (the best path this CPU has) side by side.
//
// Inputs are made as in bench_pipeline.cpp: synthetic "tabletop" frames (640x480 in, 320x240
// compute, Kinect v1 noise model), preprocessed once; the model is the first kWarmupFrames fused at
// their ground-truth poses by the float integrate (the q15 kernels get the same volume and a
// BrickGrid rebuilt from it). Two volumes: the default 8 m room volume and config/object.toml's
// 1.5 m object volume (6 mm voxels, 2 cm truncation, 2 m depth limit). The q15 integrate takes
// millimetres: the preprocessor's unfiltered depth_m(), rounded to mm.
//
// These report, they don't gate.
#include <cmath>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "hal/depth_sensor.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"
#include "pipeline/config.hpp"
#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/fixed/integrate_q15.hpp"
#include "pipeline/fixed/marching_cubes_q15.hpp"
#include "pipeline/fixed/raycast_q15.hpp"
#include "pipeline/integrate.hpp"
#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/marching_cubes.hpp"
#include "pipeline/mesh.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/preprocess.hpp"
#include "pipeline/raycast.hpp"
#include "pipeline/volume.hpp"

namespace sf::bench {
namespace {

constexpr std::size_t kWarmupFrames = 8;
constexpr std::size_t kLoopFrames = 24;
constexpr std::size_t kFrames = kWarmupFrames + kLoopFrames;

std::size_t loop_frame(std::size_t i) {
  const std::size_t period = 2 * kLoopFrames;
  const std::size_t k = i % period;
  return kWarmupFrames + (k < kLoopFrames ? k : period - 1 - k);
}

enum class Scene { room, object };

struct Sequence {
  std::string error;
  pipe::PipelineConfig config;
  pipe::Intrinsics K_compute;
  std::vector<pipe::Image<float>> depth_m;
  std::vector<pipe::DepthImage> depth_mm;  // depth_m rounded to mm, compute resolution
  std::vector<pipe::Pose> T_volume_from_cam;
  pipe::TsdfVolume model;  // the warm-up frames, float integrate
  pipe::BrickGrid bricks;  // rebuilt from model
};

pipe::PipelineConfig config_for(Scene scene) {
  pipe::PipelineConfig config;
  if (scene == Scene::object) {  // config/object.toml
    config.preprocess.max_depth_m = 2.0f;
    config.volume.resolution = Eigen::Vector3i::Constant(256);
    config.volume.size_m = Eigen::Vector3f::Constant(1.5f);
    config.volume.truncation_m = 0.02f;
    config.volume.first_camera_at = Eigen::Vector3f(0.5f, 0.5f, -0.2f);
  }
  return config;
}

void load(Scene scene, Sequence& seq) {
  seq.config = config_for(scene);
  hal::synthetic::SyntheticDepthSensor sensor;
  const std::string uri = "synthetic:tabletop";
  pipe::Intrinsics K_input;
  if (Status s = sensor.open(uri); !s) {
    seq.error = uri + ": " + s.message();
    return;
  }
  if (Status s = sensor.intrinsics(K_input); !s) {
    seq.error = uri + ": " + s.message();
    return;
  }
  pipe::Pipeline probe;
  if (!probe.init(seq.config, K_input, &seq.error)) return;
  seq.K_compute = probe.compute_intrinsics();
  pipe::Preprocessor pre;
  if (!pre.init(seq.config.preprocess, K_input.width, K_input.height, seq.config.compute_width,
                seq.config.compute_height, &seq.error))
    return;
  pipe::Pose T_volume_from_first = pipe::Pose::Identity();
  T_volume_from_first.translation() =
      seq.config.volume.first_camera_at.cwiseProduct(seq.config.volume.size_m).cast<double>();
  pipe::Pose T_first_from_world = pipe::Pose::Identity();
  hal::DepthFrame slot;
  slot.allocate(sensor.mode());
  if (Status s = sensor.start(); !s) {
    seq.error = uri + ": " + s.message();
    return;
  }
  for (std::size_t i = 0; i < kFrames; ++i) {
    if (Status s = sensor.read(slot); !s) {
      seq.error = uri + ": frame " + std::to_string(i) + ": " + s.message();
      return;
    }
    if (!pre.run(slot.depth_mm.view())) {
      seq.error = uri + ": frame " + std::to_string(i) + " does not fit the preprocessor";
      return;
    }
    seq.depth_m.push_back(pre.depth_m());
    pipe::DepthImage mm(pre.depth_m().width(), pre.depth_m().height());
    for (std::size_t p = 0; p < mm.size(); ++p)
      mm.data()[p] = static_cast<std::uint16_t>(std::lround(pre.depth_m().data()[p] * 1000.0f));
    seq.depth_mm.push_back(std::move(mm));
    if (i == 0) T_first_from_world = slot.T_world_from_cam_truth.inverse();
    seq.T_volume_from_cam.push_back(T_volume_from_first * T_first_from_world * slot.T_world_from_cam_truth);
  }
  (void)sensor.stop();
  seq.model.init(seq.config.volume);
  for (std::size_t i = 0; i < kWarmupFrames; ++i)
    pipe::integrate(seq.model, seq.depth_m[i].view(), seq.K_compute, seq.T_volume_from_cam[i]);
  seq.bricks.init(seq.model);
  seq.bricks.rebuild(seq.model);
}

const Sequence& sequence(Scene scene) {
  static std::map<Scene, std::unique_ptr<Sequence>> cache;
  auto& seq = cache[scene];
  if (!seq) {
    seq = std::make_unique<Sequence>();
    load(scene, *seq);
  }
  return *seq;
}

bool skip_if_missing(benchmark::State& state, const Sequence& seq) {
  if (seq.error.empty()) return false;
  state.SkipWithError(seq.error.c_str());
  return true;
}

pipe::SimdPath simd_path() { return pipe::best_simd_path(false); }
std::int64_t pixels(const pipe::Intrinsics& K) { return static_cast<std::int64_t>(K.width) * K.height; }

// --- integrate ---------------------------------------------------------------------------------
// Arg 0: room, 1: object. Items: voxels of the volume.

void BM_IntegrateFloatRef(benchmark::State& state) {
  const Sequence& seq = sequence(static_cast<Scene>(state.range(0)));
  if (skip_if_missing(state, seq)) return;
  pipe::TsdfVolume volume = seq.model;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t f = loop_frame(i++);
    pipe::integrate(volume, seq.depth_m[f].view(), seq.K_compute, seq.T_volume_from_cam[f]);
    benchmark::DoNotOptimize(volume.sdf_data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * volume.voxel_count()));
}

void integrate_q15(benchmark::State& state, pipe::SimdPath path) {
  const Sequence& seq = sequence(static_cast<Scene>(state.range(0)));
  if (skip_if_missing(state, seq)) return;
  pipe::TsdfVolume volume = seq.model;
  pipe::BrickGrid bricks = seq.bricks;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t f = loop_frame(i++);
    pipe::tsdf_integrate_q15(volume, bricks, seq.depth_mm[f].view(), seq.K_compute, seq.T_volume_from_cam[f],
                             seq.config.preprocess.min_depth_m, seq.config.preprocess.max_depth_m, path);
    benchmark::DoNotOptimize(volume.sdf_data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * volume.voxel_count()));
  state.SetLabel(pipe::to_string(path));
}
void BM_IntegrateQ15Scalar(benchmark::State& state) { integrate_q15(state, pipe::SimdPath::scalar); }
void BM_IntegrateQ15Simd(benchmark::State& state) { integrate_q15(state, simd_path()); }

// --- raycast -----------------------------------------------------------------------------------
// From the last warm-up pose, as bench_pipeline.cpp's BM_Raycast, so that hit_frac compares.
// Items: rays.

void count_hits(benchmark::State& state, const pipe::SurfaceMaps& maps, const Sequence& seq) {
  std::int64_t hits = 0;
  for (std::size_t p = 0; p < maps.vertices.size(); ++p) hits += maps.vertices.data()[p].allFinite() ? 1 : 0;
  state.counters["hit_frac"] = static_cast<double>(hits) / static_cast<double>(pixels(seq.K_compute));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * pixels(seq.K_compute));
}

void BM_RaycastFloatRef(benchmark::State& state) {
  const Sequence& seq = sequence(static_cast<Scene>(state.range(0)));
  if (skip_if_missing(state, seq)) return;
  pipe::SurfaceMaps maps;
  maps.init(seq.K_compute.width, seq.K_compute.height);
  for (auto _ : state) {
    pipe::raycast(seq.model, seq.K_compute, seq.T_volume_from_cam[kWarmupFrames - 1], seq.config.preprocess.min_depth_m,
                  seq.config.preprocess.max_depth_m, seq.config.raycast, maps);
    benchmark::DoNotOptimize(maps.vertices.data());
    benchmark::ClobberMemory();
  }
  count_hits(state, maps, seq);
}

// hinted: with the last warm-up frame's depth as the ray depth hint, as the pipeline raycasts.
// bounded: with the tile depth bound from the bricks (as the pipeline raycasts).
void raycast_q15(benchmark::State& state, pipe::SimdPath path, bool hinted, bool bounded = true) {
  const Sequence& seq = sequence(static_cast<Scene>(state.range(0)));
  if (skip_if_missing(state, seq)) return;
  pipe::SurfaceMaps maps;
  maps.init(seq.K_compute.width, seq.K_compute.height);
  const pipe::RayDepthHint hint{seq.depth_mm[kWarmupFrames - 1].view(), 0.001f};
  pipe::RaycastQ15Stats stats;
  for (auto _ : state) {
    stats = pipe::raycast_q15(seq.model, seq.bricks, seq.K_compute, seq.T_volume_from_cam[kWarmupFrames - 1],
                              seq.config.preprocess.min_depth_m, seq.config.preprocess.max_depth_m, seq.config.raycast,
                              maps, path, hinted ? &hint : nullptr, bounded);
    benchmark::DoNotOptimize(maps.vertices.data());
    benchmark::ClobberMemory();
  }
  count_hits(state, maps, seq);
  if (hinted) {
    state.counters["hinted_frac"] = static_cast<double>(stats.hinted) / static_cast<double>(pixels(seq.K_compute));
    state.counters["no_depth_in_tile_frac"] =
        static_cast<double>(stats.no_depth_in_tile) / static_cast<double>(pixels(seq.K_compute));
  }
  if (bounded)
    state.counters["bounded_out_frac"] =
        static_cast<double>(stats.bounded_out) / static_cast<double>(pixels(seq.K_compute));
  state.SetLabel(pipe::to_string(path));
}
void BM_RaycastQ15Scalar(benchmark::State& state) { raycast_q15(state, pipe::SimdPath::scalar, false); }
void BM_RaycastQ15Simd(benchmark::State& state) { raycast_q15(state, simd_path(), false); }
void BM_RaycastQ15Hinted(benchmark::State& state) { raycast_q15(state, simd_path(), true); }
void BM_RaycastQ15HintedUnbounded(benchmark::State& state) { raycast_q15(state, simd_path(), true, false); }

// --- marching cubes ----------------------------------------------------------------------------
// The whole warm-up model. Items: voxels. The mesh is reused between iterations.

void BM_ExtractMeshFloatRef(benchmark::State& state) {
  const Sequence& seq = sequence(static_cast<Scene>(state.range(0)));
  if (skip_if_missing(state, seq)) return;
  pipe::Mesh mesh;
  for (auto _ : state) {
    pipe::extract_mesh(seq.model, mesh);
    benchmark::DoNotOptimize(mesh.triangles.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * seq.model.voxel_count()));
  state.counters["triangles"] = static_cast<double>(mesh.triangles.size());
}

void BM_ExtractMeshQ15(benchmark::State& state) {
  const Sequence& seq = sequence(static_cast<Scene>(state.range(0)));
  if (skip_if_missing(state, seq)) return;
  pipe::Mesh mesh;
  for (auto _ : state) {
    pipe::extract_mesh_q15(seq.model, mesh);
    benchmark::DoNotOptimize(mesh.triangles.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * seq.model.voxel_count()));
  state.counters["triangles"] = static_cast<double>(mesh.triangles.size());
}

BENCHMARK(BM_IntegrateFloatRef)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_IntegrateQ15Scalar)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_IntegrateQ15Simd)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_RaycastFloatRef)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_RaycastQ15Scalar)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_RaycastQ15Simd)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_RaycastQ15Hinted)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_RaycastQ15HintedUnbounded)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_ExtractMeshFloatRef)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK(BM_ExtractMeshQ15)->ArgName("object")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(0.5);

}  // namespace
}  // namespace sf::bench
