// Instructions per frame of Pipeline::process() on aarch64, for tests/insn/count-aarch64.sh.
// Loads frames of a TUM sequence into memory first (no I/O between frames, one thread), then
// processes them with a qemu-insn marker after each frame: `syscall(0x1c0de, frame)` makes
// ../shared/tools/qemu-insn/libinsncount.so print the instructions since the previous marker.
// On a real board the same call returns ENOSYS and costs nothing measurable.
//
// usage: sf_insn_per_frame TUM_DIR FRAMES [fixed|float-ref]   (SCANFORGE_FORCE_SCALAR=1: scalar;
// SCANFORGE_INSN_STAGES=1: a mark after each stage too, see kStageMarkBase;
// SCANFORGE_INSN_KERNELS=1: then the fixed engine's preprocessing and tracking kernels once each
// on the last two frames, a mark after each, see kKernelMarkBase)
#include <sys/syscall.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "base/env.hpp"
#include "hal/replay/depth_sensor_tum.hpp"
#include "pipeline/fixed/icp_fast.hpp"
#include "pipeline/fixed/maps_fast.hpp"
#include "pipeline/fixed/preprocess_u16.hpp"
#include "pipeline/fixed/pyramid_u16.hpp"
#include "pipeline/lens_undistortion.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/pyramid.hpp"

