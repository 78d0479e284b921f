// Fuzzes sf::hal::replay::read_pose_4x4 (7-Scenes frame-XXXXXX.pose.txt) on a scratch file.
// Invariants: a pose it returns is a proper rigid transform with a finite translation; "no pose"
// needs a non-finite value in the text; a failure is corrupt_data, one line naming the file.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "hal/replay/replay_files.hpp"

namespace {

bool mentions_non_finite(const std::uint8_t* data, std::size_t size) {
  std::string lower(reinterpret_cast<const char*>(data), size);
  for (char& c : lower) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return lower.find("inf") != std::string::npos || lower.find("nan") != std::string::npos;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sf;
  using namespace sf::hal;
  const auto file = sf::fuzz::ScratchDir::get().write("frame-000000.pose.txt", data, size);
  sf::pipe::Pose sentinel = sf::pipe::Pose::Identity();
  sentinel.translation() = Eigen::Vector3d(-7.0, -8.0, -9.0);
  sf::pipe::Pose T = sentinel;
  bool has_pose = true;
  const Status s = replay::read_pose_4x4(file, T, has_pose);
  if (!s) {
    sf::fuzz::check(s.code() == StatusCode::corrupt_data, "pose error is not corrupt_data", s.message());
    sf::fuzz::check_one_line(s.message(), "pose error is not one line");
    sf::fuzz::check(s.message().starts_with(file.string()), "pose error does not name the file", s.message());
    sf::fuzz::check(!has_pose, "failed read_pose_4x4 left has_pose set");
    return 0;
  }
  if (!has_pose) {
    sf::fuzz::check(mentions_non_finite(data, size), "pose refused as non-finite without inf or nan in the text");
    sf::fuzz::check(T.matrix() == sentinel.matrix(), "read_pose_4x4 without a pose changed the output");
    return 0;
  }
  const Eigen::Matrix3d R = T.linear();
  const double error = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  sf::fuzz::check(std::isfinite(error) && error < 1e-9, "pose rotation is not orthonormal after re-orthonormalising");
  sf::fuzz::check(R.determinant() > 0.5, "pose rotation is a reflection");
  sf::fuzz::check(T.translation().allFinite(), "pose translation is not finite");
  sf::fuzz::check(T.matrix().row(3) == Eigen::RowVector4d(0, 0, 0, 1), "pose bottom row is not 0 0 0 1");
  return 0;
}
