#include "firmware/backends.hpp"

namespace sf::fw::backends {

Status make_openni2_sensor(std::unique_ptr<hal::DepthSensor>&) { return not_built("openni2"); }
Status make_oni_recorder(std::unique_ptr<hal::FrameRecorder>&) { return not_built("openni2"); }

}  // namespace sf::fw::backends
