#pragma once
// `scanforge devices`: what every enabled backend finds, with URI, model and modes.
#include <ostream>
#include <span>

#include "firmware/sources.hpp"
#include "hal/gpio_chip.hpp"
#include "hal/usb_cameras.hpp"

namespace sf::fw {

// Asks each scheme that lists devices, hardware first, and prints one line per device (URI,
// model, modes), then, when no hardware scheme found anything, "no depth sensors found (tried:
// ...)". A scheme that fails to enumerate is one line on err, and the others are still asked.
// Returns the exit code: 0, also with no hardware (the listing itself worked).
int list_devices(std::span<const SourceScheme> schemes, std::ostream& out, std::ostream& err);

// The known depth cameras libusb sees on the bus (VID:PID, port), whichever backend may or may
// not open them: nothing when there are none.
void list_usb_cameras(std::span<const hal::usb::UsbDeviceInfo> cameras, std::ostream& out);

// The board's GPIO chips, or a line saying there are none.
void list_gpio_chips(std::span<const hal::GpioChipInfo> chips, std::ostream& out);

// list_devices() over source_schemes(), then list_usb_cameras() of the real bus and
// list_gpio_chips() of the real board, on stdout and stderr.
int run_devices();

}  // namespace sf::fw
