#include "hal/usb_cameras.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "base/quote.hpp"

namespace sf::hal::usb {
namespace {

constexpr std::uint16_t kPrimeSense = kPrimeSenseVendorId;
constexpr std::uint16_t kMicrosoft = kMicrosoftVendorId;

// PrimeSense PS1080 family (OpenNI2's PS1080 driver) and Kinect v1 (libfreenect's IDs).
constexpr KnownDevice kKnown[] = {
    {kPrimeSense, 0x0500, "PrimeSense PSDK 5.0 reference sensor", Role::camera, "openni2"},
    {kPrimeSense, 0x0600, "PrimeSense Carmine 1.08 / ASUS Xtion PRO", Role::camera, "openni2"},
    {kPrimeSense, 0x0601, "ASUS Xtion PRO LIVE / PrimeSense Carmine (with RGB)", Role::camera, "openni2"},
    {kPrimeSense, 0x0609, "PrimeSense Carmine 1.09 (short range)", Role::camera, "openni2"},
    {kMicrosoft, 0x02ae, "Microsoft Kinect v1 (Xbox 360) camera", Role::camera, "freenect"},
    {kMicrosoft, 0x02b0, "Microsoft Kinect v1 (Xbox 360) motor", Role::motor, "freenect"},
    {kMicrosoft, 0x02ad, "Microsoft Kinect v1 (Xbox 360) audio", Role::audio, "freenect"},
    {kMicrosoft, 0x02bf, "Microsoft Kinect for Windows v1 camera", Role::camera, "freenect"},
    {kMicrosoft, 0x02be, "Microsoft Kinect for Windows v1 audio", Role::audio, "freenect"},
};

std::string hex4(std::uint16_t v) {
  char text[8];
  std::snprintf(text, sizeof text, "%04x", v);
  return text;
}

}  // namespace

const char* to_string(Role role) {
  switch (role) {
    case Role::camera: return "camera";
    case Role::motor: return "motor";
    case Role::audio: return "audio";
  }
  return "unknown";
}

std::span<const KnownDevice> known_devices() { return kKnown; }

const KnownDevice* find_known(std::uint16_t vendor_id, std::uint16_t product_id) {
  for (const KnownDevice& d : kKnown)
    if (d.vendor_id == vendor_id && d.product_id == product_id) return &d;
  return nullptr;
}

std::string describe(const UsbDeviceInfo& device) {
  std::string text = hex4(device.vendor_id) + ":" + hex4(device.product_id);
  if (device.known) text += std::string(" ") + device.known->model;
  text += " at usb " + (device.port_path.empty() ? std::string("?") : device.port_path) + " (bus " +
          std::to_string(device.bus) + " address " + std::to_string(device.address) + ")";
  return text;
}

Status usb_device_for_video_node(const std::string& dev_path, UsbDeviceInfo& out, const std::string& sys_root) {
  namespace fs = std::filesystem;
  out = {};
  const std::string node = fs::path(dev_path).filename().string();
  const fs::path link = fs::path(sys_root) / "class" / "video4linux" / node / "device";
  std::error_code ec;
  fs::path dir = fs::canonical(link, ec);  // .../usb1/1-2/1-2:1.0: the interface
  if (ec) return {StatusCode::not_found, escape_text(dev_path) + ": no sysfs entry " + escape_text(link.string())};
  // Walk up from the interface to the first directory that is a USB device (has idVendor).
  for (int depth = 0; depth < 4 && !dir.empty(); ++depth, dir = dir.parent_path()) {
    if (!fs::exists(dir / "idVendor", ec)) continue;
    const auto read_hex = [&](const char* name, unsigned& value) {
      std::ifstream in(dir / name);
      return static_cast<bool>(in >> std::hex >> value);
    };
    const auto read_dec = [&](const char* name, unsigned& value) {
      std::ifstream in(dir / name);
      return static_cast<bool>(in >> std::dec >> value);
    };
    unsigned vid = 0, pid = 0, bus = 0, address = 0;
    if (!read_hex("idVendor", vid) || !read_hex("idProduct", pid) || !read_dec("busnum", bus) ||
        !read_dec("devnum", address) || vid > 0xffff || pid > 0xffff || bus > 255 || address > 255)
      return {StatusCode::corrupt_data,
              escape_text(dev_path) + ": unreadable USB attributes in " + escape_text(dir.string())};
    out.vendor_id = static_cast<std::uint16_t>(vid);
    out.product_id = static_cast<std::uint16_t>(pid);
    out.bus = static_cast<std::uint8_t>(bus);
    out.address = static_cast<std::uint8_t>(address);
    out.port_path = dir.filename().string();  // sysfs names USB devices by port path: "1-2.3"
    out.known = find_known(out.vendor_id, out.product_id);
    return Status::ok();
  }
  return {StatusCode::not_found, escape_text(dev_path) + ": not a USB device"};
}

// ---- wedge policy ----

WedgeWatchdog::WedgeWatchdog(WedgePolicy policy) : policy_(policy) {}

void WedgeWatchdog::start(std::int64_t now_ms) {
  last_frame_ms_ = now_ms;
  quiet_since_ms_ = now_ms;
  last_reset_ms_ = now_ms;
  resets_ = 0;
  given_up_ = false;
}

void WedgeWatchdog::frame_arrived(std::int64_t now_ms) {
  last_frame_ms_ = now_ms;
  quiet_since_ms_ = now_ms;
  if (resets_ > 0 && now_ms - last_reset_ms_ >= policy_.healthy_after_ms) resets_ = 0;
}

std::int64_t WedgeWatchdog::backoff_ms(int reset_number) const {
  if (reset_number <= 0) return 0;
  const double wait =
      static_cast<double>(policy_.first_backoff_ms) * std::pow(policy_.backoff_factor, reset_number - 1);
  return wait >= static_cast<double>(policy_.max_backoff_ms) ? policy_.max_backoff_ms : static_cast<std::int64_t>(wait);
}

WedgeWatchdog::Action WedgeWatchdog::poll(std::int64_t now_ms) {
  if (given_up_) return Action::give_up;
  if (now_ms - quiet_since_ms_ < policy_.wedged_after_ms) return Action::none;
  if (resets_ > 0 && now_ms - last_reset_ms_ < backoff_ms(resets_)) return Action::none;  // let the last one settle
  if (resets_ >= policy_.max_resets) {
    given_up_ = true;
    return Action::give_up;
  }
  ++resets_;
  last_reset_ms_ = now_ms;
  quiet_since_ms_ = now_ms;
  return Action::reset;
}

WedgeRecovery::WedgeRecovery(UsbDeviceInfo device, UsbResetter& resetter, WedgePolicy policy)
    : device_(std::move(device)), resetter_(resetter), watchdog_(policy) {}

Status WedgeRecovery::poll(std::int64_t now_ms) {
  switch (watchdog_.poll(now_ms)) {
    case WedgeWatchdog::Action::none: return Status::ok();
    case WedgeWatchdog::Action::reset: return resetter_.reset(device_);
    case WedgeWatchdog::Action::give_up: break;
  }
  return {StatusCode::io_error,
          describe(device_) + ": no frames for " + std::to_string(watchdog_.policy().wedged_after_ms) + " ms after " +
              std::to_string(watchdog_.resets()) + " USB resets; giving up (unplug it and plug it back)"};
}

}  // namespace sf::hal::usb
