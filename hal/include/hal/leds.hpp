#pragma once
// The appliance's status LEDs: each on, off or blinking. Backends: gpiod/ (libgpiod output
// lines, blinking from a thread of its own) and sim/ (records and prints each change).
#include <cstdint>
#include <string_view>

#include "base/status.hpp"

namespace sf::hal {

enum class Led : std::uint8_t { ready, scanning, error };
inline constexpr int kLedCount = 3;
const char* to_string(Led led);  // "ready", "scanning", "error"
bool parse_led(std::string_view name, Led& out);

enum class LedMode : std::uint8_t { off, on, blink };
const char* to_string(LedMode mode);

struct LedState {
  LedMode mode = LedMode::off;
  int period_ms = 0;  // blink only: one on and one off phase
  bool operator==(const LedState&) const = default;
};

inline constexpr int kMinBlinkPeriodMs = 20;
inline constexpr int kMaxBlinkPeriodMs = 10000;

// Whether a LED in `state` since since_ms is lit at now_ms: a blink starts with its on half.
bool led_lit(const LedState& state, std::int64_t since_ms, std::int64_t now_ms);

class Leds {
 public:
  virtual ~Leds() = default;
  virtual Status on(Led led) = 0;
  virtual Status off(Led led) = 0;
  // period_ms in [kMinBlinkPeriodMs, kMaxBlinkPeriodMs], else invalid_argument naming it. Asking
  // again for the blink it already has keeps its phase.
  virtual Status blink(Led led, int period_ms) = 0;
  virtual LedState state(Led led) const = 0;
};

// The check both backends make before blink().
Status validate_blink(Led led, int period_ms);

}  // namespace sf::hal
