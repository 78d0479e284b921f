#pragma once
// The sf_hal_usb backend: USB depth cameras through libusb-1.0: which known cameras are
// plugged in, when they come and go (hotplug), and the real port reset of a wedged one.
#include <functional>
#include <memory>
#include <vector>

#include "hal/usb_cameras.hpp"

namespace sf::hal::usb {

// The known devices plugged in now, through the real libusb. ok and empty when there are none.
Status enumerate_known(std::vector<UsbDeviceInfo>& out);

// Arrivals and departures of known devices, through libusb's hotplug callbacks. Events are
// delivered from inside poll(), on the caller's thread.
class HotplugWatch {
 public:
  struct Event {
    bool arrived = false;  // false: it left
    UsbDeviceInfo device;
  };
  using Callback = std::function<void(const Event&)>;

  HotplugWatch();
  ~HotplugWatch();
  HotplugWatch(const HotplugWatch&) = delete;
  HotplugWatch& operator=(const HotplugWatch&) = delete;

  // unsupported when libusb cannot watch on this platform (LIBUSB_CAP_HAS_HOTPLUG).
  // enumerate_present: also report the known devices already plugged in, as arrivals.
  Status start(Callback callback, bool enumerate_present = false);
  // Handles pending USB events for at most timeout_ms.
  Status poll(int timeout_ms);
  void stop();
  bool started() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The real reset, through libusb_reset_device.
std::unique_ptr<UsbResetter> make_libusb_resetter();

}  // namespace sf::hal::usb
