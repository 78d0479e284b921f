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
#include "firmware/capture.hpp"
#include "firmware/cli_args.hpp"
#include "firmware/config.hpp"
#include "firmware/frame_ring.hpp"
#include "firmware/mesh_export.hpp"
#include "firmware/progress.hpp"
#include "firmware/run_report.hpp"
#include "firmware/sources.hpp"
#include "base/quote.hpp"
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

// SCANFORGE_FORCE_SCALAR=1 (any value but empty or 0) forces the fixed engine's scalar path.
bool force_scalar_from_environment() {
  const char* value = std::getenv("SCANFORGE_FORCE_SCALAR");
  return value != nullptr && *value != '\0' && std::string_view(value) != "0";
}

int fail(const std::string& message) {
  std::cerr << "scanforge: " << message << "\n";
  return 1;
}

bool write_trajectory(const std::string& path, const std::vector<TrajectoryLine>& lines, std::string& error) {
  return write_file_atomic(path, "trajectory", [&](std::FILE* file) {
    if (std::fprintf(file, "# timestamp tx ty tz qx qy qz qw (camera-to-world, metres)\n") < 0) return false;
    for (const auto& line : lines) {
      const Eigen::Vector3d t = line.T_world_from_cam.translation();
      const Eigen::Quaterniond q(line.T_world_from_cam.linear());
      if (std::fprintf(file, "%.6f %.6f %.6f %.6f %.7f %.7f %.7f %.7f\n", line.timestamp_s, t.x(), t.y(), t.z(), q.x(),
                       q.y(), q.z(), q.w()) < 0)
        return false;
    }
    return true;
  }, error);
}

// Fails fast, before any frame is scanned, where an output could not be written at the end.
bool check_output_path(const std::string& path, const char* what, std::string& error) {
  if (path.empty()) return true;
  const std::string target = output_target(path);  // through symlinks, as the write will go
  const std::string cannot = cannot_write_prefix(what, path, target);
  std::error_code ec;
  const auto status = std::filesystem::status(target, ec);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    error = cannot + (std::filesystem::is_directory(status) ? "it is a directory" : "not a regular file");
    return false;
  }
  const std::filesystem::path parent = std::filesystem::path(target).parent_path();
  const std::string dir = parent.empty() ? "." : parent.string();
  if (access(dir.c_str(), W_OK) != 0) {
    error = cannot + std::strerror(errno);
    return false;
  }
  return true;
}

// Where the outputs of a run that failed go: "scan.ply" becomes "scan.partial.ply", so that
// what was reconstructed is kept but never taken for, or written over, a complete scan.
std::string partial_path(const std::string& path) {
  const std::filesystem::path p(path);
  std::filesystem::path out = p;
  out.replace_filename(p.stem().string() + ".partial" + p.extension().string());
  return out.string();
}

std::string absolute(const std::string& path) {
  std::error_code ec;
  const auto p = std::filesystem::absolute(path, ec);
  return ec ? path : p.string();
}

}  // namespace

