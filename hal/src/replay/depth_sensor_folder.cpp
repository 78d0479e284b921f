#include "hal/replay/depth_sensor_folder.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>
#include <system_error>

#include "base/quote.hpp"
#include "hal/replay/replay_files.hpp"

namespace sf::hal::replay {

namespace fs = std::filesystem;

FolderDepthSensor::FolderDepthSensor(double raw_per_metre) : ReplayDepthSensor("folder", raw_per_metre, true) {}

namespace {

struct Numbered {
  std::uint64_t number = 0;
  std::string digits;  // as written in the name, so the pose file is found with the same digits
  fs::path depth;
};

constexpr std::string_view kPrefix = "frame-";
constexpr std::string_view kDepthSuffix = ".depth.png";
constexpr std::size_t kMaxDigits = 9;  // 7-Scenes uses 6; more would be a name, not a frame number

// "frame-000042.depth.png" -> 42. Other names (colour images, poses, README) are not frames.
bool parse_frame_name(std::string_view name, Numbered& out) {
  if (name.size() <= kPrefix.size() + kDepthSuffix.size()) return false;
  if (name.substr(0, kPrefix.size()) != kPrefix) return false;
  if (name.substr(name.size() - kDepthSuffix.size()) != kDepthSuffix) return false;
  const std::string_view digits = name.substr(kPrefix.size(), name.size() - kPrefix.size() - kDepthSuffix.size());
  if (digits.size() > kMaxDigits) return false;
  std::uint64_t number = 0;
  for (char c : digits) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    number = number * 10 + static_cast<std::uint64_t>(c - '0');
  }
  out.number = number;
  out.digits = std::string(digits);
  return true;
}

}  // namespace

Status FolderDepthSensor::open(std::string_view uri) {
  std::string dir_text;
  if (Status s = begin_open(uri, dir_text); !s) return s;
  const fs::path dir(dir_text);

  std::vector<Numbered> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    Numbered n;
    if (!parse_frame_name(it->path().filename().string(), n)) continue;
    n.depth = it->path();
    found.push_back(std::move(n));
  }
  if (ec) return {StatusCode::io_error, escape_text(dir.string()) + ": cannot list: " + ec.message()};
  if (found.empty()) return {StatusCode::not_found, escape_text(dir.string()) + ": no frame-XXXXXX.depth.png files"};
  std::sort(found.begin(), found.end(), [](const Numbered& a, const Numbered& b) { return a.number < b.number; });
  for (std::size_t i = 1; i < found.size(); ++i) {
    if (found[i].number == found[i - 1].number) {
      return {StatusCode::corrupt_data, escape_text(dir.string()) + ": " +
                                            escape_text(found[i - 1].depth.filename().string()) + " and " +
                                            escape_text(found[i].depth.filename().string()) + " are both frame " +
                                            std::to_string(found[i].number)};
    }
  }

  std::vector<ReplayFrame> frames;
  frames.reserve(found.size());
  for (const Numbered& n : found) {
    ReplayFrame frame;
    frame.path = n.depth.string();
    frame.timestamp_s = static_cast<double>(n.number) / 30.0;
    const fs::path pose_file = dir / (std::string(kPrefix) + n.digits + ".pose.txt");
    if (fs::exists(pose_file, ec)) {
      if (Status s = read_pose_4x4(pose_file, frame.T_world_from_cam_truth, frame.has_ground_truth); !s) return s;
    }
    frames.push_back(std::move(frame));
  }

  pipe::Intrinsics camera{kDefaultFocalPx, kDefaultFocalPx, kDefaultCx, kDefaultCy, 0, 0};
  std::string source = "7-Scenes defaults (no camera-intrinsics.txt)";
  const fs::path intrinsics_file = dir / "camera-intrinsics.txt";
  if (fs::exists(intrinsics_file, ec)) {
    CameraMatrix m;
    if (Status s = read_camera_intrinsics(intrinsics_file, m); !s) return s;
    camera = {m.fx, m.fy, m.cx, m.cy, 0, 0};
    source = intrinsics_file.string();
  }
  return finish_open(std::move(frames), camera, std::move(source));
}

}  // namespace sf::hal::replay
