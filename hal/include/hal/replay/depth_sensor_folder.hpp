#pragma once
// folder:DIR, the Microsoft 7-Scenes layout: DIR/frame-XXXXXX.depth.png (16-bit grey,
// millimetres at the default raw_per_metre 1000; both 0 and 65535 mean no measurement),
// optional DIR/frame-XXXXXX.pose.txt (4x4 camera-to-world, the ground truth), and
// DIR/camera-intrinsics.txt (3x3). Frames play in number order; gaps are allowed. Folders have
// no clock: frame number i gets timestamp i / 30.0 s, so a gap in numbers is a gap in time.
#include <string_view>

#include "hal/replay/depth_sensor_replay.hpp"

namespace sf::hal::replay {

class FolderDepthSensor final : public ReplayDepthSensor {
 public:
  static constexpr double kDefaultRawPerMetre = 1000.0;
  // 7-Scenes publishes no intrinsics file; its documentation gives these for its Kinect.
  static constexpr float kDefaultFocalPx = 585.0f;
  static constexpr float kDefaultCx = 320.0f;
  static constexpr float kDefaultCy = 240.0f;

  explicit FolderDepthSensor(double raw_per_metre = kDefaultRawPerMetre);

  // uri is the whole "folder:DIR"; any other scheme is invalid_argument. Lists the depth PNGs,
  // reads every pose file and the intrinsics, and takes the mode from the first PNG's size.
  Status open(std::string_view uri) override;
};

}  // namespace sf::hal::replay
