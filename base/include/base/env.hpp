#pragma once
// Switches and numbers from the environment, read the same way everywhere.
#include <cstdint>

namespace sf {

// True when the variable is set to anything but "" or "0": SCANFORGE_TRACE=1 turns tracing on,
// SCANFORGE_TRACE=0 leaves it off.
bool env_flag(const char* name);

// The variable as a non-negative decimal integer; fallback when unset, empty or not one.
std::int64_t env_integer(const char* name, std::int64_t fallback);

}  // namespace sf
