#include "hal/gpiod/gpio_chips.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include <gpiod.h>

#include "base/quote.hpp"

namespace sf::hal::gpiod {

Status list_chips(std::vector<GpioChipInfo>& out) {
  out.clear();
  // Walked by hand rather than with gpiod_chip_iter, so that a chip we may not open is named
  // in the error instead of ending the walk.
  std::error_code ec;
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("gpiochip", 0) == 0) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  for (const std::string& name : names) {
    gpiod_chip* chip = ::gpiod_chip_open_by_name(name.c_str());
    if (chip == nullptr)
      return {StatusCode::io_error, "gpio: cannot open /dev/" + quote_text(name) + ": " + std::strerror(errno) +
                                        (errno == EACCES ? " (is the user in the gpio group?)" : "")};
    out.push_back({name, ::gpiod_chip_label(chip), ::gpiod_chip_num_lines(chip)});
    ::gpiod_chip_close(chip);
  }
  return Status::ok();
}

}  // namespace sf::hal::gpiod
