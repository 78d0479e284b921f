#include "firmware/backends.hpp"

namespace sf::fw::backends {

Status enumerate_usb_cameras(std::vector<hal::usb::UsbDeviceInfo>& out) {
  out.clear();
  return not_built("usb");
}
Status make_usb_resetter(std::unique_ptr<hal::usb::UsbResetter>&) { return not_built("usb"); }

}  // namespace sf::fw::backends
