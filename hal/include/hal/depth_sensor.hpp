#pragma once
// The interface every depth source implements: OpenNI2, libfreenect, V4L2, file replays and
// the synthetic scene. The caller owns the frame slot; read() fills it and never allocates.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hal/status.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"

namespace sf::hal {

struct DepthMode {
  int width = 0;
  int height = 0;
  int fps = 0;
  bool operator==(const DepthMode&) const = default;
};

struct SensorInfo {
  std::string uri;    // what open() takes, e.g. "tum:/data/fr1_rpy"
  std::string model;  // human-readable, e.g. "TUM RGB-D replay"
  std::vector<DepthMode> modes;
};

// One slot of the capture ring. allocate() sizes it once from the selected mode.
struct DepthFrame {
  pipe::DepthImage depth_mm;  // 0 = no measurement
  double timestamp_s = 0.0;
  std::uint64_t index = 0;    // 0-based frame number in the stream
  bool has_ground_truth = false;
  pipe::Pose T_world_from_cam_truth = pipe::Pose::Identity();

  void allocate(const DepthMode& mode) { depth_mm.allocate(mode.width, mode.height); }
};

class DepthSensor {
 public:
  virtual ~DepthSensor() = default;

  // Lists the devices or streams this backend can see right now.
  virtual Status enumerate(std::vector<SensorInfo>& out) = 0;
  // Opens one device or stream; the URI's scheme is already the backend's own.
  virtual Status open(std::string_view uri) = 0;
  virtual Status list_modes(std::vector<DepthMode>& out) const = 0;
  virtual Status select_mode(const DepthMode& mode) = 0;
  virtual DepthMode mode() const = 0;
  virtual Status start() = 0;
  virtual Status stop() = 0;
  // Fills a slot allocated for mode(). Returns end_of_stream after the last frame.
  virtual Status read(DepthFrame& slot) = 0;
  // Intrinsics at the selected mode's resolution.
  virtual Status intrinsics(pipe::Intrinsics& out) const = 0;
};

}  // namespace sf::hal
