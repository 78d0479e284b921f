// Fuzzes sf::hal::replay::read_tum_trajectory (groundtruth.txt) on a scratch file. Invariants:
// a success gives one pose per non-comment line, sorted by finite timestamps, each a proper
// rotation and a finite translation; a failure is corrupt_data, one line naming the file.
#include <cmath>
#include <cstdint>
#include <string_view>

#include "fuzz_common.hpp"
#include "hal/replay/replay_files.hpp"

namespace {

// The lines the reader should turn into poses: split on '\n', not blank, not '#' comments.
std::size_t content_lines(std::string_view text) {
  std::size_t count = 0;
  while (!text.empty()) {
    const std::size_t newline = text.find('\n');
    const std::string_view line = text.substr(0, newline);
    const std::size_t first = line.find_first_not_of(" \t\r\v\f");
    if (first != std::string_view::npos && line[first] != '#') ++count;
    if (newline == std::string_view::npos) break;
    text.remove_prefix(newline + 1);
  }
  return count;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sf::hal;
  const auto file = sf::fuzz::ScratchDir::get().write("groundtruth.txt", data, size);
  std::vector<replay::TimedPose> poses(2);  // must be replaced, not appended to
  const Status s = replay::read_tum_trajectory(file, poses);
  if (!s) {
    sf::fuzz::check(s.code() == StatusCode::corrupt_data, "trajectory error is not corrupt_data", s.message());
    sf::fuzz::check_one_line(s.message(), "trajectory error is not one line");
    sf::fuzz::check(s.message().starts_with(file.string()), "trajectory error does not name the file", s.message());
    return 0;
  }
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  sf::fuzz::check(poses.size() == content_lines(text), "trajectory pose count differs from its line count");
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const replay::TimedPose& p = poses[i];
    sf::fuzz::check(std::isfinite(p.timestamp_s), "trajectory timestamp is not finite");
    if (i > 0) sf::fuzz::check(poses[i - 1].timestamp_s <= p.timestamp_s, "trajectory is not sorted by time");
    const Eigen::Matrix3d R = p.T_world_from_cam.linear();
    const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    sf::fuzz::check(std::isfinite(error) && error < 1e-9, "trajectory rotation is not orthonormal");
    sf::fuzz::check(R.determinant() > 0.5, "trajectory rotation is a reflection");
    sf::fuzz::check(p.T_world_from_cam.translation().allFinite(), "trajectory translation is not finite");
  }
  return 0;
}
