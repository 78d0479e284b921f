// Google Benchmark of tracking: the float reference track() against the fast tracker's scalar
// and SIMD paths, on the same maps, at the default compute resolution (320x240) and ICP 4/5/10.
// Set-up as BM_Track in bench_pipeline.cpp: frames of synthetic:tabletop (and of the shipped
// clip data/tum_fr1_rpy_clip), a model fused from the first kWarmupFrames at their true poses
// and raycast from the last of them; the live frame is the next one, from a constant-velocity
// guess. Also downsample_maps, which makes the model's coarse levels every frame.
//
// Counters: inliers, icp_iters, err_mm (distance from the true pose), dpos_um / drot_udeg
// (distance from the float reference's pose). Reports, doesn't gate.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "hal/depth_sensor.hpp"
#include "hal/replay/depth_sensor_tum.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"
#include "pipeline/config.hpp"
#include "pipeline/fixed/icp_fast.hpp"
#include "pipeline/icp.hpp"
#include "pipeline/integrate.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/preprocess.hpp"
#include "pipeline/pyramid.hpp"
#include "pipeline/raycast.hpp"
#include "pipeline/volume.hpp"

namespace sf::bench {
namespace {

constexpr std::size_t kWarmupFrames = 8;

// One tracking problem: live maps, model maps, poses.
struct TrackCase {
  std::string error;
  pipe::PipelineConfig config;
  pipe::Intrinsics K;
  pipe::MapPyramid live, model;
  pipe::Pose T_prev, guess, T_true;
  pipe::TrackResult reference;  // the float reference's answer
};

void make_case(hal::DepthSensor& sensor, const std::string& uri, TrackCase& c) {
  pipe::Intrinsics K_input;
  if (Status s = sensor.open(uri); !s) {
    c.error = uri + ": " + s.message();
    return;
  }
  if (Status s = sensor.intrinsics(K_input); !s) {
    c.error = uri + ": " + s.message();
    return;
  }
  pipe::Pipeline probe;
  if (!probe.init(c.config, K_input, &c.error)) return;
  c.K = probe.compute_intrinsics();
  pipe::Preprocessor pre;
  if (!pre.init(c.config.preprocess, K_input.width, K_input.height, c.config.compute_width, c.config.compute_height,
                &c.error))
    return;
  pipe::TsdfVolume volume;
  volume.init(c.config.volume);
  volume.reset();
  pipe::Pose T_volume_from_first = pipe::Pose::Identity();
  T_volume_from_first.translation() =
      c.config.volume.first_camera_at.cwiseProduct(c.config.volume.size_m).cast<double>();
  pipe::Pose T_first_from_world = pipe::Pose::Identity();
  std::vector<pipe::Pose> poses;
  hal::DepthFrame slot;
  slot.allocate(sensor.mode());
  if (Status s = sensor.start(); !s) {
    c.error = uri + ": " + s.message();
    return;
  }
  pipe::DepthPyramid pyramid;
  if (!pyramid.init(c.K.width, c.K.height, &c.error)) return;
  c.live.init(c.K.width, c.K.height);
  c.model.init(c.K.width, c.K.height);
  for (std::size_t i = 0; i <= kWarmupFrames; ++i) {
    if (Status s = sensor.read(slot); !s) {
      c.error = uri + ": frame " + std::to_string(i) + ": " + s.message();
      return;
    }
    if (!pre.run(slot.depth_mm.view())) {
      c.error = uri + ": frame " + std::to_string(i) + " does not fit the preprocessor";
      return;
    }
    if (i == 0) T_first_from_world = slot.T_world_from_cam_truth.inverse();
    poses.push_back(T_volume_from_first * T_first_from_world * slot.T_world_from_cam_truth);
    if (i < kWarmupFrames) {
      pipe::integrate(volume, pre.depth_m().view(), c.K, poses.back());
      continue;
    }
    (void)pipe::build_pyramid(pre.filtered_m().view(), c.config.preprocess.bilateral_sigma_depth_m, pyramid);
    for (int level = 0; level < pipe::MapPyramid::kLevels; ++level) {
      pipe::SurfaceMaps& out = c.live.levels[static_cast<std::size_t>(level)];
      pipe::compute_vertex_map(pyramid.levels[static_cast<std::size_t>(level)].view(),
                               pipe::level_intrinsics(c.K, level), out.vertices.view());
      pipe::compute_normal_map(out.vertices.view(), out.normals.view());
    }
  }
  (void)sensor.stop();
  c.T_prev = poses[kWarmupFrames - 1];
  c.guess = c.T_prev * (poses[kWarmupFrames - 2].inverse() * c.T_prev);
  c.T_true = poses[kWarmupFrames];
  pipe::raycast(volume, c.K, c.T_prev, c.config.preprocess.min_depth_m, c.config.preprocess.max_depth_m,
                c.config.raycast, c.model.levels[0]);
  for (std::size_t level = 1; level < pipe::MapPyramid::kLevels; ++level)
    pipe::downsample_maps(c.model.levels[level - 1], c.model.levels[level]);
  c.reference = pipe::track(c.live, c.model, c.K, c.T_prev, c.guess, c.config.icp);
}

const TrackCase& synthetic_case() {
  static const std::unique_ptr<TrackCase> c = [] {
    auto out = std::make_unique<TrackCase>();
    hal::synthetic::SyntheticDepthSensor sensor;
    make_case(sensor, "synthetic:tabletop", *out);
    return out;
  }();
  return *c;
}

const TrackCase& tum_case() {
  static const std::unique_ptr<TrackCase> c = [] {
    auto out = std::make_unique<TrackCase>();
    std::filesystem::path dir = "data/tum_fr1_rpy_clip";
    for (int up = 0; up < 4 && !std::filesystem::is_directory(dir); ++up) dir = std::filesystem::path("..") / dir;
    if (!std::filesystem::is_directory(dir)) {
      out->error = "data/tum_fr1_rpy_clip not found from the current directory or 3 levels up";
      return out;
    }
    hal::replay::TumDepthSensor sensor;
    make_case(sensor, "tum:" + dir.string(), *out);
    return out;
  }();
  return *c;
}

void report(benchmark::State& state, const TrackCase& c, const pipe::TrackResult& r) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * c.K.width * c.K.height);
  state.counters["inliers"] = r.inliers;
  state.counters["icp_iters"] = r.iterations;
  state.counters["err_mm"] = 1000.0 * (r.T_volume_from_cam.translation() - c.T_true.translation()).norm();
  state.counters["dpos_um"] =
      1e6 * (r.T_volume_from_cam.translation() - c.reference.T_volume_from_cam.translation()).norm();
  state.counters["drot_udeg"] =
      1e6 * Eigen::AngleAxisd((r.T_volume_from_cam.inverse() * c.reference.T_volume_from_cam).linear()).angle() *
      180.0 / M_PI;
  state.SetLabel(r.state == pipe::TrackingState::ok ? "ok" : std::string("LOST: ") + r.reason);
}

