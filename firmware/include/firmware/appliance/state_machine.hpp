#pragma once
// What moves the appliance between its states (bus/appliance_state.hpp), as one plain table
// that tests read and docs/appliance.md points at. Actions are named, not run, here: the Appliance (appliance.hpp)
// performs them. Allocation-free and clock-free.
#include <cstdint>
#include <span>

#include "bus/appliance_state.hpp"

namespace sf::fw::app {

// The states are those SCANFORGE_STATUS carries (bus/appliance_state.hpp).
using State = bus::ApplianceState;
inline constexpr int kStateCount = bus::kApplianceStateCount;
using bus::parse_state;
using bus::to_string;

enum class Event : std::int8_t {
  booted,              // start-up succeeded (also later: the sensor missing at boot opened)
  boot_failed,         // a device could not be opened: error
  start_stop_pressed,  // START/STOP short press (a remote START or STOP arrives as this too)
  start_stop_long,     // START/STOP held: discard the scan
  reset_pressed,       // RESET: clear the volume (in a scan), or clear an error
  export_pressed,      // EXPORT: retry a pending export, or finish the scan and export it
  tracking_lost,
  tracking_recovered,
  finalized,        // the mesh is ready
  finalized_empty,  // marching cubes found no surface: nothing to export
  exported,         // every configured format written
  export_failed,    // disk full or read-only: the mesh stays in memory, export_pending
  sensor_lost,      // the sensor stopped delivering (unplugged): a scan pauses
  sensor_back,      // it delivers again: the scan resumes, tracking against the kept model
  terminate,        // SIGTERM / SIGINT
};
inline constexpr int kEventCount = 15;
const char* to_string(Event event);

enum class Action : std::int8_t {
  none,
  begin_scan,     // reset the volume and start taking frames
  reset_volume,   // empty the model, keep scanning
  discard_scan,   // drop the model, no export
  finalize_scan,  // extract the mesh
  write_export,   // write the files (again, for a pending export)
  hold_export,    // keep the mesh in memory, mark export_pending
  clear_error,
  report_error,
  shut_down,
};
inline constexpr int kActionCount = 10;
const char* to_string(Action action);

struct Transition {
  State from;
  Event event;
  State to;
  Action action;
};

// Every allowed transition. An (event, state) pair not in the table is ignored (and traced).
// Two guards live in the Appliance, not here: EXPORT in idle or error only when a scan waits for
// export, and START only while fewer than the pending limit of scans wait.
std::span<const Transition> transitions();
// The row for (from, event), or nullptr.
const Transition* find_transition(State from, Event event);

}  // namespace sf::fw::app
