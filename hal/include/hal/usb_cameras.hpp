#pragma once
// USB depth cameras without libusb: which VID:PIDs are ours, the USB device behind a V4L2
// node (from sysfs), and when and how often a wedged camera is reset. The libusb side
// (enumeration, hotplug, the real reset) is the sf_hal_usb backend: hal/usb/usb_devices.hpp.
//
// The table's IDs are the ones Debian's own udev rules grant (60-libopenni2-0.rules,
// 60-libfreenect0.5.rules); a test checks them against those files when they are installed.
#include <cstdint>
#include <span>
#include <string>

#include "base/status.hpp"

namespace sf::hal::usb {

// The USB vendors of the known devices: PrimeSense and Microsoft.
inline constexpr std::uint16_t kPrimeSenseVendorId = 0x1d27;
inline constexpr std::uint16_t kMicrosoftVendorId = 0x045e;

enum class Role { camera, motor, audio };
const char* to_string(Role role);

struct KnownDevice {
  std::uint16_t vendor_id;
  std::uint16_t product_id;
  const char* model;
  Role role;
  const char* backend;  // the --source scheme that streams it: "openni2" or "freenect"
};

// Every depth-camera USB function we recognise.
std::span<const KnownDevice> known_devices();
// nullptr when vid:pid is not one of ours.
const KnownDevice* find_known(std::uint16_t vendor_id, std::uint16_t product_id);

struct UsbDeviceInfo {
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::uint8_t bus = 0;
  std::uint8_t address = 0;
  std::string port_path;  // "1-2.3": bus, then ports from the root; stable across a reset
  const KnownDevice* known = nullptr;
};
// "045e:02ae Microsoft Kinect v1 camera at usb 1-2.3 (bus 1 address 7)"
std::string describe(const UsbDeviceInfo& device);

// The USB device behind a V4L2 node ("/dev/video2"), from sysfs
// (SYS/class/video4linux/video2/device -> the interface -> its device's busnum, devnum,
// idVendor, idProduct), so that a wedged UVC camera can be reset too. known is set only for
// the table's IDs. not_found when the node is not a USB device.
Status usb_device_for_video_node(const std::string& dev_path, UsbDeviceInfo& out, const std::string& sys_root = "/sys");

// The seam in front of libusb_reset_device, so the recovery policy is testable.
class UsbResetter {
 public:
  virtual ~UsbResetter() = default;
  // Resets the device (a USB port reset: it re-enumerates). not_found when it is gone.
  virtual Status reset(const UsbDeviceInfo& device) = 0;
};

// When to call a device wedged and how often to reset it. Times in milliseconds.
struct WedgePolicy {
  std::int64_t wedged_after_ms = 2000;   // no frame for this long: wedged
  std::int64_t first_backoff_ms = 1000;  // after reset k, wait first * factor^(k-1) before the next
  double backoff_factor = 2.0;
  std::int64_t max_backoff_ms = 30000;
  int max_resets = 3;                     // then give up
  std::int64_t healthy_after_ms = 10000;  // frames flowing this long after a reset: count starts over
};

// Watches frame arrivals on a fake-able clock (the caller passes now_ms): the capture thread
// calls frame_arrived() per frame and poll() now and then, and acts on what poll() says.
// No allocation, no system calls.
class WedgeWatchdog {
 public:
  enum class Action { none, reset, give_up };

  explicit WedgeWatchdog(WedgePolicy policy = {});
  // (Re)arms: the stream started at now_ms, with no resets behind it.
  void start(std::int64_t now_ms);
  void frame_arrived(std::int64_t now_ms);
  // reset: reset the device now (counted). give_up: max_resets did not help; it stays given up
  // until start().
  Action poll(std::int64_t now_ms);

  int resets() const { return resets_; }
  bool given_up() const { return given_up_; }
  // The wait after the k-th reset (1-based), capped.
  std::int64_t backoff_ms(int reset_number) const;
  const WedgePolicy& policy() const { return policy_; }

 private:
  WedgePolicy policy_;
  std::int64_t last_frame_ms_ = 0;
  std::int64_t last_reset_ms_ = 0;
  std::int64_t quiet_since_ms_ = 0;  // last frame or last reset, whichever is later
  int resets_ = 0;
  bool given_up_ = false;
};

// The watchdog and a resetter together, for one device: poll() resets it when the watchdog
// says so and returns the one-line error when it gives up.
class WedgeRecovery {
 public:
  WedgeRecovery(UsbDeviceInfo device, UsbResetter& resetter, WedgePolicy policy = {});
  void start(std::int64_t now_ms) { watchdog_.start(now_ms); }
  void frame_arrived(std::int64_t now_ms) { watchdog_.frame_arrived(now_ms); }
  // ok while healthy or after a reset it made; io_error naming the device once it gives up;
  // a failed reset's own status (not_found: the device is gone, leave it to hotplug).
  Status poll(std::int64_t now_ms);
  const WedgeWatchdog& watchdog() const { return watchdog_; }

 private:
  UsbDeviceInfo device_;
  UsbResetter& resetter_;
  WedgeWatchdog watchdog_;
};

}  // namespace sf::hal::usb
