#include "hal/sim/button_script.hpp"

#include <charconv>
#include <string>

#include "base/quote.hpp"

namespace sf::hal::sim {
namespace {

constexpr std::size_t kMaxQuoted = 40;

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string where(std::string_view name, std::size_t line_no) {
  return escape_text(name) + ":" + std::to_string(line_no) + ": ";
}

std::string quoted(std::string_view token) {
  std::string out = "'";
  out += escape_text(token, kMaxQuoted);
  out += '\'';
  return out;
}

// The next field of `rest`, skipping blanks before it.
std::string_view next_field(std::string_view& rest) {
  std::size_t i = 0;
  while (i < rest.size() && is_blank(rest[i])) ++i;
  std::size_t j = i;
  while (j < rest.size() && !is_blank(rest[j])) ++j;
  const std::string_view field = rest.substr(i, j - i);
  rest = rest.substr(j);
  return field;
}

}  // namespace

Status parse_script_line(std::string_view line, std::string_view name, std::size_t line_no, ScriptStep& out,
                         bool& has_step) {
  has_step = false;
  auto bad = [&](std::string what) { return Status{StatusCode::invalid_argument, where(name, line_no) + what}; };
  if (line.size() > kMaxScriptLine) return bad("line is longer than " + std::to_string(kMaxScriptLine) + " characters");
  const std::size_t hash = line.find('#');
  std::string_view rest = line.substr(0, hash);

  const std::string_view at = next_field(rest);
  if (at.empty()) return Status::ok();
  const std::string_view button = next_field(rest);
  const std::string_view level = next_field(rest);
  const std::string_view extra = next_field(rest);

  ScriptStep step;
  const char* end = at.data() + at.size();
  const auto [ptr, ec] = std::from_chars(at.data(), end, step.at_ms);
  if (ec != std::errc{} || ptr != end || step.at_ms < 0 || step.at_ms > kMaxScriptMs)
    return bad("bad time " + quoted(at) + " (expected milliseconds since start, 0.." + std::to_string(kMaxScriptMs) +
               ")");
  if (button.empty()) return bad("missing BUTTON after " + quoted(at) + " (expected AT_MS BUTTON down|up)");
  if (!parse_button(button, step.button))
    return bad("unknown button " + quoted(button) + " (expected start_stop, reset or export)");
  if (level == "down") {
    step.down = true;
  } else if (level == "up") {
    step.down = false;
  } else if (level.empty()) {
    return bad("missing down|up after " + quoted(button));
  } else {
    return bad("bad level " + quoted(level) + " (expected down or up)");
  }
  if (!extra.empty()) return bad("unexpected " + quoted(extra) + " after the level (expected AT_MS BUTTON down|up)");
  out = step;
  has_step = true;
  return Status::ok();
}

Status parse_button_script(std::string_view text, std::string_view name, std::vector<ScriptStep>& out) {
  std::vector<ScriptStep> steps;
  std::size_t line_no = 0;
  std::size_t last_line = 0;
  while (!text.empty()) {
    ++line_no;
    const std::size_t newline = text.find('\n');
    const std::string_view line = text.substr(0, newline);
    text = newline == std::string_view::npos ? std::string_view{} : text.substr(newline + 1);

    ScriptStep step;
    bool has_step = false;
    if (Status s = parse_script_line(line, name, line_no, step, has_step); !s) return s;
    if (!has_step) continue;
    if (!steps.empty() && step.at_ms < steps.back().at_ms)
      return {StatusCode::invalid_argument, where(name, line_no) + "time " + std::to_string(step.at_ms) +
                                                " is before line " + std::to_string(last_line) + "'s " +
                                                std::to_string(steps.back().at_ms) + " (times must not go back)"};
    steps.push_back(step);
    last_line = line_no;
  }
  out = std::move(steps);
  return Status::ok();
}

}  // namespace sf::hal::sim
