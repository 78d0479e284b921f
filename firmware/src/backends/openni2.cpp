#include "firmware/backends.hpp"
#include "hal/openni2/depth_sensor_openni2.hpp"
#include "hal/openni2/frame_recorder_oni.hpp"

namespace sf::fw::backends {

Status make_openni2_sensor(std::unique_ptr<hal::DepthSensor>& out) {
  out = std::make_unique<hal::openni2::OpenNI2DepthSensor>();
  return Status::ok();
}

Status make_oni_recorder(std::unique_ptr<hal::FrameRecorder>& out) {
  out = std::make_unique<hal::openni2::OniFrameRecorder>();
  return Status::ok();
}

}  // namespace sf::fw::backends
