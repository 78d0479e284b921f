#include "firmware/backends.hpp"

namespace sf::fw::backends {

Status make_freenect_sensor(std::unique_ptr<hal::DepthSensor>&) { return not_built("freenect"); }
Status make_fakenect_recorder(std::unique_ptr<hal::FrameRecorder>&) { return not_built("freenect"); }
bool fakenect_loaded() { return false; }

}  // namespace sf::fw::backends
