#include "hal/replay/replay_files.hpp"

#include <algorithm>
#include <array>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <system_error>

#include "base/quote.hpp"
#include "base/text_lines.hpp"

namespace sf::hal::replay {

bool parse_double(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') {
    token.remove_prefix(1);                                    // from_chars refuses a leading '+'...
    if (!token.empty() && token.front() == '-') return false;  // ...but would read "+-1" as -1
  }
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, out);
  // Out-of-range values are errors: a pose or focal length that overflows a double is garbage.
  return ec == std::errc{} && ptr == end;
}

namespace {

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// Reads every whitespace-separated number of a small matrix file. Up to kMax are kept; count
// says how many there were.
template <std::size_t kMax>
Status read_numbers(const std::filesystem::path& file, std::array<double, kMax>& values, std::size_t& count) {
  TextLines lines;
  if (Status s = lines.open(file); !s) return s;
  count = 0;
  std::string_view line;
  while (lines.next(line)) {
    std::size_t pos = 0;
    std::string_view token;
    while (next_token(line, pos, token)) {
      double v = 0;
      if (!parse_double(token, v)) {
        return {StatusCode::corrupt_data, lines.where() + ": '" + printable(token) + "' is not a number"};
      }
      if (count < kMax) values[count] = v;
      ++count;
    }
  }
  if (lines.failed()) return {StatusCode::io_error, lines.name() + ": read failed"};
  return Status::ok();
}

// One entry of the matrix as the float that CameraMatrix stores. Checked in double first: a
// double outside float's range does not convert (undefined behaviour), and one that converts
// can still round to 0 (fx = 1e-300). A focal length must be a normal float, so that 1/f is finite.
Status to_float(const std::string& name, const char* field, double v, bool focal, float& out) {
  const bool fits = std::abs(v) <= static_cast<double>(FLT_MAX);
  const float f = fits ? static_cast<float>(v) : 0.0f;
  if (!fits || !std::isfinite(f) || (focal && !(std::isnormal(f) && f > 0))) {
    return {StatusCode::corrupt_data, name + ": " + field + " = " + number_text(v) + " does not fit a float" +
                                          (focal ? " (must be positive, 1.2e-38 to 3.4e+38)" : "")};
  }
  out = f;
  return Status::ok();
}

}  // namespace

Status read_camera_intrinsics(const std::filesystem::path& file, CameraMatrix& out) {
  std::array<double, 9> m{};
  std::size_t count = 0;
  if (Status s = read_numbers(file, m, count); !s) return s;
  const std::string name = escape_text(file.string());
  if (count != 9) {
    return {StatusCode::corrupt_data, name + ": expected 9 numbers (a 3x3 matrix), found " + std::to_string(count)};
  }
  for (double v : m) {
    if (!std::isfinite(v)) return {StatusCode::corrupt_data, name + ": values must be finite"};
  }
  if (!(m[0] > 0) || !(m[4] > 0)) {
    return {StatusCode::corrupt_data, name + ": fx and fy (entries 1 and 5) must be positive"};
  }
  if (m[1] != 0 || m[3] != 0) {
    return {StatusCode::corrupt_data, name + ": skew and entry (2,1) must be 0 for a pinhole camera"};
  }
  if (m[6] != 0 || m[7] != 0 || m[8] != 1) {
    return {StatusCode::corrupt_data, name + ": bottom row must be 0 0 1"};
  }
  CameraMatrix k;
  if (Status s = to_float(name, "fx (entry 1)", m[0], true, k.fx); !s) return s;
  if (Status s = to_float(name, "fy (entry 5)", m[4], true, k.fy); !s) return s;
  if (Status s = to_float(name, "cx (entry 3)", m[2], false, k.cx); !s) return s;
  if (Status s = to_float(name, "cy (entry 6)", m[5], false, k.cy); !s) return s;
  out = k;
  return Status::ok();
}

