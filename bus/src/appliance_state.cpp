#include "bus/appliance_state.hpp"

#include <array>
#include <cstring>

namespace sf::bus {
namespace {

constexpr std::array<const char*, kApplianceStateCount> kStateNames = {
    "boot", "idle", "scanning", "lost_tracking", "paused", "finalizing", "exporting", "error"};

}  // namespace

const char* to_string(ApplianceState state) {
  const auto index = static_cast<std::size_t>(state);
  return index < kStateNames.size() ? kStateNames[index] : "?";
}

bool parse_state(const char* name, ApplianceState& out) {
  if (!name) return false;
  for (std::size_t i = 0; i < kStateNames.size(); ++i) {
    if (std::strcmp(name, kStateNames[i]) == 0) {
      out = static_cast<ApplianceState>(i);
      return true;
    }
  }
  return false;
}

}  // namespace sf::bus
