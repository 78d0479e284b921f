#include "scanmon/status_text.hpp"

#include <algorithm>
#include <cstdio>

#include "bus/appliance_state.hpp"

namespace sf::scanmon {

std::string state_name(std::int8_t state) {
  if (state < 0 || state >= bus::kApplianceStateCount) return "state " + std::to_string(state);
  return bus::to_string(static_cast<bus::ApplianceState>(state));
}

const char* tracking_name(std::int8_t tracking) {
  switch (tracking) {
    case 0: return "ok";
    case 1: return "lost";
    default: return "-";
  }
}

std::string last_error_text(const scanforge::status_t& status) {
  const int length = std::clamp<int>(status.last_error_length, 0, static_cast<int>(sizeof(status.last_error)));
  return {reinterpret_cast<const char*>(status.last_error), static_cast<std::size_t>(length)};
}

std::string format_status_line(const scanforge::status_t& status) {
  char text[256];
  std::snprintf(text, sizeof(text),
                "%-13s fps %5.1f  tracking %-4s  frames %lld (lost %lld, dropped %lld)  volume %5.1f%%  deadline %d",
                state_name(status.state).c_str(), static_cast<double>(status.fps), tracking_name(status.tracking),
                static_cast<long long>(status.frames), static_cast<long long>(status.frames_lost),
                static_cast<long long>(status.frames_dropped), 100.0 * static_cast<double>(status.volume_use),
                static_cast<int>(status.deadline_level));
  std::string line = text;
  if (status.export_pending != 0) line += "  export pending";
  const std::string error = last_error_text(status);
  if (!error.empty()) line += "  error: " + error;
  return line;
}

}  // namespace sf::scanmon
