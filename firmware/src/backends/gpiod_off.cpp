#include "firmware/backends.hpp"

namespace sf::fw::backends {

Status open_gpiod_buttons(const app::ButtonsSettings&, std::unique_ptr<hal::Buttons>&) { return not_built("gpiod"); }
Status open_gpiod_leds(const app::LedsSettings&, std::unique_ptr<hal::Leds>&) { return not_built("gpiod"); }
Status list_gpio_chips(std::vector<hal::GpioChipInfo>& out) {
  out.clear();
  return not_built("gpiod");
}

}  // namespace sf::fw::backends
