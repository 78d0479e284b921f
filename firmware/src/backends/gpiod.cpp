#include "firmware/backends.hpp"
#include "hal/gpiod/buttons_gpiod.hpp"
#include "hal/gpiod/gpio_chips.hpp"
#include "hal/gpiod/leds_gpiod.hpp"

namespace sf::fw::backends {

Status open_gpiod_buttons(const app::ButtonsSettings& settings, std::unique_ptr<hal::Buttons>& out) {
  auto buttons = std::make_unique<hal::gpiod::GpiodButtons>();
  hal::gpiod::ButtonsConfig c;
  c.chip = settings.chip;
  c.lines = settings.lines;
  c.active_low = settings.active_low;
  c.pull_up = settings.pull_up;
  c.timing = settings.timing;
  if (Status s = buttons->open(c); !s) return s;
  out = std::move(buttons);
  return Status::ok();
}

Status open_gpiod_leds(const app::LedsSettings& settings, std::unique_ptr<hal::Leds>& out) {
  auto leds = std::make_unique<hal::gpiod::GpiodLeds>();
  hal::gpiod::LedsConfig c;
  c.chip = settings.chip;
  c.lines = settings.lines;
  c.active_low = settings.active_low;
  if (Status s = leds->open(c); !s) return s;
  out = std::move(leds);
  return Status::ok();
}

Status list_gpio_chips(std::vector<hal::GpioChipInfo>& out) { return hal::gpiod::list_chips(out); }

}  // namespace sf::fw::backends
