#include "firmware/appliance/open_later_sensor.hpp"

#include <utility>

#include "base/quote.hpp"

namespace sf::fw::app {

Status OpenLaterSensor::open(std::string_view uri) {
  uri_ = std::string(uri);
  std::string device;  // "auto" is resolved at each attempt: the camera may be another one now
  if (Status s = resolve_source(uri_, device); !s) return s;
  std::unique_ptr<hal::DepthSensor> sensor;
  if (Status s = open_source(device, options_, sensor); !s) return s;
  if (is_live_source(device)) sensor = make_reconnecting(std::move(sensor), device, live_policy_);
  inner_ = std::move(sensor);
  return Status::ok();
}

Status OpenLaterSensor::not_open() const {
  return {StatusCode::not_started, escape_text(uri_) + ": the sensor is not open"};
}

Status OpenLaterSensor::enumerate(std::vector<hal::SensorInfo>& out) {
  return inner_ ? inner_->enumerate(out) : not_open();
}
Status OpenLaterSensor::list_modes(std::vector<hal::DepthMode>& out) const {
  return inner_ ? inner_->list_modes(out) : not_open();
}
Status OpenLaterSensor::select_mode(const hal::DepthMode& mode) {
  return inner_ ? inner_->select_mode(mode) : not_open();
}
Status OpenLaterSensor::start() { return inner_ ? inner_->start() : not_open(); }
Status OpenLaterSensor::stop() { return inner_ ? inner_->stop() : not_open(); }
Status OpenLaterSensor::read(hal::DepthFrame& slot) { return inner_ ? inner_->read(slot) : not_open(); }
Status OpenLaterSensor::read_for(hal::DepthFrame& slot, int timeout_ms) {
  return inner_ ? inner_->read_for(slot, timeout_ms) : not_open();
}
Status OpenLaterSensor::intrinsics(pipe::Intrinsics& out) const {
  return inner_ ? inner_->intrinsics(out) : not_open();
}
Status OpenLaterSensor::list_color_modes(std::vector<hal::DepthMode>& out) const {
  return inner_ ? inner_->list_color_modes(out) : not_open();
}
Status OpenLaterSensor::select_color_mode(const hal::DepthMode& mode) {
  return inner_ ? inner_->select_color_mode(mode) : not_open();
}
Status OpenLaterSensor::color_intrinsics(pipe::Intrinsics& out) const {
  return inner_ ? inner_->color_intrinsics(out) : not_open();
}
Status OpenLaterSensor::set_depth_to_color_registration(bool on) {
  return inner_ ? inner_->set_depth_to_color_registration(on) : not_open();
}

}  // namespace sf::fw::app
