#include "hal/usb/usb_devices.hpp"

#include <libusb.h>

#include <array>
#include <string>

namespace sf::hal::usb {
namespace {

// libusb's contexts are per call: enumeration and resets are rare and not per frame.
struct Context {
  libusb_context* ctx = nullptr;
  int error = 0;
  Context() { error = libusb_init(&ctx); }
  ~Context() {
    if (ctx) libusb_exit(ctx);
  }
};

Status libusb_failure(const std::string& what, int error) {
  return {error == LIBUSB_ERROR_ACCESS                                         ? StatusCode::io_error
          : error == LIBUSB_ERROR_NO_DEVICE || error == LIBUSB_ERROR_NOT_FOUND ? StatusCode::not_found
                                                                               : StatusCode::io_error,
          what + ": " + libusb_strerror(static_cast<libusb_error>(error)) +
              (error == LIBUSB_ERROR_ACCESS ? " (install the udev rules; see docs/sensors.md, 'Permissions')" : "")};
}

UsbDeviceInfo info_of(libusb_device* dev, const libusb_device_descriptor& desc) {
  UsbDeviceInfo info;
  info.vendor_id = desc.idVendor;
  info.product_id = desc.idProduct;
  info.bus = libusb_get_bus_number(dev);
  info.address = libusb_get_device_address(dev);
  info.port_path = std::to_string(info.bus);
  std::array<std::uint8_t, 8> ports{};
  const int n = libusb_get_port_numbers(dev, ports.data(), static_cast<int>(ports.size()));
  for (int i = 0; i < n; ++i) {  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "-" + string
    info.port_path += i == 0 ? '-' : '.';
    info.port_path += std::to_string(ports[i]);
  }
  info.known = find_known(desc.idVendor, desc.idProduct);
  return info;
}

}  // namespace

Status enumerate_known(std::vector<UsbDeviceInfo>& out) {
  out.clear();
  Context c;
  if (c.error) return libusb_failure("libusb_init", c.error);
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(c.ctx, &list);
  if (n < 0) return libusb_failure("libusb_get_device_list", static_cast<int>(n));
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor desc{};
    if (libusb_get_device_descriptor(list[i], &desc) != 0) continue;
    if (!find_known(desc.idVendor, desc.idProduct)) continue;
    out.push_back(info_of(list[i], desc));
  }
  libusb_free_device_list(list, 1);
  return Status::ok();
}

// ---- hotplug ----

struct HotplugWatch::Impl {
  libusb_context* ctx = nullptr;
  std::vector<libusb_hotplug_callback_handle> handles;
  Callback callback;

  static int LIBUSB_CALL on_event(libusb_context*, libusb_device* dev, libusb_hotplug_event event, void* user) {
    auto* self = static_cast<Impl*>(user);
    libusb_device_descriptor desc{};
    if (libusb_get_device_descriptor(dev, &desc) != 0 || !find_known(desc.idVendor, desc.idProduct)) return 0;
    Event e;
    e.arrived = event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED;
    e.device = info_of(dev, desc);
    if (self->callback) self->callback(e);
    return 0;  // stay registered
  }
};

HotplugWatch::HotplugWatch() : impl_(std::make_unique<Impl>()) {}
HotplugWatch::~HotplugWatch() { stop(); }

bool HotplugWatch::started() const { return impl_->ctx != nullptr; }

Status HotplugWatch::start(Callback callback, bool enumerate_present) {
  stop();
  if (!libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG))
    return {StatusCode::unsupported, "usb: this libusb cannot watch for hotplug (LIBUSB_CAP_HAS_HOTPLUG)"};
  if (const int error = libusb_init(&impl_->ctx); error) {
    impl_->ctx = nullptr;
    return libusb_failure("libusb_init", error);
  }
  impl_->callback = std::move(callback);
  for (const std::uint16_t vendor : {kPrimeSenseVendorId, kMicrosoftVendorId}) {
    libusb_hotplug_callback_handle handle = 0;
    const int error = libusb_hotplug_register_callback(
        impl_->ctx,
        static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED | LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT),
        enumerate_present ? LIBUSB_HOTPLUG_ENUMERATE : static_cast<libusb_hotplug_flag>(0), vendor,
        LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY, &Impl::on_event, impl_.get(), &handle);
    if (error) {
      stop();
      return libusb_failure("libusb_hotplug_register_callback", error);
    }
    impl_->handles.push_back(handle);
  }
  return Status::ok();
}

Status HotplugWatch::poll(int timeout_ms) {
  if (!impl_->ctx) return {StatusCode::not_started, "usb: hotplug poll() before start()"};
  timeval tv{timeout_ms / 1000, (timeout_ms % 1000) * 1000};
  if (const int error = libusb_handle_events_timeout_completed(impl_->ctx, &tv, nullptr);
      error && error != LIBUSB_ERROR_INTERRUPTED)
    return libusb_failure("libusb_handle_events", error);
  return Status::ok();
}

void HotplugWatch::stop() {
  if (!impl_->ctx) return;
  for (const libusb_hotplug_callback_handle h : impl_->handles) libusb_hotplug_deregister_callback(impl_->ctx, h);
  impl_->handles.clear();
  libusb_exit(impl_->ctx);
  impl_->ctx = nullptr;
  impl_->callback = nullptr;
}

// ---- reset ----

namespace {

class LibusbResetter final : public UsbResetter {
 public:
  Status reset(const UsbDeviceInfo& device) override {
    const std::string what = "usb reset of " + describe(device);
    Context c;
    if (c.error) return libusb_failure("libusb_init", c.error);
    libusb_device** list = nullptr;
    const ssize_t n = libusb_get_device_list(c.ctx, &list);
    if (n < 0) return libusb_failure(what, static_cast<int>(n));
    // The port path outlives a re-enumeration; the address does not.
    libusb_device* target = nullptr;
    for (ssize_t i = 0; i < n && !target; ++i) {
      libusb_device_descriptor desc{};
      if (libusb_get_device_descriptor(list[i], &desc) != 0) continue;
      if (desc.idVendor != device.vendor_id || desc.idProduct != device.product_id) continue;
      const UsbDeviceInfo here = info_of(list[i], desc);
      if ((!device.port_path.empty() && here.port_path == device.port_path) ||
          (here.bus == device.bus && here.address == device.address))
        target = list[i];
    }
    Status result;
    if (!target) {
      result = {StatusCode::not_found, what + ": the device is not plugged in"};
    } else {
      libusb_device_handle* handle = nullptr;
      if (const int error = libusb_open(target, &handle); error) {
        result = libusb_failure(what, error);
      } else {
        // NOT_FOUND here means it re-enumerated: the reset worked, and it must be reopened.
        const int error2 = libusb_reset_device(handle);
        if (error2 && error2 != LIBUSB_ERROR_NOT_FOUND) result = libusb_failure(what, error2);
        libusb_close(handle);
      }
    }
    libusb_free_device_list(list, 1);
    return result;
  }
};

}  // namespace

std::unique_ptr<UsbResetter> make_libusb_resetter() { return std::make_unique<LibusbResetter>(); }

}  // namespace sf::hal::usb