int run_scan(const ScanOptions& options) {
  pipe::PipelineConfig config;
  std::string error;
  if (!options.config_path.empty() && !load_config(options.config_path, config, error)) return fail(error);

  MeshFormat mesh_format{};
  if (!options.mesh_path.empty()) {
    if (Status s = mesh_format_for_path(options.mesh_path, mesh_format); !s) return fail(s.message());
  }
  if (!check_output_path(options.mesh_path, "mesh", error) ||
      !check_output_path(options.trajectory_path, "trajectory", error) ||
      !check_output_path(options.stats_path, "run report", error))
    return fail(error);

  const std::string uri = options.source.empty() ? kDefaultSource : options.source;
  std::unique_ptr<hal::DepthSensor> sensor;
  SourceOptions source_options;
  source_options.raw_per_metre = options.depth_scale;
  if (Status s = open_source(uri, source_options, sensor); !s) return fail(s.message());
  // A live camera that is unplugged mid-scan is reopened when it comes back, and the scan
  // carries on from where it was (kScanReconnectPolicy: gives up after 30 s).
  if (is_live_source(uri)) sensor = make_reconnecting(std::move(sensor), uri);

  pipe::Intrinsics K;
  if (Status s = sensor->intrinsics(K); !s) return fail(s.message());
  if (!options.intrinsics.empty()) {
    IntrinsicsArg given;
    if (const std::string expected = parse_intrinsics(options.intrinsics, given); !expected.empty())
      return fail("--intrinsics " + quote_text(options.intrinsics) + ": " + expected);
    K.fx = given.fx;
    K.fy = given.fy;
    K.cx = given.cx;
    K.cy = given.cy;
  }
  if (!K.valid()) return fail(escape_text(uri) + ": the source's intrinsics are not valid");

  // Live sensors, and file sources paced like one, deliver at their own rate: frames the
  // pipeline cannot take in time are dropped (and counted), and the deadline policy degrades.
  const bool live = is_live_source(uri) || options.realtime;
  config.deadline.enabled = live;
  config.force_scalar = force_scalar_from_environment();
  pipe::Pipeline pipeline;
  if (!pipeline.init(config, K, &error)) {
    const std::string source = escape_text(uri) + " (" + std::to_string(K.width) + "x" +
                               std::to_string(K.height) + ")";
    return fail((options.config_path.empty() ? "built-in config" : escape_text(options.config_path)) + ": " +
                error + ", for " + source);
  }
  FrameRing ring;
  ring.init(live ? kLiveRingSlots : kReplayRingSlots, sensor->mode(),
            live ? FrameRing::Policy::drop_oldest : FrameRing::Policy::lossless);
  const auto& volume = pipeline.volume();
  const Eigen::Vector3i& cells = volume.resolution();
  const Eigen::Vector3f& size = volume.config().size_m;
  std::printf("scanforge: %s %dx%d -> compute %dx%d, volume %dx%dx%d over %.2fx%.2fx%.2f m, kernels %s, "
              "%.1f MiB fixed at start-up (pipeline %.1f, capture ring %zu slots %.1f)\n",
              escape_text(uri).c_str(), K.width, K.height, config.compute_width, config.compute_height,
              cells.x(), cells.y(), cells.z(), size.x(), size.y(), size.z(), pipeline.kernels_name(),
              static_cast<double>(pipeline.memory_bytes() + ring.memory_bytes()) / (1024.0 * 1024.0),
              static_cast<double>(pipeline.memory_bytes()) / (1024.0 * 1024.0), ring.capacity(),
              static_cast<double>(ring.memory_bytes()) / (1024.0 * 1024.0));
  std::fflush(stdout);

  // Room for an hour at 30 fps up front; a longer run grows these outside the counted scope.
  constexpr std::size_t kReservedFrames = 108000;
  const std::size_t expected = options.frames > 0 ? std::min(options.frames, kReservedFrames) : kReservedFrames;
  RunRecorder recorder;
  recorder.reserve(expected);
  std::vector<TrajectoryLine> trajectory;
  trajectory.reserve(expected);
  std::uint64_t allocations = 0;
  const bool trace = std::getenv("SCANFORGE_TRACE") != nullptr;  // one line per frame on stderr
  ProgressLine progress;
  if (Status s = sensor->start(); !s) return fail(s.message());
  CaptureThread capture;
  CaptureOptions capture_options;
  capture_options.pace_hz = options.realtime && !is_live_source(uri) ? kSensorHz : 0.0;
  capture_options.max_frames = options.frames;
  capture.start(*sensor, ring, capture_options);
  if (!options.quiet && isatty(STDERR_FILENO) && !trace) {
    const std::uint64_t length = sensor->stream_length();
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
      allocations += scope.count();
    }
    recorder.record(result);
    const bool tracked = result.track.state == pipe::TrackingState::ok;
    progress.frame_done(tracked, ring.dropped());
    if (trace) {
      int model_valid = 0;
      const auto& model = pipeline.model_maps();
      for (std::size_t i = 0; i < model.vertices.size(); ++i) model_valid += !std::isnan(model.vertices.data()[i].x());
      std::fprintf(stderr, "frame %zu: %s (%s) rms %.4f m, inliers %d/%d, model %d, %d iterations, %.1f ms\n",
                   recorder.frames() - 1, tracked ? "tracked" : "LOST", result.track.reason,
                   static_cast<double>(result.track.residual_rms_m), result.track.inliers, result.track.valid_pixels,
                   model_valid, result.track.iterations, result.times.total_ms);
      if (pipeline.deadline().level() != last_level) {
        last_level = pipeline.deadline().level();
        std::fprintf(stderr, "deadline: level %d (%s): predicted %.1f ms a frame at full rate, budget %.1f ms, "
                     "%llu frames dropped so far\n", last_level, pipe::DeadlinePolicy::describe(last_level),
                     pipeline.deadline().predicted_ms(0), static_cast<double>(config.deadline.budget_ms),
                     static_cast<unsigned long long>(ring.dropped()));
      }
    }
    trajectory.push_back({frame->timestamp_s, pipeline.T_world_from_cam()});
    ring.end_read();
  }
  ring.stop();
  capture.join();
  progress.finish();
  (void)sensor->stop();
  recorder.set_dropped(ring.dropped());
  allocations += capture.allocations();
  const Status ended = ring.closing_status();
  const bool read_failed = !ended.is_ok() && ended.code() != StatusCode::end_of_stream;
  if (read_failed) {
    // Reported now; what was reconstructed so far is still written, as partial outputs.
    std::cerr << "scanforge: " << ended.message() << " (stopping after " << recorder.frames() << " frames)\n";
  }

  std::printf("frames %zu, tracked %zu, lost %zu, dropped %zu; median %.1f ms/frame\n", recorder.frames(),
              recorder.tracked(), recorder.lost(), recorder.dropped(), recorder.frame_ms().median);

  pipe::Mesh mesh;
  pipeline.extract_mesh(mesh);
  const bool empty = mesh.triangles.empty();
  if (empty && !read_failed) {
    std::cerr << "scanforge: no surface was reconstructed from " << recorder.frames() << " frames of "
              << escape_text(uri) << " (" << recorder.tracked()
              << " tracked): too little valid depth in range, or the scene is outside the volume\n";
  }
  // A run that failed keeps what it made, but beside the requested paths, not on them. The
  // mesh goes first: when it cannot be written, the trajectory and report beside it would
  // describe a scan that is not there, so they become partial too.
  bool partial = read_failed || empty;
  int exit_code = partial ? 1 : 0;
  const auto target = [&](const std::string& path) { return partial ? partial_path(path) : path; };
  const auto report = [&](bool ok, const std::string& what, const std::string& path, const std::string& detail) {
    if (!ok) {
      std::cerr << "scanforge: " << error << "\n";  // one line per failed output
      exit_code = 1;
    } else {
      std::printf("%s%s written to %s%s\n", partial ? "partial " : "", what.c_str(),
                  escape_text(absolute(path)).c_str(), detail.c_str());
    }
    return ok;
  };
  if (!options.mesh_path.empty() && !empty) {
    const std::string path = target(options.mesh_path);
    const Status written = write_mesh(mesh, path);
    error = written.message();
    const std::string counts = " (" + std::to_string(mesh.vertices.size()) + " vertices, " +
                               std::to_string(mesh.triangles.size()) + " triangles)";
    if (!report(written.is_ok(), "mesh", path, counts)) partial = true;
  }
  if (!options.trajectory_path.empty()) {
    const std::string path = target(options.trajectory_path);
    report(write_trajectory(path, trajectory, error), "trajectory", path, "");
  }
  if (!options.stats_path.empty()) {
    RunFacts facts;
    facts.allocations_after_init = allocations;
    facts.peak_rss_mib = peak_rss_mib();
    facts.partial = partial;
    facts.kernels = pipeline.kernels_name();
    facts.sensor = sensor->counters();
    const std::string json = run_report_json(recorder, pipeline, facts);
    const std::string path = target(options.stats_path);
    report(write_file_atomic(path, "run report", [&](std::FILE* f) {
             return std::fwrite(json.data(), 1, json.size(), f) == json.size();
           }, error),
           "run report", path, "");
  }
  return exit_code;
}

}  // namespace sf::fw
