#pragma once
// The one-line errors every depth backend gives for the same failures, worded alike.
#include <span>
#include <string_view>

#include "base/status.hpp"
#include "hal/depth_sensor.hpp"

namespace sf::hal {

// ok when `asked` is one of `modes`; else invalid_argument
// "WHO has no mode 640x480@60 depth_mm (it has 640x480@30 depth_mm, 320x240@30 depth_mm)".
// who names the device, e.g. "openni2: PrimeSense Carmine 1.09"; kind is what is asked for
// ("mode", "colour mode").
Status mode_not_available(std::string_view who, const DepthMode& asked, std::span<const DepthMode> modes,
                          std::string_view kind = "mode");

// not_found "no depth sensors found (tried: openni2, freenect, v4l2)": nothing on any backend.
Status no_device_found(std::span<const std::string_view> tried);

}  // namespace sf::hal
