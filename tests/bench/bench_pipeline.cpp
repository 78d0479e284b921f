// Google Benchmark of the float reference pipeline, stage by stage, and of the whole pipeline on
// each engine (/0 float reference, /1 fixed scalar, /2 fixed SIMD), at the default compute
// resolution (320x240 from 640x480 input) and the default 8 m volume. The fixed engine's
// kernels, stage by stage, are in bench_fixed_*.cpp.
//
// Inputs are real-looking frames: the synthetic "tabletop" scene with the Kinect v1 noise model,
// rendered once before any timed loop. The model used by track/raycast/mesh is the TSDF of the
// first kWarmupFrames fused at their ground-truth poses, so the stages see a populated volume.
// Timed loops cycle through the next frames, forward then backward, so the camera keeps moving
// smoothly for as many iterations as a run needs. BM_PipelineProcessTumClip does the same on the
// shipped real clip data/tum_fr1_rpy_clip, found from the current directory, or skips.
//
// These report, they don't gate. Runs are kept short: the board and the dev machines have 2 cores.
#include <array>
#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "hal/depth_sensor.hpp"
#include "hal/replay/depth_sensor_tum.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"
#include "pipeline/config.hpp"
#include "pipeline/icp.hpp"
#include "pipeline/integrate.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/marching_cubes.hpp"
#include "pipeline/mesh.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/preprocess.hpp"
#include "pipeline/pyramid.hpp"
#include "pipeline/raycast.hpp"
#include "pipeline/volume.hpp"

