#include "hal/replay/depth_sensor_tum.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <string>
#include <system_error>

#include "base/quote.hpp"
#include "base/text_lines.hpp"

namespace sf::hal::replay {

namespace fs = std::filesystem;

NamedCamera tum_intrinsics_for_name(std::string_view dir_name) {
  std::string name(dir_name);
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const auto has = [&](const char* a, const char* b) {
    return name.find(a) != std::string::npos || name.find(b) != std::string::npos;
  };
  // The values the benchmark publishes (vision.in.tum.de, "Intrinsic Camera Calibration of the
  // Kinect"; the depth images are registered to the colour camera, so its model applies, lens
  // distortion included; freiburg3's images come undistorted). TUM's ROS default where the
  // sequence is unknown.
  if (has("freiburg1", "fr1"))
    return {{517.3f, 516.5f, 318.6f, 255.3f}, {0.2624f, -0.9531f, -0.0054f, 0.0026f, 1.1633f}, "freiburg1 defaults"};
  if (has("freiburg2", "fr2"))
    return {{520.9f, 521.0f, 325.1f, 249.7f}, {0.2312f, -0.7849f, -0.0033f, -0.0001f, 0.9172f}, "freiburg2 defaults"};
  if (has("freiburg3", "fr3")) return {{535.4f, 539.2f, 320.1f, 247.6f}, {}, "freiburg3 defaults"};
  return {{525.0f, 525.0f, 319.5f, 239.5f}, {}, "TUM default (no freiburg1/2/3 in the directory name)"};
}

TumDepthSensor::TumDepthSensor(double raw_per_metre) : ReplayDepthSensor("tum", raw_per_metre, false) {}

namespace {

Status read_depth_list(const fs::path& dir, std::vector<ReplayFrame>& frames) {
  TextLines lines;
  if (Status s = lines.open(dir / "depth.txt"); !s) return s;
  std::string_view line;
  while (lines.next(line)) {
    if (is_blank_or_comment(line)) continue;
    std::string_view stamp;
    std::string_view file;
    std::string_view extra;
    std::size_t pos = 0;
    const bool two = next_token(line, pos, stamp) && next_token(line, pos, file) && !next_token(line, pos, extra);
    if (!two) {
      return {StatusCode::corrupt_data,
              lines.where() + ": expected 'timestamp filename', got '" + printable(line) + "'"};
    }
    double t = 0;
    if (!parse_double(stamp, t) || !std::isfinite(t)) {
      return {StatusCode::corrupt_data, lines.where() + ": '" + printable(stamp) + "' is not a timestamp"};
    }
    if (!frames.empty() && !(t > frames.back().timestamp_s)) {
      return {StatusCode::corrupt_data,
              lines.where() + ": timestamp " + printable(stamp) + " is not after the previous frame's"};
    }
    const fs::path png = dir / fs::path(std::string(file));
    std::error_code ec;
    if (!fs::is_regular_file(png, ec)) {
      return {StatusCode::not_found, lines.where() + ": " + escape_text(png.string()) + ": no such file"};
    }
    ReplayFrame frame;
    frame.path = png.string();
    frame.timestamp_s = t;
    frames.push_back(std::move(frame));
  }
  if (lines.failed()) return {StatusCode::io_error, lines.name() + ": read failed"};
  if (frames.empty()) return {StatusCode::corrupt_data, lines.name() + ": lists no frames"};
  return Status::ok();
}

}  // namespace

Status TumDepthSensor::open(std::string_view uri) {
  std::string dir_text;
  if (Status s = begin_open(uri, dir_text); !s) return s;
  const fs::path dir(dir_text);

  std::vector<ReplayFrame> frames;
  if (Status s = read_depth_list(dir, frames); !s) return s;

  pipe::Intrinsics camera;
  std::string source;
  const fs::path intrinsics_file = dir / "camera-intrinsics.txt";
  std::error_code ec;
  if (fs::exists(intrinsics_file, ec)) {
    CameraMatrix m;
    if (Status s = read_camera_intrinsics(intrinsics_file, m); !s) return s;
    camera = {m.fx, m.fy, m.cx, m.cy, 0, 0};
    source = intrinsics_file.string();
  } else {
    // The name of the directory itself, also for "tum:." or a trailing slash.
    const fs::path resolved = fs::weakly_canonical(dir, ec);
    const NamedCamera named = tum_intrinsics_for_name((ec ? dir : resolved).filename().string());
    camera = {named.camera.fx, named.camera.fy, named.camera.cx, named.camera.cy, 0, 0, named.distortion};
    source = named.label;
  }

  const fs::path truth_file = dir / "groundtruth.txt";
  if (fs::exists(truth_file, ec)) {
    std::vector<TimedPose> truth;
    if (Status s = read_tum_trajectory(truth_file, truth); !s) return s;
    for (ReplayFrame& frame : frames) {
      const std::ptrdiff_t i = nearest_pose(truth, frame.timestamp_s, kMaxTruthGapS);
      if (i < 0) continue;
      frame.has_ground_truth = true;
      frame.T_world_from_cam_truth = truth[static_cast<std::size_t>(i)].T_world_from_cam;
    }
  }
  return finish_open(std::move(frames), camera, std::move(source));
}

}  // namespace sf::hal::replay
