#pragma once
// The appliance's states as SCANFORGE_STATUS carries them (status_t.state): the board's state
// machine (firmware/appliance/state_machine.hpp) moves between them, the laptop tools name them.
#include <cstdint>

namespace sf::bus {

// The numbers are status_t.state on the wire: append, never renumber.
enum class ApplianceState : std::int8_t {
  boot,           // opening the sensor, buttons, LEDs and LCM
  idle,           // READY lit; waiting for START
  scanning,       // tracking and integrating
  lost_tracking,  // inside a scan: integration paused, re-raycast from the last good pose
  paused,         // inside a scan: the sensor is gone; the model is kept until it is back
  finalizing,     // marching cubes on the model
  exporting,      // writing PLY/STL, then sending the mesh over LCM
  error,          // ERROR lit, with a reason; a press of RESET clears it
};
inline constexpr int kApplianceStateCount = 8;
static_assert(static_cast<int>(ApplianceState::error) + 1 == kApplianceStateCount, "a state was added: count it");

const char* to_string(ApplianceState state);  // "boot", "idle", "scanning", "lost_tracking", ...
bool parse_state(const char* name, ApplianceState& out);

}  // namespace sf::bus
