#pragma once
// tum:DIR, the TUM RGB-D benchmark's layout: DIR/depth.txt lists "timestamp filename" (with
// '#' comments), each a 16-bit grey PNG at raw_per_metre units per metre (5000 in TUM).
// Depth reaches the slot as millimetres, rounded; 0 stays 0 (no measurement).
//
// Intrinsics: DIR/camera-intrinsics.txt (3x3) when present, else the benchmark's published
// values picked by the directory's name (freiburg1/fr1, freiburg2/fr2, freiburg3/fr3), else
// the TUM default 525/525/319.5/239.5. Ground truth: DIR/groundtruth.txt when present, matched
// to each depth frame by nearest timestamp within 20 ms.
#include <array>
#include <string_view>

#include "hal/replay/depth_sensor_replay.hpp"
#include "hal/replay/replay_files.hpp"

namespace sf::hal::replay {

struct NamedCamera {
  CameraMatrix camera;
  std::array<float, 5> distortion;  // k1 k2 p1 p2 k3, as pipe::Intrinsics::distortion
  const char* label;                // "freiburg1 defaults", ...
};

// The TUM benchmark's intrinsics for a sequence directory called dir_name (case-insensitive).
NamedCamera tum_intrinsics_for_name(std::string_view dir_name);

class TumDepthSensor final : public ReplayDepthSensor {
 public:
  static constexpr double kDefaultRawPerMetre = 5000.0;
  static constexpr double kMaxTruthGapS = 0.020;

  explicit TumDepthSensor(double raw_per_metre = kDefaultRawPerMetre);

  // uri is the whole "tum:DIR"; any other scheme is invalid_argument. Reads depth.txt,
  // checks that every listed PNG exists and that timestamps increase, reads intrinsics and
  // ground truth, and takes the mode from the first PNG's size (at 30 fps).
  Status open(std::string_view uri) override;
};

}  // namespace sf::hal::replay
