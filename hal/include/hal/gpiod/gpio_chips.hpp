#pragma once
// The GPIO chips of this board, for `scanforge devices`: where buttons and LEDs can be wired
// (the chip names and line counts that config needs).
#include <string>
#include <vector>

#include "base/status.hpp"
#include "hal/gpio_chip.hpp"

namespace sf::hal::gpiod {

using hal::GpioChipInfo;

// Every chip libgpiod can open (/dev/gpiochip*). ok and empty when there are none; io_error,
// naming the chip, when one exists but cannot be opened (permissions).
Status list_chips(std::vector<GpioChipInfo>& out);

}  // namespace sf::hal::gpiod
