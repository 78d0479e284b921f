#include "firmware/appliance/state_machine.hpp"

#include <array>

namespace sf::fw::app {
namespace {

using S = State;
using E = Event;
using A = Action;

// docs/appliance.md points here for the transitions; test_state_machine.cpp checks the table.
constexpr Transition kTable[] = {
    {S::boot, E::booted, S::idle, A::none},
    {S::boot, E::boot_failed, S::error, A::report_error},
    {S::boot, E::terminate, S::boot, A::shut_down},

    {S::idle, E::start_stop_pressed, S::scanning, A::begin_scan},
    {S::idle, E::export_pressed, S::exporting, A::write_export},  // guard: a scan waits for export
    {S::idle, E::terminate, S::idle, A::shut_down},

    {S::scanning, E::start_stop_pressed, S::finalizing, A::finalize_scan},
    {S::scanning, E::export_pressed, S::finalizing, A::finalize_scan},
    {S::scanning, E::start_stop_long, S::idle, A::discard_scan},
    {S::scanning, E::reset_pressed, S::scanning, A::reset_volume},
    {S::scanning, E::tracking_lost, S::lost_tracking, A::none},
    {S::scanning, E::sensor_lost, S::paused, A::none},
    {S::scanning, E::terminate, S::finalizing, A::finalize_scan},

    {S::lost_tracking, E::tracking_recovered, S::scanning, A::none},
    {S::lost_tracking, E::start_stop_pressed, S::finalizing, A::finalize_scan},
    {S::lost_tracking, E::export_pressed, S::finalizing, A::finalize_scan},
    {S::lost_tracking, E::start_stop_long, S::idle, A::discard_scan},
    {S::lost_tracking, E::reset_pressed, S::scanning, A::reset_volume},
    {S::lost_tracking, E::sensor_lost, S::paused, A::none},
    {S::lost_tracking, E::terminate, S::finalizing, A::finalize_scan},

    {S::paused, E::sensor_back, S::scanning, A::none},
    {S::paused, E::start_stop_pressed, S::finalizing, A::finalize_scan},
    {S::paused, E::export_pressed, S::finalizing, A::finalize_scan},
    {S::paused, E::start_stop_long, S::idle, A::discard_scan},
    {S::paused, E::reset_pressed, S::paused, A::reset_volume},
    {S::paused, E::terminate, S::finalizing, A::finalize_scan},

    // No terminate rows while finalizing or exporting: the scan is finished and written first,
    // and the Appliance shuts down once it is back in idle (or in error).
    {S::finalizing, E::finalized, S::exporting, A::write_export},
    {S::finalizing, E::finalized_empty, S::idle, A::report_error},

    {S::exporting, E::exported, S::idle, A::none},
    {S::exporting, E::export_failed, S::error, A::hold_export},

    {S::error, E::reset_pressed, S::idle, A::clear_error},
    {S::error, E::booted, S::idle, A::clear_error},                // the sensor missing at boot opened at a retry
    {S::error, E::export_pressed, S::exporting, A::write_export},  // guard: a scan waits for export
    {S::error, E::terminate, S::error, A::shut_down},
};

constexpr std::array<const char*, kEventCount> kEventNames = {
    "booted",         "boot_failed",   "start_stop_pressed", "start_stop_long", "reset_pressed",
    "export_pressed", "tracking_lost", "tracking_recovered", "finalized",       "finalized_empty",
    "exported",       "export_failed", "sensor_lost",        "sensor_back",     "terminate"};
constexpr std::array<const char*, kActionCount> kActionNames = {
    "none",         "begin_scan",  "reset_volume", "discard_scan", "finalize_scan",
    "write_export", "hold_export", "clear_error",  "report_error", "shut_down"};

template <std::size_t N>
const char* name_of(const std::array<const char*, N>& names, int index) {
  return index >= 0 && static_cast<std::size_t>(index) < N ? names[static_cast<std::size_t>(index)] : "?";
}

}  // namespace

const char* to_string(Event event) { return name_of(kEventNames, static_cast<int>(event)); }
const char* to_string(Action action) { return name_of(kActionNames, static_cast<int>(action)); }

std::span<const Transition> transitions() { return kTable; }

const Transition* find_transition(State from, Event event) {
  for (const Transition& row : kTable)
    if (row.from == from && row.event == event) return &row;
  return nullptr;
}

}  // namespace sf::fw::app