namespace sf::bench {
namespace {

constexpr const char* kSyntheticUri = "synthetic:tabletop";
constexpr const char* kTumClipDir = "data/tum_fr1_rpy_clip";
constexpr std::size_t kWarmupFrames = 8;  // fused into the model before any timed loop
constexpr std::size_t kLoopFrames = 24;   // what the timed loops cycle through
constexpr std::size_t kFrames = kWarmupFrames + kLoopFrames;

// The i-th frame a timed loop uses: kWarmupFrames .. kFrames-1 and back again, so consecutive
// iterations are consecutive (or repeated, at the turns) camera poses.
std::size_t loop_frame(std::size_t i) {
  const std::size_t period = 2 * kLoopFrames;
  const std::size_t k = i % period;
  return kWarmupFrames + (k < kLoopFrames ? k : period - 1 - k);
}

// Frames of one source, raw and preprocessed, with the ground-truth pose of each in the
// volume frame that Pipeline uses (first camera at VolumeConfig::first_camera_at).
struct Sequence {
  std::string error;  // non-empty: the source could not be read; benchmarks skip with it
  pipe::PipelineConfig config;
  pipe::Intrinsics K_input;
  pipe::Intrinsics K_compute;
  std::vector<pipe::DepthImage> depth_mm;
  std::vector<pipe::Image<float>> depth_m;     // Preprocessor::depth_m(): what integrate() takes
  std::vector<pipe::Image<float>> filtered_m;  // Preprocessor::filtered_m(): what the pyramid takes
  std::vector<pipe::Pose> T_volume_from_cam;   // meaningful only for a source with ground truth
};

void load_sequence(hal::DepthSensor& sensor, std::string_view uri, std::size_t frames, Sequence& seq) {
  if (Status s = sensor.open(uri); !s) {
    seq.error = std::string(uri) + ": " + s.message();
    return;
  }
  if (Status s = sensor.intrinsics(seq.K_input); !s) {
    seq.error = std::string(uri) + ": " + s.message();
    return;
  }
  pipe::Pipeline probe;  // the pipeline's own derivation of the compute intrinsics
  if (!probe.init(seq.config, seq.K_input, &seq.error)) return;
  seq.K_compute = probe.compute_intrinsics();

  pipe::Preprocessor pre;
  if (!pre.init(seq.config.preprocess, seq.K_input.width, seq.K_input.height, seq.config.compute_width,
                seq.config.compute_height, &seq.error))
    return;
  pipe::Pose T_volume_from_first = pipe::Pose::Identity();
  T_volume_from_first.translation() =
      seq.config.volume.first_camera_at.cwiseProduct(seq.config.volume.size_m).cast<double>();
  pipe::Pose T_first_from_world = pipe::Pose::Identity();

  hal::DepthFrame slot;
  slot.allocate(sensor.mode());
  if (Status s = sensor.start(); !s) {
    seq.error = std::string(uri) + ": " + s.message();
    return;
  }
  for (std::size_t i = 0; i < frames; ++i) {
    if (Status s = sensor.read(slot); !s) {
      seq.error = std::string(uri) + ": frame " + std::to_string(i) + ": " + s.message();
      return;
    }
    if (!pre.run(slot.depth_mm.view())) {
      seq.error = std::string(uri) + ": frame " + std::to_string(i) + " does not fit the preprocessor";
      return;
    }
    seq.depth_mm.push_back(slot.depth_mm);
    seq.depth_m.push_back(pre.depth_m());
    seq.filtered_m.push_back(pre.filtered_m());
    if (i == 0) T_first_from_world = slot.T_world_from_cam_truth.inverse();
    seq.T_volume_from_cam.push_back(T_volume_from_first * T_first_from_world * slot.T_world_from_cam_truth);
  }
  (void)sensor.stop();
}

const Sequence& synthetic_sequence() {
  static const std::unique_ptr<Sequence> seq = [] {
    auto s = std::make_unique<Sequence>();
    hal::synthetic::SyntheticDepthSensor sensor;
    load_sequence(sensor, kSyntheticUri, kFrames, *s);
    return s;
  }();
  return *seq;
}

// The shipped real clip, looked for from the current directory and up to three levels above it
// (the binary is usually run from the project root or from build/<name>/tests).
const Sequence& tum_sequence() {
  static const std::unique_ptr<Sequence> seq = [] {
    auto s = std::make_unique<Sequence>();
    std::filesystem::path dir = kTumClipDir;
    for (int up = 0; up < 4 && !std::filesystem::is_directory(dir); ++up) dir = std::filesystem::path("..") / dir;
    if (!std::filesystem::is_directory(dir)) {
      s->error = std::string(kTumClipDir) + " not found from the current directory or 3 levels up";
      return s;
    }
    hal::replay::TumDepthSensor sensor;
    load_sequence(sensor, "tum:" + dir.string(), kFrames, *s);
    return s;
  }();
  return *seq;
}

// The model: the warm-up frames fused at their true poses into a volume of resolution^3.
const pipe::TsdfVolume& model_volume(int resolution) {
  static std::map<int, std::unique_ptr<pipe::TsdfVolume>> volumes;
  auto& volume = volumes[resolution];
  if (!volume) {
    const Sequence& seq = synthetic_sequence();
    volume = std::make_unique<pipe::TsdfVolume>();
    pipe::VolumeConfig config = seq.config.volume;
    config.resolution = Eigen::Vector3i::Constant(resolution);
    volume->init(config);
    volume->reset();
    for (std::size_t i = 0; i < kWarmupFrames; ++i)
      pipe::integrate(*volume, seq.depth_m[i].view(), seq.K_compute, seq.T_volume_from_cam[i]);
  }
  return *volume;
}

void compute_live_maps(const pipe::Image<float>& filtered_m, const Sequence& seq, pipe::DepthPyramid& pyramid,
                       pipe::MapPyramid& maps) {
  (void)pipe::build_pyramid(filtered_m.view(), seq.config.preprocess.bilateral_sigma_depth_m, pyramid);
  for (int level = 0; level < pipe::MapPyramid::kLevels; ++level) {
    pipe::SurfaceMaps& out = maps.levels[static_cast<std::size_t>(level)];
    pipe::compute_vertex_map(pyramid.levels[static_cast<std::size_t>(level)].view(),
                             pipe::level_intrinsics(seq.K_compute, level), out.vertices.view());
    pipe::compute_normal_map(out.vertices.view(), out.normals.view());
  }
}

void raycast_model(const pipe::TsdfVolume& volume, const Sequence& seq, const pipe::Pose& T_volume_from_cam,
                   pipe::MapPyramid& model) {
  pipe::raycast(volume, seq.K_compute, T_volume_from_cam, seq.config.preprocess.min_depth_m,
                seq.config.preprocess.max_depth_m, seq.config.raycast, model.levels[0]);
  for (std::size_t level = 1; level < pipe::MapPyramid::kLevels; ++level)
    pipe::downsample_maps(model.levels[level - 1], model.levels[level]);
}

std::int64_t pixels(const pipe::Intrinsics& K) { return static_cast<std::int64_t>(K.width) * K.height; }

bool skip_if_missing(benchmark::State& state, const Sequence& seq) {
  if (seq.error.empty()) return false;
  state.SkipWithError(seq.error.c_str());
  return true;
}

// --- preprocessing ---------------------------------------------------------------------------

// Crop, block reduction 640x480 -> 320x240, bilateral filter. Items: input pixels.
void BM_PreprocessorRun(benchmark::State& state) {
  const Sequence& seq = synthetic_sequence();
  if (skip_if_missing(state, seq)) return;
  pipe::Preprocessor pre;
  std::string error;
  if (!pre.init(seq.config.preprocess, seq.K_input.width, seq.K_input.height, seq.config.compute_width,
                seq.config.compute_height, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const bool ok = pre.run(seq.depth_mm[loop_frame(i++)].view());
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(pre.filtered_m().data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * pixels(seq.K_input));
}
BENCHMARK(BM_PreprocessorRun)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// The bilateral filter alone, on the reduced compute-resolution depth. Items: output pixels.
void BM_BilateralFilter(benchmark::State& state) {
  const Sequence& seq = synthetic_sequence();
  if (skip_if_missing(state, seq)) return;
  const pipe::BilateralParams params = pipe::bilateral_params(seq.config.preprocess);
  pipe::Image<float> out(seq.K_compute.width, seq.K_compute.height);
  std::size_t i = 0;
  for (auto _ : state) {
    const bool ok = pipe::bilateral_filter(seq.depth_m[loop_frame(i++)].view(), params, out.view());
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * pixels(seq.K_compute));
}
BENCHMARK(BM_BilateralFilter)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// build_pyramid plus vertex and normal maps at all 3 levels. Items: pixels over all levels.
void BM_PyramidAndMaps(benchmark::State& state) {
  const Sequence& seq = synthetic_sequence();
  if (skip_if_missing(state, seq)) return;
  pipe::DepthPyramid pyramid;
  std::string error;
  if (!pyramid.init(seq.K_compute.width, seq.K_compute.height, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  pipe::MapPyramid maps;
  maps.init(seq.K_compute.width, seq.K_compute.height);
  std::int64_t pixels_all_levels = 0;
  for (int level = 0; level < pipe::MapPyramid::kLevels; ++level)
    pixels_all_levels += pixels(pipe::level_intrinsics(seq.K_compute, level));
  std::size_t i = 0;
  for (auto _ : state) {
    compute_live_maps(seq.filtered_m[loop_frame(i++)], seq, pyramid, maps);
    benchmark::DoNotOptimize(maps.levels[0].normals.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * pixels_all_levels);
}
BENCHMARK(BM_PyramidAndMaps)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// --- tracking --------------------------------------------------------------------------------

// ICP of the first frame after the warm-up against the model raycast from the frame before,
// from a constant-velocity guess as Pipeline makes it. Items: live pixels at level 0.
void BM_Track(benchmark::State& state) {
  const Sequence& seq = synthetic_sequence();
  if (skip_if_missing(state, seq)) return;
  const pipe::TsdfVolume& volume = model_volume(256);
  const std::size_t live = kWarmupFrames;
  const pipe::Pose& T_prev = seq.T_volume_from_cam[live - 1];
  const pipe::Pose guess = T_prev * (seq.T_volume_from_cam[live - 2].inverse() * T_prev);

  pipe::DepthPyramid pyramid;
  std::string error;
  if (!pyramid.init(seq.K_compute.width, seq.K_compute.height, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  pipe::MapPyramid frame, model;
  frame.init(seq.K_compute.width, seq.K_compute.height);
  model.init(seq.K_compute.width, seq.K_compute.height);
  compute_live_maps(seq.filtered_m[live], seq, pyramid, frame);
  raycast_model(volume, seq, T_prev, model);

  pipe::TrackResult result;
  for (auto _ : state) {
    result = pipe::track(frame, model, seq.K_compute, T_prev, guess, seq.config.icp);
    benchmark::DoNotOptimize(result);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * pixels(seq.K_compute));
  state.counters["inliers"] = result.inliers;
  state.counters["icp_iters"] = result.iterations;
  state.counters["err_mm"] =
      1000.0 * (result.T_volume_from_cam.translation() - seq.T_volume_from_cam[live].translation()).norm();
  state.SetLabel(result.state == pipe::TrackingState::ok ? "ok" : std::string("LOST: ") + result.reason);
}
BENCHMARK(BM_Track)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// --- model -----------------------------------------------------------------------------------

// TSDF fusion of one frame into a copy of the model (arg: voxels per axis). Items: voxels.
void BM_Integrate(benchmark::State& state) {
  const Sequence& seq = synthetic_sequence();
  if (skip_if_missing(state, seq)) return;
  pipe::TsdfVolume volume = model_volume(static_cast<int>(state.range(0)));  // a copy: this one changes
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t f = loop_frame(i++);
    pipe::integrate(volume, seq.depth_m[f].view(), seq.K_compute, seq.T_volume_from_cam[f]);
    benchmark::DoNotOptimize(volume.sdf_data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(volume.voxel_count()));
}
BENCHMARK(BM_Integrate)->Arg(256)->Arg(128)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// Model vertex/normal maps at 320x240 from the last warm-up pose (arg: voxels per axis).
// Items: rays (pixels).
void BM_Raycast(benchmark::State& state) {
  const Sequence& seq = synthetic_sequence();
  if (skip_if_missing(state, seq)) return;
  const pipe::TsdfVolume& volume = model_volume(static_cast<int>(state.range(0)));
  const pipe::Pose& T_volume_from_cam = seq.T_volume_from_cam[kWarmupFrames - 1];
  pipe::SurfaceMaps maps;
  maps.init(seq.K_compute.width, seq.K_compute.height);
  for (auto _ : state) {
    pipe::raycast(volume, seq.K_compute, T_volume_from_cam, seq.config.preprocess.min_depth_m,
                  seq.config.preprocess.max_depth_m, seq.config.raycast, maps);
    benchmark::DoNotOptimize(maps.vertices.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * pixels(seq.K_compute));
  std::int64_t hits = 0;
  for (std::size_t p = 0; p < maps.vertices.size(); ++p) hits += maps.vertices.data()[p].allFinite() ? 1 : 0;
  state.counters["hit_frac"] = static_cast<double>(hits) / static_cast<double>(pixels(seq.K_compute));
}
BENCHMARK(BM_Raycast)->Arg(256)->Arg(128)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// Marching cubes over the whole model (arg: voxels per axis). Items: voxels. The mesh is reused,
// so after the first iteration its vectors no longer grow.
void BM_ExtractMesh(benchmark::State& state) {
  const Sequence& seq = synthetic_sequence();
  if (skip_if_missing(state, seq)) return;
  const pipe::TsdfVolume& volume = model_volume(static_cast<int>(state.range(0)));
  pipe::Mesh mesh;
  for (auto _ : state) {
    pipe::extract_mesh(volume, mesh);
    benchmark::DoNotOptimize(mesh.triangles.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(volume.voxel_count()));
  state.counters["triangles"] = static_cast<double>(mesh.triangles.size());
}
BENCHMARK(BM_ExtractMesh)->Arg(256)->Arg(128)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// --- whole frame -----------------------------------------------------------------------------

// Pipeline::process() on consecutive frames of a sequence, after the warm-up frames. The
// pipeline is kept between runs (repetitions go on with the same model rather than paying for
// the warm-up again). Items: frames. Counters: mean per-stage ms and the share of lost frames.
struct WarmPipeline {
  pipe::Pipeline pipeline;
  std::size_t next = 0;  // loop_frame() index of the next frame
  std::string error;
};

// The whole pipeline's engines, as the benchmark argument: side by side in one run.
enum Engine : int { kFloatRef = 0, kFixedScalar = 1, kFixedSimd = 2 };

pipe::PipelineConfig engine_config(const pipe::PipelineConfig& base, int engine) {
  pipe::PipelineConfig config = base;
  config.kernels = engine == kFloatRef ? pipe::KernelEngine::float_ref : pipe::KernelEngine::fixed;
  config.force_scalar = engine == kFixedScalar;
  return config;
}

WarmPipeline& warm_pipeline(const Sequence& seq, int engine) {
  static std::map<std::pair<const Sequence*, int>, std::unique_ptr<WarmPipeline>> pipelines;
  auto& warm = pipelines[{&seq, engine}];
  if (!warm) {
    warm = std::make_unique<WarmPipeline>();
    if (warm->pipeline.init(engine_config(seq.config, engine), seq.K_input, &warm->error))
      for (std::size_t i = 0; i < kWarmupFrames; ++i) (void)warm->pipeline.process(seq.depth_mm[i].view());
  }
  return *warm;
}

void run_pipeline(benchmark::State& state, const Sequence& seq) {
  if (skip_if_missing(state, seq)) return;
  WarmPipeline& warm = warm_pipeline(seq, static_cast<int>(state.range(0)));
  if (!warm.error.empty()) {
    state.SkipWithError(warm.error.c_str());
    return;
  }
  state.SetLabel(warm.pipeline.kernels_name());
  pipe::StageTimes sum;
  double lost = 0;
  for (auto _ : state) {
    const pipe::FrameResult r = warm.pipeline.process(seq.depth_mm[loop_frame(warm.next++)].view());
    benchmark::DoNotOptimize(r);
    sum.preprocess_ms += r.times.preprocess_ms;
    sum.track_ms += r.times.track_ms;
    sum.integrate_ms += r.times.integrate_ms;
    sum.raycast_ms += r.times.raycast_ms;
    lost += r.track.state == pipe::TrackingState::ok ? 0.0 : 1.0;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  const auto mean = benchmark::Counter::kAvgIterations;
  state.counters["pre_ms"] = benchmark::Counter(sum.preprocess_ms, mean);
  state.counters["track_ms"] = benchmark::Counter(sum.track_ms, mean);
  state.counters["integ_ms"] = benchmark::Counter(sum.integrate_ms, mean);
  state.counters["ray_ms"] = benchmark::Counter(sum.raycast_ms, mean);
  state.counters["lost_frac"] = benchmark::Counter(lost, mean);
}

void BM_PipelineProcess(benchmark::State& state) { run_pipeline(state, synthetic_sequence()); }
BENCHMARK(BM_PipelineProcess)
    ->Arg(kFloatRef)
    ->Arg(kFixedScalar)
    ->Arg(kFixedSimd)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

void BM_PipelineProcessTumClip(benchmark::State& state) { run_pipeline(state, tum_sequence()); }
BENCHMARK(BM_PipelineProcessTumClip)
    ->Arg(kFloatRef)
    ->Arg(kFixedScalar)
    ->Arg(kFixedSimd)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace
}  // namespace sf::bench
