#pragma once
// The small text files of the replay datasets: camera-intrinsics.txt (3x3), 7-Scenes
// frame-XXXXXX.pose.txt (4x4) and TUM trajectories (groundtruth.txt). Read at open(), never per
// frame. Every error is one line that names the file (and line, where there are lines).
#include <cstddef>
#include <filesystem>
#include <string_view>
#include <vector>

#include "base/status.hpp"
#include "pipeline/types/pose.hpp"

namespace sf::hal::replay {

struct CameraMatrix {
  float fx = 0, fy = 0, cx = 0, cy = 0;
};

// A whole token as a finite or non-finite double ("1e-3", "-inf"); false if anything is left over.
bool parse_double(std::string_view token, double& out);

// "fx 0 cx  0 fy cy  0 0 1", whitespace-separated (7-Scenes' camera-intrinsics.txt). Refuses a
// count other than 9, non-numbers, fx or fy <= 0, skew, and a bottom row other than 0 0 1.
Status read_camera_intrinsics(const std::filesystem::path& file, CameraMatrix& out);

// A 4x4 row-major camera-to-world matrix (7-Scenes' frame-XXXXXX.pose.txt). A matrix whose
// values are not all finite (12-Scenes writes -inf for a lost frame) gives has_pose = false and
// ok. Refuses a count other than 16, non-numbers, a bottom row other than 0 0 0 1, and a
// rotation that is not orthonormal within 1e-3. The rotation is re-orthonormalised.
Status read_pose_4x4(const std::filesystem::path& file, pipe::Pose& T_world_from_cam, bool& has_pose);

struct TimedPose {
  double timestamp_s = 0.0;
  pipe::Pose T_world_from_cam = pipe::Pose::Identity();
};

// TUM trajectory: '#' comments, lines "timestamp tx ty tz qx qy qz qw" (metres, Hamilton
// quaternion). Returned sorted by timestamp.
Status read_tum_trajectory(const std::filesystem::path& file, std::vector<TimedPose>& out);

// Index into sorted poses of the one nearest to t_s, if within max_gap_s; otherwise -1.
std::ptrdiff_t nearest_pose(const std::vector<TimedPose>& poses, double t_s, double max_gap_s);

}  // namespace sf::hal::replay
