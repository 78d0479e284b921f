#include "firmware/backends.hpp"
#include "hal/v4l2/depth_sensor_v4l2.hpp"

namespace sf::fw::backends {

Status make_v4l2_sensor(double depth_unit_mm, std::unique_ptr<hal::DepthSensor>& out) {
  using hal::v4l2::V4l2DepthSensor;
  out = std::make_unique<V4l2DepthSensor>(depth_unit_mm > 0 ? depth_unit_mm : V4l2DepthSensor::kDefaultDepthUnitMm);
  return Status::ok();
}

}  // namespace sf::fw::backends