Status read_pose_4x4(const std::filesystem::path& file, pipe::Pose& T_world_from_cam, bool& has_pose) {
  std::array<double, 16> m{};
  std::size_t count = 0;
  has_pose = false;
  if (Status s = read_numbers(file, m, count); !s) return s;
  const std::string name = escape_text(file.string());
  if (count != 16) {
    return {StatusCode::corrupt_data, name + ": expected 16 numbers (a 4x4 matrix), found " + std::to_string(count)};
  }
  if (!std::all_of(m.begin(), m.end(), [](double v) { return std::isfinite(v); })) {
    return Status::ok();  // the dataset's mark for a frame without a pose
  }
  constexpr double kTolerance = 1e-3;
  if (std::abs(m[12]) > kTolerance || std::abs(m[13]) > kTolerance || std::abs(m[14]) > kTolerance ||
      std::abs(m[15] - 1.0) > kTolerance) {
    return {StatusCode::corrupt_data, name + ": bottom row must be 0 0 0 1"};
  }
  Eigen::Matrix3d R;
  R << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (error > kTolerance || R.determinant() < 0) {
    return {StatusCode::corrupt_data, name + ": the 3x3 block is not a rotation"};
  }
  T_world_from_cam = pipe::Pose::Identity();
  T_world_from_cam.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T_world_from_cam.translation() = Eigen::Vector3d(m[3], m[7], m[11]);
  has_pose = true;
  return Status::ok();
}

Status read_tum_trajectory(const std::filesystem::path& file, std::vector<TimedPose>& out) {
  out.clear();
  TextLines lines;
  if (Status s = lines.open(file); !s) return s;
  std::string_view line;
  while (lines.next(line)) {
    if (is_blank_or_comment(line)) continue;
    std::array<double, 8> v{};
    std::size_t pos = 0;
    std::size_t n = 0;
    std::string_view token;
    bool numbers = true;
    while (next_token(line, pos, token)) {
      if (n < v.size() && !parse_double(token, v[n])) numbers = false;
      ++n;
    }
    if (n != 8 || !numbers) {
      return {StatusCode::corrupt_data,
              lines.where() + ": expected 'timestamp tx ty tz qx qy qz qw', got '" + printable(line) + "'"};
    }
    if (!std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); })) {
      return {StatusCode::corrupt_data, lines.where() + ": values must be finite"};
    }
    // Scaled by its largest component first, so that no square overflows or underflows: qy =
    // 1e200 is a half turn about y, not an infinite norm that normalises to a zero quaternion.
    const Eigen::Vector4d q(v[4], v[5], v[6], v[7]);
    const double q_max = q.cwiseAbs().maxCoeff();
    const Eigen::Vector4d q_scaled = q_max > 0 ? Eigen::Vector4d(q / q_max) : q;
    const double q_norm = q_max * q_scaled.norm();
    if (!std::isfinite(q_norm)) {
      return {StatusCode::corrupt_data, lines.where() + ": quaternion length overflows a double"};
    }
    if (!(q_norm >= 1e-6)) return {StatusCode::corrupt_data, lines.where() + ": quaternion has zero length"};
    out.push_back({v[0], pipe::pose_from_tum(v[1], v[2], v[3], q_scaled[0], q_scaled[1], q_scaled[2], q_scaled[3])});
  }
  if (lines.failed()) return {StatusCode::io_error, lines.name() + ": read failed"};
  std::stable_sort(out.begin(), out.end(),
                   [](const TimedPose& a, const TimedPose& b) { return a.timestamp_s < b.timestamp_s; });
  return Status::ok();
}

std::ptrdiff_t nearest_pose(const std::vector<TimedPose>& poses, double t_s, double max_gap_s) {
  const auto after =
      std::lower_bound(poses.begin(), poses.end(), t_s, [](const TimedPose& p, double t) { return p.timestamp_s < t; });
  std::ptrdiff_t best = -1;
  double best_gap = max_gap_s;
  if (after != poses.end() && after->timestamp_s - t_s <= best_gap) {
    best = after - poses.begin();
    best_gap = after->timestamp_s - t_s;
  }
  if (after != poses.begin()) {
    const auto before = std::prev(after);
    if (t_s - before->timestamp_s <= best_gap) best = before - poses.begin();
  }
  return best;
}

}  // namespace sf::hal::replay
