#include "firmware/backends.hpp"
#include "hal/freenect/depth_sensor_freenect.hpp"
#include "hal/freenect/fakenect_recorder.hpp"

namespace sf::fw::backends {

Status make_freenect_sensor(std::unique_ptr<hal::DepthSensor>& out) {
  out = std::make_unique<hal::freenect::FreenectDepthSensor>();
  return Status::ok();
}

Status make_fakenect_recorder(std::unique_ptr<hal::FrameRecorder>& out) {
  out = std::make_unique<hal::freenect::FakenectRecorder>();
  return Status::ok();
}

bool fakenect_loaded() { return hal::freenect::fakenect_loaded(); }

}  // namespace sf::fw::backends
