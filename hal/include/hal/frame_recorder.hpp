#pragma once
// Writes what a source delivers, frame by frame, for `scanforge record`: one backend per
// --format (oni, fakenect, folder). The recorder is opened on the source itself, since some
// formats record the device's own stream (openni::Recorder attaches to an OpenNI2 stream) and
// others only its frames.
#include <string>

#include "base/status.hpp"
#include "hal/depth_sensor.hpp"

namespace sf::hal {

class FrameRecorder {
 public:
  virtual ~FrameRecorder() = default;
  // Creates the recording at path for source (opened, mode selected, not started yet).
  // invalid_argument when this format cannot record that source, naming both.
  virtual Status open(const std::string& path, DepthSensor& source) = 0;
  // Called once per frame read from the source, in order.
  virtual Status write(const DepthFrame& frame) = 0;
  // Completes the recording; the files are whole only after this returns ok.
  virtual Status close() = 0;
};

}  // namespace sf::hal
