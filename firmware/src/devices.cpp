#include "firmware/devices.hpp"

#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "base/quote.hpp"
#include "firmware/backends.hpp"
#include "hal/gpio_chip.hpp"
#include "hal/sensor_errors.hpp"
#include "hal/usb_cameras.hpp"

namespace sf::fw {
namespace {

std::string mode_list(const std::vector<hal::DepthMode>& modes) {
  std::string text;
  for (const hal::DepthMode& m : modes) text += (text.empty() ? "" : ", ") + hal::to_string(m);
  return text.empty() ? "none" : text;
}

void print_device(const hal::SensorInfo& d, std::ostream& out) {
  out << "  " << escape_text(d.uri) << "  " << escape_text(d.model) << "\n";
  out << "    depth: " << mode_list(d.modes) << "\n";
  if (!d.color_modes.empty()) out << "    colour: " << mode_list(d.color_modes) << "\n";
}

}  // namespace

int list_devices(std::span<const SourceScheme> schemes, std::ostream& out, std::ostream& err) {
  std::vector<std::string_view> tried;
  std::size_t hardware_found = 0;
  bool printed_builtin_heading = false;
  for (const bool hardware : {true, false}) {  // devices first, then the built-in sources
    for (const SourceScheme& scheme : schemes) {
      if (!scheme.enumerate || scheme.hardware != hardware) continue;
      std::vector<hal::SensorInfo> found;
      const Status s = scheme.enumerate(found);
      if (hardware) tried.push_back(scheme.name);
      if (!s) {
        err << "scanforge: " << scheme.name << ": " << escape_text(s.message()) << "\n";
        continue;
      }
      if (found.empty()) continue;
      if (hardware) {
        if (hardware_found == 0) out << "depth sensors:\n";
        hardware_found += found.size();
      } else if (!printed_builtin_heading) {
        if (hardware_found == 0 && !tried.empty()) out << hal::no_device_found(tried).message() << "\n";
        out << "built-in sources (no hardware needed):\n";
        printed_builtin_heading = true;
      }
      for (const hal::SensorInfo& d : found) print_device(d, out);
    }
  }
  if (hardware_found == 0 && !printed_builtin_heading) out << hal::no_device_found(tried).message() << "\n";
  return 0;
}

void list_usb_cameras(std::span<const hal::usb::UsbDeviceInfo> cameras, std::ostream& out) {
  if (cameras.empty()) return;
  // On the bus whatever the drivers say: a camera listed here but under no backend above is
  // usually a permissions problem (docs/sensors.md, "Permissions": udev rules and groups).
  out << "depth cameras on the USB bus:\n";
  for (const auto& camera : cameras) out << "  " << escape_text(hal::usb::describe(camera)) << "\n";
}

void list_gpio_chips(std::span<const hal::GpioChipInfo> chips, std::ostream& out) {
  if (chips.empty()) {
    out << "no GPIO chips (buttons and LEDs need one, or the simulated backend)\n";
    return;
  }
  out << "GPIO chips (buttons, LEDs):\n";
  for (const auto& chip : chips)
    out << "  " << escape_text(chip.name) << "  " << escape_text(chip.label) << ", " << chip.lines << " lines\n";
}

int run_devices() {
  const int code = list_devices(source_schemes(), std::cout, std::cerr);
  std::vector<hal::usb::UsbDeviceInfo> cameras;
  if (const Status s = backends::enumerate_usb_cameras(cameras); !s)
    std::cerr << "scanforge: usb: " << escape_text(s.message()) << "\n";
  list_usb_cameras(cameras, std::cout);
  std::vector<hal::GpioChipInfo> chips;
  if (const Status s = backends::list_gpio_chips(chips); !s)
    std::cerr << "scanforge: gpiod: " << escape_text(s.message()) << "\n";
  else list_gpio_chips(chips, std::cout);
  return code;
}

}  // namespace sf::fw
