#include "firmware/backends.hpp"

namespace sf::fw::backends {

Status make_v4l2_sensor(double, std::unique_ptr<hal::DepthSensor>&) { return not_built("v4l2"); }

}  // namespace sf::fw::backends
