#pragma once
// What `scanforge devices` shows of a GPIO chip; the gpiod backend (hal/gpiod/gpio_chips.hpp)
// lists them.
#include <string>

namespace sf::hal {

struct GpioChipInfo {
  std::string name;   // "gpiochip0": what config names
  std::string label;  // the driver's, e.g. "pinctrl-bcm2711"
  unsigned lines = 0;
};

}  // namespace sf::hal
