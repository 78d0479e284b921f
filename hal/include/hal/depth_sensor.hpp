#pragma once
// The interface every depth source implements: OpenNI2, libfreenect, V4L2, file replays and
// the synthetic scene. The caller owns the frame slot; read() fills it and never allocates.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"

namespace sf::hal {

// What the device sends on the wire; every depth format reaches the slot as millimetres.
enum class PixelFormat {
  depth_mm,     // 16-bit millimetres (OpenNI2 DEPTH_1_MM, FREENECT_DEPTH_MM, replays)
  disparity11,  // Kinect v1 raw 11-bit disparity (FREENECT_DEPTH_11BIT), converted by a LUT
  z16,          // V4L2 Z16 (RealSense): 16-bit depth in device units (scale from the device)
  y16,          // V4L2 Y16 (gspca Kinect): 16-bit little-endian, 11 bits of disparity used
  y10b,         // V4L2 Y10B (gspca Kinect): 10-bit values packed big-endian, 4 to 5 bytes
  rgb888,       // colour: 8-bit R, G, B
};
const char* to_string(PixelFormat format);

struct DepthMode {
  int width = 0;
  int height = 0;
  int fps = 0;
  PixelFormat format = PixelFormat::depth_mm;
  bool operator==(const DepthMode&) const = default;
};
// "640x480@30 depth_mm": how modes are named in errors and in `scanforge devices`.
std::string to_string(const DepthMode& mode);

struct SensorInfo {
  std::string uri;    // what open() takes, e.g. "tum:/data/fr1_rpy"
  std::string model;  // human-readable, e.g. "TUM RGB-D replay"
  std::vector<DepthMode> modes;
  std::vector<DepthMode> color_modes;  // empty: no colour stream
};

// What a live backend counts as it streams; file and synthetic sources report zeros.
struct SensorCounters {
  std::uint64_t corrupt_dropped = 0;  // short or undecodable frames, never passed on
  std::uint64_t reconnects = 0;       // times the device came back after `disconnected`
};

// One slot of the capture ring. allocate() sizes it once from the selected mode.
struct DepthFrame {
  pipe::DepthImage depth_mm;  // 0 = no measurement
  double timestamp_s = 0.0;
  std::uint64_t index = 0;  // 0-based frame number in the stream
  // The device's own clock, microseconds, as it sent it (libfreenect: 32-bit, wraps); 0 = none.
  std::uint64_t device_timestamp_us = 0;
  bool has_ground_truth = false;
  pipe::Pose T_world_from_cam_truth = pipe::Pose::Identity();
  // Colour, when a colour mode was selected: sized by allocate_color(), else empty.
  pipe::ColorImage color;
  bool has_color = false;  // this frame's colour is fresh

  void allocate(const DepthMode& mode) { depth_mm.allocate(mode.width, mode.height); }
  void allocate_color(const DepthMode& mode) { color.allocate(mode.width, mode.height); }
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
  // Fills a slot allocated for mode(), waiting as long as the source needs. Returns
  // end_of_stream after the last frame, disconnected when a live device went away (the
  // caller may open() it again), and never passes on a corrupt or short frame.
  virtual Status read(DepthFrame& slot) = 0;
  // As read(), but waits at most timeout_ms for a live device's next frame: timeout when
  // none came. Sources that never wait (files, synthetic) need not override it.
  virtual Status read_for(DepthFrame& slot, int timeout_ms) {
    (void)timeout_ms;
    return read(slot);
  }
  // Intrinsics at the selected mode's resolution.
  virtual Status intrinsics(pipe::Intrinsics& out) const = 0;

  // Colour is optional: a backend without it returns unsupported from each of these.
  virtual Status list_color_modes(std::vector<DepthMode>& out) const;
  // Turns the colour stream on in this mode (before start()); read() then fills slot.color.
  virtual Status select_color_mode(const DepthMode& mode);
  virtual Status color_intrinsics(pipe::Intrinsics& out) const;
  // Depth resampled into the colour camera's view by the device itself (OpenNI2
  // IMAGE_REGISTRATION_DEPTH_TO_COLOR, FREENECT_DEPTH_REGISTERED); before start().
  virtual Status set_depth_to_color_registration(bool on);

  virtual SensorCounters counters() const { return {}; }
  // Frames a finite source (file, synthetic) will deliver from start(); 0 = unknown or live.
  virtual std::uint64_t stream_length() const { return 0; }
};

}  // namespace sf::hal
