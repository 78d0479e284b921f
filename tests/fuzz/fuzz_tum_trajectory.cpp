// Fuzzes sf::hal::replay::read_tum_trajectory (groundtruth.txt) on a scratch file. Invariants:
// a success gives one pose per non-comment line, sorted by finite timestamps, each a proper
// rotation and a finite translation equal to the line's own (quaternion normalised here after
// scaling by its largest component, so that no square overflows); a failure is corrupt_data,
// one line naming the file.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <vector>

#include "fuzz_common.hpp"
#include "hal/replay/replay_files.hpp"

namespace {

using Line = std::array<double, 8>;  // timestamp tx ty tz qx qy qz qw

// The lines the reader should turn into poses (split on '\n', not blank, not '#' comments), read
// with the public parse_double; false if one does not hold 8 numbers.
bool content_lines(std::string_view text, std::vector<Line>& out) {
  constexpr std::string_view kSpace = " \t\r\v\f";
  while (!text.empty()) {
    const std::size_t newline = text.find('\n');
    std::string_view line = text.substr(0, newline);
    text.remove_prefix(newline == std::string_view::npos ? text.size() : newline + 1);
    const std::size_t first = line.find_first_not_of(kSpace);
    if (first == std::string_view::npos || line[first] == '#') continue;
    Line values{};
    std::size_t n = 0;
    for (std::size_t pos = first; pos < line.size();) {
      const std::size_t end = std::min(line.find_first_of(kSpace, pos), line.size());
      if (n == values.size() || !sf::hal::replay::parse_double(line.substr(pos, end - pos), values[n])) return false;
      ++n;
      pos = std::min(line.find_first_not_of(kSpace, end), line.size());
    }
    if (n != values.size()) return false;
    out.push_back(values);
  }
  return true;
}

Eigen::Matrix3d rotation_of(const Line& v) {
  const double scale = std::max({std::abs(v[4]), std::abs(v[5]), std::abs(v[6]), std::abs(v[7])});
  return Eigen::Quaterniond(v[7] / scale, v[4] / scale, v[5] / scale, v[6] / scale).normalized().toRotationMatrix();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sf;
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
  std::vector<Line> lines;
  sf::fuzz::check(content_lines(text, lines), "trajectory accepted a line that is not 8 numbers");
  sf::fuzz::check(poses.size() == lines.size(), "trajectory pose count differs from its line count");
  std::stable_sort(lines.begin(), lines.end(), [](const Line& a, const Line& b) { return a[0] < b[0]; });
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const replay::TimedPose& p = poses[i];
    sf::fuzz::check(std::isfinite(p.timestamp_s), "trajectory timestamp is not finite");
    if (i > 0) sf::fuzz::check(poses[i - 1].timestamp_s <= p.timestamp_s, "trajectory is not sorted by time");
    const Eigen::Matrix3d R = p.T_world_from_cam.linear();
    const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    sf::fuzz::check(std::isfinite(error) && error < 1e-9, "trajectory rotation is not orthonormal");
    sf::fuzz::check(R.determinant() > 0.5, "trajectory rotation is a reflection");
    sf::fuzz::check(p.T_world_from_cam.translation().allFinite(), "trajectory translation is not finite");
    const Line& v = lines[i];
    sf::fuzz::check(p.timestamp_s == v[0] && p.T_world_from_cam.translation() == Eigen::Vector3d(v[1], v[2], v[3]),
                    "trajectory pose is not its line's timestamp and translation");
    const double off = (R - rotation_of(v)).cwiseAbs().maxCoeff();
    sf::fuzz::check(off < 1e-9, "trajectory rotation is not its line's quaternion");
  }
  return 0;
}
