#include "hal/sensor_errors.hpp"

#include <algorithm>
#include <string>

namespace sf::hal {

Status mode_not_available(std::string_view who, const DepthMode& asked, std::span<const DepthMode> modes,
                          std::string_view kind) {
  if (std::find(modes.begin(), modes.end(), asked) != modes.end()) return Status::ok();
  std::string have;
  for (const DepthMode& m : modes) {  // appended: GCC 12 warns falsely (-Wrestrict) on ", " + string
    if (!have.empty()) have += ", ";
    have += to_string(m);
  }
  if (have.empty()) have = "none";
  return {StatusCode::invalid_argument,
          std::string(who) + " has no " + std::string(kind) + " " + to_string(asked) + " (it has " + have + ")"};
}

Status no_device_found(std::span<const std::string_view> tried) {
  std::string names;
  for (const std::string_view name : tried) {
    if (!names.empty()) names += ", ";
    names += name;
  }
  return {StatusCode::not_found,
          "no depth sensors found (tried: " + (names.empty() ? std::string("none") : names) + ")"};
}

}  // namespace sf::hal
