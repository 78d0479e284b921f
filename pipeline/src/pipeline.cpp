#include "pipeline/pipeline.hpp"

#include <algorithm>
#include <chrono>

#include "pipeline/fixed/marching_cubes_q15.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/marching_cubes.hpp"

namespace sf::pipe {
namespace {

using Clock = std::chrono::steady_clock;
double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Where a lost frame's search starts ICP: the last good pose, moved by each of these in the
// camera's own frame. They widen ICP's basin (a few degrees, a few centimetres) around the last
// good pose, in the directions a hand-held sensor moves most: turning and sliding.
struct Nudge {
  double yaw_deg, pitch_deg, x_m, y_m;
};
constexpr Nudge kRecoveryNudges[] = {
    {0, 0, 0, 0},    {6, 0, 0, 0},     {-6, 0, 0, 0}, {0, 6, 0, 0},   {0, -6, 0, 0}, {0, 0, 0.04, 0}, {0, 0, -0.04, 0},
    {0, 0, 0, 0.04}, {0, 0, 0, -0.04}, {12, 0, 0, 0}, {-12, 0, 0, 0}, {0, 12, 0, 0}, {0, -12, 0, 0},
};
constexpr int kRecoveryNudgeCount = static_cast<int>(sizeof kRecoveryNudges / sizeof kRecoveryNudges[0]);
// While lost, the motion ICP may accept grows with the frames lost (the camera kept moving),
// up to this many times the per-frame limits: more would let a far-off false match through.
constexpr int kMaxLostGateGrowth = 4;

Pose recovery_guess(const Pose& last_good, const Nudge& n) {
  constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;
  Pose nudge = Pose::Identity();
  nudge.linear() = (Eigen::AngleAxisd(n.yaw_deg * kRadPerDeg, Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(n.pitch_deg * kRadPerDeg, Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
  nudge.translation() = Eigen::Vector3d(n.x_m, n.y_m, 0.0);
  return last_good * nudge;
}

}  // namespace

bool Pipeline::init(const PipelineConfig& config, const Intrinsics& input, std::string* error) {
  config_ = config;
  if (!input.valid()) {
    if (error) *error = "intrinsics are not valid (fx, fy and the image size must be positive)";
    return false;
  }
  // Block averaging by integer factors, each axis on its own; pixel centres stay aligned.
  const float sx = static_cast<float>(config.compute_width) / static_cast<float>(input.width);
  const float sy = static_cast<float>(config.compute_height) / static_cast<float>(input.height);
  K_compute_ = {input.fx * sx,
                input.fy * sy,
                input.cx * sx + 0.5f * (sx - 1.0f),
                input.cy * sy + 0.5f * (sy - 1.0f),
                config.compute_width,
                config.compute_height};
  volume_.init(config.volume);
  if (!init_engine(input, error)) return false;
  live_.init(config.compute_width, config.compute_height);
  model_.init(config.compute_width, config.compute_height);
  deadline_.init(config.deadline, config.icp);
  reset();
  return true;
}

void Pipeline::reset() {
  volume_.reset();
  if (fixed()) bricks_.reset();
  T_volume_from_cam_ = Pose::Identity();
  T_volume_from_cam_.translation() = config_.volume.first_camera_at.cwiseProduct(config_.volume.size_m).cast<double>();
  T_world_from_volume_ = T_volume_from_cam_.inverse();
  T_volume_from_model_cam_ = T_volume_from_cam_;
  velocity_ = Pose::Identity();
  lost_streak_ = 0;
  model_at_last_pose_ = true;
  frames_integrated_ = 0;
  deadline_.reset();
}

FrameResult Pipeline::process(DepthView depth_mm) {
  FrameResult result;
  const FramePlan plan = deadline_.plan();
  result.deadline_level = plan.level;
  StageClock clock;
  clock.start = Clock::now();
  if (!preprocess_stage(depth_mm)) {
    result.track.reason = "frame size does not match init()";
    return result;
  }
  clock.preprocessed = Clock::now();
  probe(Stage::preprocess);
  const bool first = frames_integrated_ == 0;  // the first frame is not tracked: it starts the model
  result.track = first ? start_model() : track_frame(plan);
  clock.tracked = Clock::now();
  if (!first) probe(Stage::track);
  update_model(plan, first, result, clock);
  record_times(plan, first, clock, result);
  return result;
}

TrackResult Pipeline::start_model() const {
  // The first frame defines the world, but only one with depth to build on: sensors send
  // blank frames while they warm up, and an empty model could never be tracked against.
  TrackResult track;
  const auto& vertices = live_.levels[0].vertices;
  int valid = 0;
  for (std::size_t i = 0; i < vertices.size(); ++i) valid += is_valid(vertices.data()[i]);
  track.valid_pixels = valid;
  track.T_volume_from_cam = T_volume_from_cam_;
  const float needed = config_.icp.min_inlier_fraction * static_cast<float>(vertices.size());
  if (valid > 0 && static_cast<float>(valid) >= needed) {
    track.state = TrackingState::ok;
    track.reason = "first frame";
  } else {
    track.reason = "too little depth to start the model";
  }
  return track;
}

TrackResult Pipeline::track_frame(const FramePlan& plan) {
  // Constant-velocity guess while tracking holds. After a loss: the model maps as raycast
  // from the last good pose (once more, when the deadline policy had skipped that raycast),
  // and a search around that pose (recovery_guess), with the allowed jump growing with every
  // lost frame since the camera kept moving meanwhile.
  if (lost_streak_ > 0 && !model_at_last_pose_) {
    raycast_stage();
    T_volume_from_model_cam_ = T_volume_from_cam_;
    model_at_last_pose_ = true;
  }
  IcpConfig icp = config_.icp;
  icp.iterations_coarse_to_fine.back() = plan.finest_iterations;
  const float growth = static_cast<float>(1 + std::min(lost_streak_, kMaxLostGateGrowth - 1));
  icp.max_translation_per_frame_m *= growth;
  icp.max_rotation_per_frame_deg = std::min(180.0f, icp.max_rotation_per_frame_deg * growth);
  TrackResult track = lost_streak_ == 0 ? track_stage(T_volume_from_cam_ * velocity_, icp) : search_stage(icp);
  if (track.state == TrackingState::ok) {
    velocity_ = lost_streak_ == 0 ? T_volume_from_cam_.inverse() * track.T_volume_from_cam : Pose::Identity();
    T_volume_from_cam_ = track.T_volume_from_cam;
    lost_streak_ = 0;
  } else {
    velocity_ = Pose::Identity();
    ++lost_streak_;
  }
  return track;
}

void Pipeline::update_model(const FramePlan& plan, bool first, FrameResult& result, StageClock& clock) {
  // While lost, the model stays as it was, and the next frame is tracked against it again.
  // (Before the first integration there is no model yet: the next frame starts it.)
  // The first frame always integrates and raycasts: there is no model before it.
  const bool tracked = result.track.state == TrackingState::ok;
  clock.integrated = clock.tracked;
  clock.raycast = clock.tracked;
  if (tracked && (plan.integrate || first)) {
    integrate_stage();
    ++frames_integrated_;
    result.integrated = true;
    clock.integrated = Clock::now();
    probe(Stage::integrate);
  }
  if (tracked && (plan.raycast || first)) {
    raycast_stage();
    T_volume_from_model_cam_ = T_volume_from_cam_;
    result.raycast = true;
    clock.raycast = Clock::now();
    probe(Stage::raycast);
  } else {
    clock.raycast = clock.integrated;
  }
  if (tracked) model_at_last_pose_ = result.raycast;
}

void Pipeline::record_times(const FramePlan& plan, bool first, const StageClock& clock, FrameResult& result) {
  // A test's extra stage time counts as if the stage had taken it (see StageDelays).
  const bool tracking_ran = !first;
  result.times.preprocess_ms = ms_between(clock.start, clock.preprocessed) + test_delays_.preprocess_ms;
  result.times.track_ms = ms_between(clock.preprocessed, clock.tracked) + (tracking_ran ? test_delays_.track_ms : 0.0);
  result.times.integrate_ms =
      ms_between(clock.tracked, clock.integrated) + (result.integrated ? test_delays_.integrate_ms : 0.0);
  result.times.raycast_ms =
      ms_between(clock.integrated, clock.raycast) + (result.raycast ? test_delays_.raycast_ms : 0.0);
  result.times.total_ms =
      result.times.preprocess_ms + result.times.track_ms + result.times.integrate_ms + result.times.raycast_ms;

  FrameCost cost;
  cost.preprocess_ms = result.times.preprocess_ms;
  cost.track_ms = result.times.track_ms;
  cost.icp_iterations = result.track.iterations;
  cost.integrate_ms = result.times.integrate_ms;
  cost.integrated = result.integrated;
  cost.raycast_ms = result.times.raycast_ms;
  cost.raycast = result.raycast;
  const bool tracked = result.track.state == TrackingState::ok;
  deadline_.observe(plan, cost, tracked && !first);
}

TrackResult Pipeline::search_stage(const IcpConfig& icp) {
  // Each start is screened on the two coarse levels (and judged at the finest, as every track
  // is): a start ICP pulls into a wrong minimum (sliding along a wall) keeps fewer inliers than
  // the right one. About 3 full tracks' work for all starts; integrate and raycast, skipped while
  // lost, leave the time for it. The start that keeps the most inliers is then tracked in full.
  IcpConfig screen = icp;
  screen.iterations_coarse_to_fine.back() = 0;
  TrackResult best;
  bool found = false;
  for (const Nudge& nudge : kRecoveryNudges) {
    TrackResult r = track_stage(recovery_guess(T_volume_from_cam_, nudge), screen);
    if (r.state == TrackingState::ok && (!found || r.inliers > best.inliers)) {
      best = r;
      found = true;
    } else if (!found && r.valid_pixels > best.valid_pixels) {
      best = r;  // why it is lost, for a frame where no start holds
    }
  }
  return found ? track_stage(best.T_volume_from_cam, icp) : best;
}

void Pipeline::extract_mesh(Mesh& out) const {
  if (fixed()) extract_mesh_q15(volume_, out);
  else pipe::extract_mesh(volume_, out);
  const Eigen::Matrix3f R = T_world_from_volume_.linear().cast<float>();
  const Eigen::Vector3f t = T_world_from_volume_.translation().cast<float>();
  for (auto& v : out.vertices) v = R * v + t;
  for (auto& n : out.normals) n = R * n;
}

float Pipeline::surface_brick_fraction() const {
  constexpr int kBrick = BrickGrid::kSize;
  if (fixed()) {
    const std::size_t bricks = bricks_.brick_count();
    if (bricks == 0) return 0.0f;
    std::size_t surface = 0;
    for (std::size_t b = 0; b < bricks; ++b) surface += bricks_.observed(b) && bricks_.min_sdf_raw(b) <= 0;
    return static_cast<float>(surface) / static_cast<float>(bricks);
  }
  // The float engine keeps no brick statistics: look at every other voxel along each axis, an
  // eighth of the reads (this runs on the pipeline thread, at the status rate), which still sees
  // the band behind a surface, a few voxels thick.
  constexpr int kStride = 2;
  const Eigen::Vector3i& r = volume_.resolution();
  const Eigen::Vector3i dims = (r + Eigen::Vector3i::Constant(kBrick - 1)) / kBrick;
  std::size_t surface = 0;
  for (int bz = 0; bz < dims.z(); ++bz)
    for (int by = 0; by < dims.y(); ++by)
      for (int bx = 0; bx < dims.x(); ++bx) {
        bool found = false;
        for (int z = bz * kBrick; z < std::min(r.z(), (bz + 1) * kBrick) && !found; z += kStride)
          for (int y = by * kBrick; y < std::min(r.y(), (by + 1) * kBrick) && !found; y += kStride)
            for (int x = bx * kBrick; x < std::min(r.x(), (bx + 1) * kBrick) && !found; x += kStride)
              found = volume_.weight(x, y, z) > 0 && volume_.sdf_raw(x, y, z) <= 0;
        surface += found;
      }
  const double bricks = static_cast<double>(dims.x()) * dims.y() * dims.z();
  return bricks > 0 ? static_cast<float>(static_cast<double>(surface) / bricks) : 0.0f;
}

const char* Pipeline::kernels_name() const {
  if (!fixed()) return "float-ref";
  switch (simd_) {
    case SimdPath::scalar: return "fixed-scalar";
    case SimdPath::sse41: return "fixed-sse41";
    case SimdPath::avx2: return "fixed-avx2";
    case SimdPath::neon: return "fixed-neon";
  }
  return "fixed";
}

std::size_t Pipeline::memory_bytes() const {
  std::size_t bytes = volume_.bytes();
  if (fixed()) {
    bytes += preprocessor_u16_.memory_bytes() + depth_pyramid_u16_.memory_bytes() + icp_fast_.memory_bytes() +
             bricks_.memory_bytes();
    for (const VertexLut& lut : vertex_luts_)
      bytes += static_cast<std::size_t>(lut.width() + lut.height()) * sizeof(float);
  } else {
    bytes += preprocessor_.memory_bytes() + depth_pyramid_.memory_bytes();
  }
  for (const MapPyramid* maps : {&live_, &model_})
    for (const auto& level : maps->levels) bytes += 2 * level.vertices.size() * sizeof(Eigen::Vector3f);
  return bytes;
}

}  // namespace sf::pipe
