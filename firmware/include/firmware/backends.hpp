#pragma once
// The optional backends, each a library of its own (hal/src/<name>/, sf_hal_<name>) that a
// configure option leaves out (-DSCANFORGE_WITH_<NAME>=OFF). Firmware reaches them only through
// these calls; for a backend left out, CMake builds firmware/src/backends/<name>_off.cpp
// instead, whose calls return StatusCode::unsupported naming the option.
#include <memory>
#include <string>
#include <vector>

#include "base/status.hpp"
#include "firmware/appliance/appliance_config.hpp"
#include "hal/buttons.hpp"
#include "hal/depth_sensor.hpp"
#include "hal/frame_recorder.hpp"
#include "hal/gpio_chip.hpp"
#include "hal/leds.hpp"
#include "hal/usb_cameras.hpp"

namespace sf::fw::backends {

// OpenNI2 (sf_hal_openni2): PrimeSense-class cameras and .oni files.
Status make_openni2_sensor(std::unique_ptr<hal::DepthSensor>& out);
Status make_oni_recorder(std::unique_ptr<hal::FrameRecorder>& out);

// libfreenect (sf_hal_freenect): Kinect v1, and fakenect dumps.
Status make_freenect_sensor(std::unique_ptr<hal::DepthSensor>& out);
Status make_fakenect_recorder(std::unique_ptr<hal::FrameRecorder>& out);
// Whether the libfreenect in this process is fakenect's file replay (false when not built).
bool fakenect_loaded();

// V4L2 (sf_hal_v4l2): UVC depth cameras. depth_unit_mm: the Z16 unit when a URI does not give
// one; 0: the backend's default (1 mm).
Status make_v4l2_sensor(double depth_unit_mm, std::unique_ptr<hal::DepthSensor>& out);

// libusb (sf_hal_usb): the known cameras on the bus, and the real reset of a wedged one.
Status enumerate_usb_cameras(std::vector<hal::usb::UsbDeviceInfo>& out);
Status make_usb_resetter(std::unique_ptr<hal::usb::UsbResetter>& out);

// libgpiod (sf_hal_gpiod): buttons and LEDs on GPIO lines, and the board's chips.
Status open_gpiod_buttons(const app::ButtonsSettings& settings, std::unique_ptr<hal::Buttons>& out);
Status open_gpiod_leds(const app::LedsSettings& settings, std::unique_ptr<hal::Leds>& out);
Status list_gpio_chips(std::vector<hal::GpioChipInfo>& out);

// The error of a call into a backend that this build left out: unsupported, naming the option
// that builds it (backend "openni2": SCANFORGE_WITH_OPENNI2).
Status not_built(const std::string& backend);

}  // namespace sf::fw::backends
