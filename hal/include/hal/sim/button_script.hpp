#pragma once
// The simulated button script of CONTRACTS.md: one step a line, `AT_MS BUTTON down|up`,
// AT_MS milliseconds since start, BUTTON start_stop | reset | export; '#' starts a comment,
// blank lines are skipped. Fields are separated by spaces or tabs. Outside input: fuzzed.
#include <cstdint>
#include <string_view>
#include <vector>

#include "base/status.hpp"
#include "hal/buttons.hpp"

namespace sf::hal::sim {

inline constexpr std::int64_t kMaxScriptMs = 1000LL * 60 * 60 * 24 * 365;  // a year
inline constexpr std::size_t kMaxScriptLine = 256;                         // longer lines are refused, not cut

struct ScriptStep {
  std::int64_t at_ms = 0;
  Button button = Button::start_stop;
  bool down = false;
  bool operator==(const ScriptStep&) const = default;
};

// One line (no newline). ok with has_step false for a blank or comment line. Errors are
// invalid_argument "NAME:LINE: ..." quoting the bad token.
Status parse_script_line(std::string_view line, std::string_view name, std::size_t line_no, ScriptStep& out,
                         bool& has_step);

// A whole script. Times must not go backwards. On error `out` is left as it was.
Status parse_button_script(std::string_view text, std::string_view name, std::vector<ScriptStep>& out);

}  // namespace sf::hal::sim