namespace {

constexpr long kMarkerSyscall = 0x1c0de;  // the plugin's default marker number
// Stage marks: frame marks count 1, 2, ...; a stage's mark is kStageMarkBase + its index, so
// the plugin prints each stage's instructions since the previous mark (the previous stage).
constexpr long kStageMarkBase = 1000000;

int fail(const std::string& message) {
  std::fprintf(stderr, "sf_insn_per_frame: %s\n", message.c_str());
  return 1;
}

void mark_stage(sf::pipe::Stage ended) { syscall(kMarkerSyscall, kStageMarkBase + static_cast<long>(ended)); }

// Kernel marks: kKernelMarkBase opens the series, kKernelMarkBase + k ends kernel k; each
// kernel's name goes to stderr as "kernel <mark> <name>" for count-aarch64.sh.
constexpr long kKernelMarkBase = 2000000;

void mark_kernel(long k, const char* name) {
  syscall(kMarkerSyscall, kKernelMarkBase + k);
  if (k > 0) std::fprintf(stderr, "kernel %ld %s\n", kKernelMarkBase + k, name);
}

// The fixed engine's preprocessing (as Pipeline::preprocess_stage runs it, kernel by kernel),
// the model maps' downsampling and one track() of `current` against `previous`'s live maps as
// the model (identity poses): the same kernels as a frame, split finer than the stages.
// K_input: the source's intrinsics; K: the pipeline's compute intrinsics. Allocation happens
// before the first mark.
int count_kernels(const sf::hal::DepthFrame& previous, const sf::hal::DepthFrame& current,
                  const sf::pipe::Intrinsics& K_input, const sf::pipe::Intrinsics& K,
                  const sf::pipe::PipelineConfig& config) {
  using namespace sf::pipe;
  const SimdPath path = best_simd_path(config.force_scalar);
  const int w = config.compute_width, h = config.compute_height;
  const PreprocessConfig& pc = config.preprocess;
  std::string error;
  PreprocessorU16 pre;
  LensUndistortion lens;
  ReduceU16Params reduce;
  BilateralU16Tables bilateral;
  DepthPyramidU16 pyramid;
  if (!pre.init(pc, K_input.width, K_input.height, w, h, &error) || !pre.set_lens(K_input, &error) ||
      !lens.set_lens(pc.undistort, K_input, K_input.width, K_input.height, &error) ||
      !reduce_u16_params(pc, K_input.width, K_input.height, w, h, reduce, &error) ||
      !init_bilateral_u16_tables(pc.bilateral_radius, pc.bilateral_sigma_space_px, pc.bilateral_sigma_depth_m,
                                 bilateral, &error) ||
      !pyramid.init(w, h, &error))
    return fail(error);
  std::array<VertexLut, MapPyramid::kLevels> luts;
  for (int level = 0; level < MapPyramid::kLevels; ++level) luts[level].init(level_intrinsics(K, level));
  Image<std::uint16_t> reduced(w, h), filtered(w, h);
  MapPyramid live_previous, live, coarse;
  live_previous.init(w, h);
  live.init(w, h);
  coarse.init(w, h);
  IcpFast icp;
  icp.init(w, h);
  const auto maps_of = [&](MapPyramid& maps) {
    for (int level = 0; level < MapPyramid::kLevels; ++level) {
      compute_vertex_map_u16(pyramid.levels[level].view(), kFilteredMetresPerUnit, luts[level],
                             maps.levels[level].vertices.view(), path);
      compute_normal_map_fast(maps.levels[level].vertices.view(), maps.levels[level].normals.view(), path);
    }
  };
  if (!pre.run(previous.depth_mm.view(), path)) return fail("preprocessing failed");
  (void)build_pyramid_u16(pre.filtered().view(), pc.bilateral_sigma_depth_m, pyramid, path);
  maps_of(live_previous);

  mark_kernel(0, "");
  DepthView input = current.depth_mm.view();
  (void)lens.apply(input);
  mark_kernel(1, "undistort");
  (void)reduce_depth_u16(input, reduce, reduced.view(), path);
  mark_kernel(2, "reduce_depth_u16");
  (void)bilateral_u16(std::as_const(reduced).view(), bilateral, filtered.view(), path);
  mark_kernel(3, "bilateral_u16");
  if (!pre.run(current.depth_mm.view(), path)) return fail("preprocessing failed");
  mark_kernel(4, "PreprocessorU16::run(whole)");
  (void)build_pyramid_u16(pre.filtered().view(), pc.bilateral_sigma_depth_m, pyramid, path);
  mark_kernel(5, "build_pyramid_u16");
  for (int level = 0; level < MapPyramid::kLevels; ++level)
    compute_vertex_map_u16(pyramid.levels[level].view(), kFilteredMetresPerUnit, luts[level],
                           live.levels[level].vertices.view(), path);
  mark_kernel(6, "compute_vertex_map_u16(3_levels)");
  for (int level = 0; level < MapPyramid::kLevels; ++level)
    compute_normal_map_fast(live.levels[level].vertices.view(), live.levels[level].normals.view(), path);
  mark_kernel(7, "compute_normal_map_fast(3_levels)");
  coarse.levels[0] = live.levels[0];
  mark_kernel(8, "(copy)");
  for (int level = 1; level < MapPyramid::kLevels; ++level)
    downsample_maps_f32(coarse.levels[level - 1], coarse.levels[level], path);
  mark_kernel(9, "downsample_maps_f32(2_levels)");
  const TrackResult r = icp.track(live, live_previous, K, Pose::Identity(), Pose::Identity(), config.icp, path);
  mark_kernel(10, "IcpFast::track");
  std::fprintf(stderr, "kernel-track %d iterations, %d inliers, %s\n", r.iterations, r.inliers,
               r.state == TrackingState::ok ? "ok" : r.reason);
  // One correspondence search and reduction a level, at the tracked pose (as the last
  // iterations run), and the verdict pass.
  static const char* const kLevelNames[] = {"icp_reduce_f32(level_0)", "icp_reduce_f32(level_1)",
                                            "icp_reduce_f32(level_2)"};
  int inliers = 0;
  mark_kernel(11, "(start)");
  for (int level = 0; level < MapPyramid::kLevels; ++level) {
    const SurfaceMaps& model = live_previous.levels[level];
    const IcpModelView view{model.vertices.data(), model.normals.data(), model.width(), model.height()};
    const IcpStep step =
        make_icp_step(r.T_volume_from_cam, Pose::Identity(), level_intrinsics(K, level), view, config.icp);
    inliers += icp_reduce_f32(path, icp.points(level), view, step, true).inliers;
    mark_kernel(12 + level, kLevelNames[level]);
  }
  const SurfaceMaps& model0 = live_previous.levels[0];
  const IcpModelView view0{model0.vertices.data(), model0.normals.data(), model0.width(), model0.height()};
  inliers += icp_reduce_f32(path, icp.points(0), view0,
                            make_icp_step(r.T_volume_from_cam, Pose::Identity(), K, view0, config.icp), false)
                 .inliers;
  mark_kernel(15, "icp_reduce_f32(level_0,verdict)");
  // track() without iterations: packing the live points, and the verdict pass.
  IcpConfig no_iterations = config.icp;
  no_iterations.iterations_coarse_to_fine = {0, 0, 0};
  inliers += icp.track(live, live_previous, K, Pose::Identity(), r.T_volume_from_cam, no_iterations, path).inliers;
  mark_kernel(16, "IcpFast::track(0_iterations:pack+verdict)");
  std::fprintf(stderr, "kernel-icp %d inliers over the five passes; points a level %d %d %d\n", inliers,
               icp.points(0).count, icp.points(1).count, icp.points(2).count);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return fail("usage: sf_insn_per_frame TUM_DIR FRAMES [fixed|float-ref]");
  const std::string dir = argv[1];
  const int frames = std::atoi(argv[2]);
  const std::string_view engine = argc > 3 ? argv[3] : "fixed";
  if (frames < 1) return fail("FRAMES must be a positive number");

  sf::hal::replay::TumDepthSensor sensor(sf::hal::replay::TumDepthSensor::kDefaultRawPerMetre);
  if (auto s = sensor.open("tum:" + dir); !s) return fail(s.message());
  sf::pipe::Intrinsics K;
  if (auto s = sensor.intrinsics(K); !s) return fail(s.message());
  if (auto s = sensor.start(); !s) return fail(s.message());
  std::vector<sf::hal::DepthFrame> loaded(static_cast<std::size_t>(frames));
  for (auto& frame : loaded) {
    frame.allocate(sensor.mode());
    if (auto s = sensor.read(frame); !s) return fail(s.message());
  }

  sf::pipe::PipelineConfig config;
  config.kernels = engine == "float-ref" ? sf::pipe::KernelEngine::float_ref : sf::pipe::KernelEngine::fixed;
  config.force_scalar = sf::env_flag("SCANFORGE_FORCE_SCALAR");
  sf::pipe::Pipeline pipeline;
  std::string error;
  if (!pipeline.init(config, K, &error)) return fail(error);

  const char* stages = std::getenv("SCANFORGE_INSN_STAGES");
  if (stages != nullptr && *stages == '1') pipeline.set_stage_probe(&mark_stage);

  int tracked = 0;
  // Where the emulated time of frames 2.. goes, by stage: a rough split only, since qemu spends
  // more time on a NEON instruction than on a scalar one (the exact counts are per frame).
  double preprocess = 0, track = 0, integrate = 0, raycast = 0;
  syscall(kMarkerSyscall, 0L);  // start: everything before is set-up
  for (int i = 0; i < frames; ++i) {
    const sf::pipe::FrameResult r = pipeline.process(loaded[static_cast<std::size_t>(i)].depth_mm.view());
    syscall(kMarkerSyscall, static_cast<long>(i + 1));  // mark i+1: the cost of frame i
    tracked += r.track.state == sf::pipe::TrackingState::ok;
    if (i < 2) continue;
    preprocess += r.times.preprocess_ms;
    track += r.times.track_ms;
    integrate += r.times.integrate_ms;
    raycast += r.times.raycast_ms;
  }
  const char* kernels = std::getenv("SCANFORGE_INSN_KERNELS");
  if (kernels != nullptr && *kernels == '1' && config.kernels == sf::pipe::KernelEngine::fixed && frames >= 2) {
    const int status =
        count_kernels(loaded[static_cast<std::size_t>(frames - 2)], loaded[static_cast<std::size_t>(frames - 1)], K,
                      pipeline.compute_intrinsics(), config);
    if (status != 0) return status;
  }
  const double total = preprocess + track + integrate + raycast;
  std::printf("kernels %s, frames %d, tracked %d\n", pipeline.kernels_name(), frames, tracked);
  if (total > 0)
    std::fprintf(stderr, "shares: preprocess %.3f track %.3f integrate %.3f raycast %.3f\n", preprocess / total,
                 track / total, integrate / total, raycast / total);
  return 0;
}
