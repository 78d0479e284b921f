#include "firmware/backends.hpp"
#include "hal/usb/usb_devices.hpp"

namespace sf::fw::backends {

Status enumerate_usb_cameras(std::vector<hal::usb::UsbDeviceInfo>& out) { return hal::usb::enumerate_known(out); }

Status make_usb_resetter(std::unique_ptr<hal::usb::UsbResetter>& out) {
  out = hal::usb::make_libusb_resetter();
  return Status::ok();
}

}  // namespace sf::fw::backends
