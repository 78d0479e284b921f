#pragma once
// The appliance's push buttons: debounced edge events with timestamps, and long-press detection.
// Backends: gpiod/ (libgpiod, a real board) and sim/ (a script, a FIFO or stdin). Both feed raw
// edges to the one ButtonLogic (button_logic.hpp), so they debounce alike.
#include <cstdint>
#include <string_view>

#include "base/status.hpp"

namespace sf::hal {

enum class Button : std::uint8_t { start_stop, reset, export_mesh };
inline constexpr int kButtonCount = 3;
// "start_stop", "reset", "export": the names of CONTRACTS.md's button script and the config.
const char* to_string(Button button);
// The inverse of to_string(); false for any other text.
bool parse_button(std::string_view name, Button& out);

enum class ButtonEdge : std::uint8_t {
  press,       // the button went down and stayed down for the debounce time
  release,     // it came up again (after a long press too)
  long_press,  // it has been held for ButtonTiming::long_press_ms; fires once per press, while held
};
const char* to_string(ButtonEdge edge);

struct ButtonEvent {
  Button button = Button::start_stop;
  ButtonEdge edge = ButtonEdge::press;
  // On the backend's Clock: when the level changed for good (the last bounce), or for
  // long_press the press time plus long_press_ms.
  std::int64_t time_ms = 0;
  std::int64_t held_ms = 0;  // release and long_press: since the press; press: 0
};

struct ButtonTiming {
  int debounce_ms = 20;      // a level must hold this long to count: shorter bounces are ignored
  int long_press_ms = 1500;  // held this long: one long_press event
};
// invalid_argument naming the field: debounce_ms in 1..1000, long_press_ms above debounce_ms.
Status validate(const ButtonTiming& timing);

class Buttons {
 public:
  virtual ~Buttons() = default;
  // Waits at most timeout_ms (0: just look; negative: no limit) for the next debounced event.
  // ok with out filled; timeout when none came; end_of_stream when the source can send no more
  // (a script that has run out); other codes when the device or input failed. Never allocates.
  virtual Status poll(ButtonEvent& out, int timeout_ms) = 0;
  // The debounced level right now.
  virtual bool is_down(Button button) const = 0;
};

}  // namespace sf::hal
