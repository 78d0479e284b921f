#pragma once
// Opening a chip and one of its lines, with errors that name both, for the gpiod backends.
#include <cerrno>
#include <cstring>
#include <string>

#include <gpiod.h>

#include "base/quote.hpp"
#include "base/status.hpp"

namespace sf::hal::gpiod {

inline constexpr const char* kConsumer = "scanforge";

inline Status open_chip(const std::string& name, gpiod_chip*& out) {
  out = ::gpiod_chip_open_lookup(name.c_str());
  if (out != nullptr) return Status::ok();
  const int err = errno;
  return {err == ENOENT || err == ENODEV ? StatusCode::not_found : StatusCode::io_error,
          "gpio: cannot open chip " + quote_text(name) + ": " + std::strerror(err) +
              (err == EACCES ? " (is the user in the gpio group? see firmware/udev/99-scanforge.rules)" : "")};
}

inline Status get_line(gpiod_chip* chip, const std::string& chip_name, int offset, const char* what, gpiod_line*& out) {
  const unsigned count = ::gpiod_chip_num_lines(chip);
  if (offset < 0 || static_cast<unsigned>(offset) >= count)
    return {StatusCode::not_found, "gpio: " + std::string(what) + " line " + std::to_string(offset) +
                                       " is not on chip " + quote_text(chip_name) + " (it has lines 0.." +
                                       std::to_string(count - 1) + ")"};
  out = ::gpiod_chip_get_line(chip, static_cast<unsigned>(offset));
  if (out == nullptr)
    return {StatusCode::io_error, "gpio: cannot get " + std::string(what) + " line " + std::to_string(offset) +
                                      " of chip " + quote_text(chip_name) + ": " + std::strerror(errno)};
  return Status::ok();
}

inline Status request_failed(const std::string& chip_name, int offset, const char* what) {
  const int err = errno;
  return {StatusCode::io_error, "gpio: cannot request " + std::string(what) + " line " + std::to_string(offset) +
                                    " of chip " + quote_text(chip_name) + ": " + std::strerror(err) +
                                    (err == EBUSY ? " (another program holds it)" : "")};
}

}  // namespace sf::hal::gpiod