void run_reference(benchmark::State& state, const TrackCase& c) {
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  pipe::TrackResult r;
  for (auto _ : state) {
    r = pipe::track(c.live, c.model, c.K, c.T_prev, c.guess, c.config.icp);
    benchmark::DoNotOptimize(r);
  }
  report(state, c, r);
}

// arg 0: scalar, 1: the best SIMD path of this CPU.
void run_fast(benchmark::State& state, const TrackCase& c) {
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  const pipe::SimdPath path = state.range(0) == 0 ? pipe::SimdPath::scalar : pipe::best_simd_path(false);
  pipe::IcpFast icp;
  icp.init(c.K.width, c.K.height);
  pipe::TrackResult r;
  for (auto _ : state) {
    r = icp.track(c.live, c.model, c.K, c.T_prev, c.guess, c.config.icp, path);
    benchmark::DoNotOptimize(r);
  }
  report(state, c, r);
  state.counters["scratch_MiB"] = static_cast<double>(icp.memory_bytes()) / (1024.0 * 1024.0);
  state.SetLabel(std::string(pipe::to_string(path)) +
                 (r.state == pipe::TrackingState::ok ? " ok" : std::string(" LOST: ") + r.reason));
}

void BM_TrackFloatRef(benchmark::State& state) { run_reference(state, synthetic_case()); }
void BM_TrackFast(benchmark::State& state) { run_fast(state, synthetic_case()); }
void BM_TrackFloatRefTumClip(benchmark::State& state) { run_reference(state, tum_case()); }
void BM_TrackFastTumClip(benchmark::State& state) { run_fast(state, tum_case()); }

BENCHMARK(BM_TrackFloatRef)->Unit(benchmark::kMillisecond)->MinTime(0.3)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_TrackFast)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.3)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_TrackFloatRefTumClip)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.3)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_TrackFastTumClip)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.3)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// The model's coarse levels from the raycast at 320x240: what Pipeline runs once per frame.
// arg -1: the reference downsample_maps(); 0: downsample_maps_f32 scalar; 1: its best path.
void BM_DownsampleMaps(benchmark::State& state) {
  const TrackCase& c = synthetic_case();
  if (!c.error.empty()) {
    state.SkipWithError(c.error.c_str());
    return;
  }
  pipe::MapPyramid model;
  model.init(c.K.width, c.K.height);
  model.levels[0] = c.model.levels[0];
  const pipe::SimdPath path = state.range(0) == 1 ? pipe::best_simd_path(false) : pipe::SimdPath::scalar;
  for (auto _ : state) {
    for (std::size_t level = 1; level < pipe::MapPyramid::kLevels; ++level) {
      if (state.range(0) < 0) {
        pipe::downsample_maps(model.levels[level - 1], model.levels[level]);
      } else {
        pipe::downsample_maps_f32(model.levels[level - 1], model.levels[level], path);
      }
    }
    benchmark::DoNotOptimize(model.levels[2].vertices.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_DownsampleMaps)
    ->Arg(-1)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.3)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace
}  // namespace sf::bench
