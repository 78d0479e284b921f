// Fuzzes sf::hal::sim::parse_button_script (the simulated button script of CONTRACTS.md).
// Invariants: a failure is invalid_argument, one line starting "script.txt:LINE: ", and leaves
// the output as it was; a success has times in 0..kMaxScriptMs that never go back, and the
// steps written back as a script parse to the same steps.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_common.hpp"
#include "hal/sim/button_script.hpp"

namespace {

using namespace sf;
using namespace sf::hal;

std::string to_script(const std::vector<sim::ScriptStep>& steps) {
  std::string text;
  for (const sim::ScriptStep& s : steps)
    text += std::to_string(s.at_ms) + " " + to_string(s.button) + (s.down ? " down\n" : " up\n");
  return text;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::vector<sim::ScriptStep> sentinel{{7, Button::reset, true}};
  std::vector<sim::ScriptStep> steps = sentinel;
  const Status s = sim::parse_button_script(text, "script.txt", steps);
  if (!s) {
    sf::fuzz::check(s.code() == StatusCode::invalid_argument, "script error is not invalid_argument", s.message());
    sf::fuzz::check_one_line(s.message(), "script error is not one line");
    sf::fuzz::check(s.message().starts_with("script.txt:"), "script error does not name the file", s.message());
    const std::string_view rest = std::string_view(s.message()).substr(11);
    sf::fuzz::check(!rest.empty() && rest[0] >= '1' && rest[0] <= '9', "script error does not name a line",
                    s.message());
    sf::fuzz::check(steps == sentinel, "failed parse changed its output");
    return 0;
  }
  for (std::size_t i = 0; i < steps.size(); ++i) {
    sf::fuzz::check(steps[i].at_ms >= 0 && steps[i].at_ms <= sim::kMaxScriptMs, "time out of range");
    sf::fuzz::check(i == 0 || steps[i - 1].at_ms <= steps[i].at_ms, "times go back");
  }
  const std::string again = to_script(steps);
  std::vector<sim::ScriptStep> reread;
  const Status r = sim::parse_button_script(again, "again.txt", reread);
  sf::fuzz::check(r.is_ok(), "steps written back do not parse", r.message());
  sf::fuzz::check(reread == steps, "steps written back parse differently", again);
  return 0;
}
