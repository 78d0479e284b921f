#include "firmware/scan.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <unistd.h>

#include "base/allocation_counter.hpp"
#include "base/atomic_file.hpp"
#include "base/env.hpp"
#include "base/quote.hpp"
#include "firmware/capture.hpp"
#include "firmware/cli_args.hpp"
#include "firmware/config.hpp"
#include "firmware/fail.hpp"
#include "firmware/frame_ring.hpp"
#include "firmware/mesh_export.hpp"
#include "firmware/progress.hpp"
#include "firmware/run_report.hpp"
#include "firmware/sources.hpp"
#include "pipeline/pipeline.hpp"

namespace sf::fw {
namespace {

struct TrajectoryLine {
  double timestamp_s;
  pipe::Pose T_world_from_cam;
};

constexpr double kSensorHz = 30.0;
// Replays: a few frames of read-ahead. Live: one being written, one being tracked, one waiting
// (any older frame is stale by the time the pipeline could take it).
constexpr std::size_t kReplayRingSlots = 4;
constexpr std::size_t kLiveRingSlots = 3;

Status written(bool ok, const std::string& error) { return ok ? Status::ok() : Status{StatusCode::io_error, error}; }

Status write_trajectory(const std::string& path, const std::vector<TrajectoryLine>& lines) {
  std::string error;
  const bool ok = write_file_atomic(
      path, "trajectory",
      [&](std::FILE* file) {
        if (std::fprintf(file, "# timestamp tx ty tz qx qy qz qw (camera-to-world, metres)\n") < 0) return false;
        for (const auto& line : lines) {
          const Eigen::Vector3d t = line.T_world_from_cam.translation();
          const Eigen::Quaterniond q(line.T_world_from_cam.linear());
          if (std::fprintf(file, "%.6f %.6f %.6f %.6f %.7f %.7f %.7f %.7f\n", line.timestamp_s, t.x(), t.y(), t.z(),
                           q.x(), q.y(), q.z(), q.w()) < 0)
            return false;
        }
        return true;
      },
      error);
  return written(ok, error);
}

// Fails fast, before any frame is scanned, where an output could not be written at the end.
Status check_output_path(const std::string& path, const char* what) {
  if (path.empty()) return Status::ok();
  const std::string target = output_target(path);  // through symlinks, as the write will go
  const std::string cannot = cannot_write_prefix(what, path, target);
  std::error_code ec;
  const auto status = std::filesystem::status(target, ec);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    return {StatusCode::io_error,
            cannot + (std::filesystem::is_directory(status) ? "it is a directory" : "not a regular file")};
  const std::filesystem::path parent = std::filesystem::path(target).parent_path();
  const std::string dir = parent.empty() ? "." : parent.string();
  if (access(dir.c_str(), W_OK) != 0) return {StatusCode::io_error, cannot + std::strerror(errno)};
  return Status::ok();
}

std::string absolute(const std::string& path) {
  std::error_code ec;
  const auto p = std::filesystem::absolute(path, ec);
  return ec ? path : p.string();
}

Status load_scan_config(const ScanOptions& options, pipe::PipelineConfig& config) {
  std::string error;
  if (!options.config_path.empty() && !load_config(options.config_path, config, error))
    return {StatusCode::invalid_argument, error};
  return Status::ok();
}

// The outputs can be written: the mesh format and every output path, checked before any frame
// is scanned.
Status check_outputs(const ScanOptions& options) {
  if (!options.mesh_path.empty()) {
    MeshFormat mesh_format{};
    if (Status s = mesh_format_for_path(options.mesh_path, mesh_format); !s) return s;
  }
  if (Status s = check_output_path(options.mesh_path, "mesh"); !s) return s;
  if (Status s = check_output_path(options.trajectory_path, "trajectory"); !s) return s;
  return check_output_path(options.stats_path, "run report");
}

// The source, opened, and its intrinsics (--intrinsics overriding them).
Status open_scan_source(const ScanOptions& options, const std::string& uri, std::unique_ptr<hal::DepthSensor>& sensor,
                        pipe::Intrinsics& K) {
  SourceOptions source_options;
  source_options.raw_per_metre = options.depth_scale;
  if (Status s = open_source(uri, source_options, sensor); !s) return s;
  // A live camera that is unplugged mid-scan is reopened when it comes back, and the scan
  // carries on from where it was (kScanReconnectPolicy: gives up after 30 s). The same wrapper
  // drops and counts corrupt frames, which --skip-bad-frames asks for a replay too.
  if (is_live_source(uri)) sensor = make_reconnecting(std::move(sensor), uri);
  else if (options.skip_bad_frames) sensor = make_reconnecting(std::move(sensor), uri, kSkipBadFramesPolicy);
  if (Status s = sensor->intrinsics(K); !s) return s;
  if (!options.intrinsics.empty()) {
    IntrinsicsArg given;
    if (const std::string expected = parse_intrinsics(options.intrinsics, given); !expected.empty())
      return {StatusCode::invalid_argument, "--intrinsics " + quote_text(options.intrinsics) + ": " + expected};
    K.fx = given.fx;
    K.fy = given.fy;
    K.cx = given.cx;
    K.cy = given.cy;
  }
  if (!K.valid()) return {StatusCode::invalid_argument, escape_text(uri) + ": the source's intrinsics are not valid"};
  return Status::ok();
}

void print_banner(const std::string& uri, const pipe::Intrinsics& K, const pipe::PipelineConfig& config,
                  const pipe::Pipeline& pipeline, const FrameRing& ring) {
  const auto& volume = pipeline.volume();
  const Eigen::Vector3i& cells = volume.resolution();
  const Eigen::Vector3f& size = volume.config().size_m;
  std::printf(
      "scanforge: %s %dx%d -> compute %dx%d, volume %dx%dx%d over %.2fx%.2fx%.2f m, kernels %s, "
      "%.1f MiB fixed at start-up (pipeline %.1f, capture ring %zu slots %.1f)\n",
      escape_text(uri).c_str(), K.width, K.height, config.compute_width, config.compute_height, cells.x(), cells.y(),
      cells.z(), size.x(), size.y(), size.z(), pipeline.kernels_name(),
      static_cast<double>(pipeline.memory_bytes() + ring.memory_bytes()) / (1024.0 * 1024.0),
      static_cast<double>(pipeline.memory_bytes()) / (1024.0 * 1024.0), ring.capacity(),
      static_cast<double>(ring.memory_bytes()) / (1024.0 * 1024.0));
  std::fflush(stdout);
}

// What scanning the frames leaves for the outputs.
struct ScannedFrames {
  RunRecorder recorder;
  std::vector<TrajectoryLine> trajectory;
  std::uint64_t allocations = 0;  // by the pipeline thread after init(), and the capture thread
  Status ended;                   // why the source stopped: end_of_stream, or the error
};

// SCANFORGE_TRACE=1: one line per frame, and each change of the deadline level, on stderr.
void trace_frame(const pipe::Pipeline& pipeline, const pipe::PipelineConfig& config, const pipe::FrameResult& result,
                 std::size_t frame, std::uint64_t dropped, int& last_level) {
  int model_valid = 0;
  const auto& model = pipeline.model_maps();
  for (std::size_t i = 0; i < model.vertices.size(); ++i) model_valid += !std::isnan(model.vertices.data()[i].x());
  std::fprintf(stderr, "frame %zu: %s (%s) rms %.4f m, inliers %d/%d, model %d, %d iterations, %.1f ms\n", frame,
               result.track.state == pipe::TrackingState::ok ? "tracked" : "LOST", result.track.reason,
               static_cast<double>(result.track.residual_rms_m), result.track.inliers, result.track.valid_pixels,
               model_valid, result.track.iterations, result.times.total_ms);
  if (pipeline.deadline().level() != last_level) {
    last_level = pipeline.deadline().level();
    std::fprintf(stderr,
                 "deadline: level %d (%s): predicted %.1f ms a frame at full rate, budget %.1f ms, "
                 "%llu frames dropped so far\n",
                 last_level, pipe::DeadlinePolicy::describe(last_level), pipeline.deadline().predicted_ms(0),
                 static_cast<double>(config.deadline.budget_ms), static_cast<unsigned long long>(dropped));
  }
}

// Runs the pipeline on every frame the capture thread hands over, until the source ends.
void scan_frames(const ScanOptions& options, bool paced, hal::DepthSensor& sensor, FrameRing& ring,
                 pipe::Pipeline& pipeline, const pipe::PipelineConfig& config, ScannedFrames& out) {
  // Room for an hour at 30 fps up front; a longer run grows these outside the counted scope.
  constexpr std::size_t kReservedFrames = 108000;
  const std::size_t expected = options.frames > 0 ? std::min(options.frames, kReservedFrames) : kReservedFrames;
  out.recorder.reserve(expected);
  out.trajectory.reserve(expected);
  const bool trace = env_flag("SCANFORGE_TRACE");
  ProgressLine progress;
  CaptureThread capture;
  CaptureOptions capture_options;
  capture_options.pace_hz = paced ? kSensorHz : 0.0;
  capture_options.max_frames = options.frames;
  capture.start(sensor, ring, capture_options);
  if (!options.quiet && isatty(STDERR_FILENO) && !trace) {
    const std::uint64_t length = sensor.stream_length();
    progress.start(options.frames > 0 && (length == 0 || options.frames < length) ? options.frames : length);
  }
  int last_level = 0;
  while (hal::DepthFrame* frame = ring.begin_read()) {
    pipe::FrameResult result;
    {
      // allocations_after_init counts what the pipeline thread's per-frame work allocates: all
      // of process(). The capture thread counts its own reads (CaptureThread::allocations()).
      AllocationScope scope;
      result = pipeline.process(frame->depth_mm.view());
      out.allocations += scope.count();
    }
    out.recorder.record(result);
    progress.frame_done(result.track.state == pipe::TrackingState::ok, ring.dropped());
    if (trace) trace_frame(pipeline, config, result, out.recorder.frames() - 1, ring.dropped(), last_level);
    out.trajectory.push_back({frame->timestamp_s, pipeline.T_world_from_cam()});
    ring.end_read();
  }
  ring.stop();
  capture.join();
  progress.finish();
  (void)sensor.stop();
  out.recorder.set_dropped(ring.dropped());
  out.allocations += capture.allocations();
  out.ended = ring.closing_status();
}

// Writes the mesh, trajectory and report; returns the exit code. A run that failed keeps what
// it made, but beside the requested paths, not on them. The mesh goes first: when it cannot be
// written, the trajectory and report beside it would describe a scan that is not there, so they
// become partial too.
int write_outputs(const ScanOptions& options, const std::string& uri, const pipe::Pipeline& pipeline,
                  const hal::DepthSensor& sensor, const ScannedFrames& scanned) {
  const bool read_failed = !scanned.ended.is_ok() && scanned.ended.code() != StatusCode::end_of_stream;
  pipe::Mesh mesh;
  pipeline.extract_mesh(mesh);
  const bool empty = mesh.triangles.empty();
  if (empty && !read_failed) {
    fail("no surface was reconstructed from " + std::to_string(scanned.recorder.frames()) + " frames of " +
         escape_text(uri) + " (" + std::to_string(scanned.recorder.tracked()) +
         " tracked): too little valid depth in range, or the scene is outside the volume");
  }
  bool partial = read_failed || empty;
  int exit_code = partial ? 1 : 0;
  const auto target = [&partial](const std::string& path) { return partial ? partial_path(path) : path; };
  // One line per output: where it went, or (on stderr) why it did not.
  const auto report = [&](const Status& written, const char* what, const std::string& path, const std::string& detail) {
    if (!written) {
      exit_code = fail(written.message());
    } else {
      std::printf("%s%s written to %s%s\n", partial ? "partial " : "", what, escape_text(absolute(path)).c_str(),
                  detail.c_str());
    }
    return written.is_ok();
  };
  if (!options.mesh_path.empty() && !empty) {
    const std::string path = target(options.mesh_path);
    const std::string counts = " (" + std::to_string(mesh.vertices.size()) + " vertices, " +
                               std::to_string(mesh.triangles.size()) + " triangles)";
    if (!report(write_mesh(mesh, path), "mesh", path, counts)) partial = true;
  }
  if (!options.trajectory_path.empty()) {
    const std::string path = target(options.trajectory_path);
    report(write_trajectory(path, scanned.trajectory), "trajectory", path, "");
  }
  if (!options.stats_path.empty()) {
    RunFacts facts;
    facts.allocations_after_init = scanned.allocations;
    facts.peak_rss_mib = peak_rss_mib();
    facts.partial = partial;
    facts.kernels = pipeline.kernels_name();
    facts.sensor = sensor.counters();
    const std::string json = run_report_json(scanned.recorder, pipeline, facts);
    const std::string path = target(options.stats_path);
    std::string error;
    const bool ok = write_file_atomic(
        path, "run report",
        [&json](std::FILE* f) { return std::fwrite(json.data(), 1, json.size(), f) == json.size(); }, error);
    report(written(ok, error), "run report", path, "");
  }
  return exit_code;
}

}  // namespace

int run_scan(const ScanOptions& options) {
  pipe::PipelineConfig config;
  if (Status s = load_scan_config(options, config); !s) return fail(s.message());
  if (Status s = check_outputs(options); !s) return fail(s.message());

  std::string uri;  // the device itself for "auto": liveness and reconnection follow it
  if (Status s = resolve_source(options.source.empty() ? kDefaultSource : options.source, uri); !s)
    return fail(s.message());
  std::unique_ptr<hal::DepthSensor> sensor;
  pipe::Intrinsics K;
  if (Status s = open_scan_source(options, uri, sensor, K); !s) return fail(s.message());

  // Live sensors, and file sources paced like one, deliver at their own rate: frames the
  // pipeline cannot take in time are dropped (and counted), and the deadline policy degrades.
  const bool live = is_live_source(uri) || options.realtime;
  config.deadline.enabled = live;
  config.force_scalar = env_flag("SCANFORGE_FORCE_SCALAR");
  pipe::Pipeline pipeline;
  if (std::string error; !pipeline.init(config, K, &error)) {
    const std::string source = escape_text(uri) + " (" + std::to_string(K.width) + "x" + std::to_string(K.height) + ")";
    return fail((options.config_path.empty() ? "built-in config" : escape_text(options.config_path)) + ": " + error +
                ", for " + source);
  }
  FrameRing ring;
  ring.init(live ? kLiveRingSlots : kReplayRingSlots, sensor->mode(),
            live ? FrameRing::Policy::drop_oldest : FrameRing::Policy::lossless);
  print_banner(uri, K, config, pipeline, ring);

  if (Status s = sensor->start(); !s) return fail(s.message());
  ScannedFrames scanned;
  scan_frames(options, options.realtime && !is_live_source(uri), *sensor, ring, pipeline, config, scanned);
  const bool read_failed = !scanned.ended.is_ok() && scanned.ended.code() != StatusCode::end_of_stream;
  // Reported now; what was reconstructed so far is still written, as partial outputs.
  if (read_failed)
    fail(scanned.ended.message() + " (stopping after " + std::to_string(scanned.recorder.frames()) + " frames)");
  const RunRecorder& recorder = scanned.recorder;
  std::printf("frames %zu, tracked %zu, lost %zu, dropped %zu; median %.1f ms/frame\n", recorder.frames(),
              recorder.tracked(), recorder.lost(), recorder.dropped(), recorder.frame_ms().median);
  if (const std::uint64_t skipped = sensor->counters().corrupt_dropped; skipped > 0 && options.skip_bad_frames)
    std::printf("corrupt frames skipped: %llu (--skip-bad-frames)\n", static_cast<unsigned long long>(skipped));
  return write_outputs(options, uri, pipeline, *sensor, scanned);
}

}  // namespace sf::fw
