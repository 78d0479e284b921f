#pragma once
// LEDs on GPIO output lines through libgpiod 1.6. on() and off() set the line at once; a thread
// of this object's own toggles blinking lines, and sleeps while nothing blinks.
#include <array>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include <gpiod.h>

#include "hal/leds.hpp"

namespace sf::hal::gpiod {

struct LedsConfig {
  std::string chip = "gpiochip0";                // as ButtonsConfig::chip
  std::array<int, kLedCount> lines{-1, -1, -1};  // index Led; -1 = not wired
  bool active_low = false;                       // LED from the supply to the pin: lit when the line is driven low
};

class GpiodLeds final : public Leds {
 public:
  GpiodLeds() = default;
  ~GpiodLeds() override;
  GpiodLeds(const GpiodLeds&) = delete;
  GpiodLeds& operator=(const GpiodLeds&) = delete;

  // Requests the wired lines as outputs, all off. Errors as GpiodButtons::open().
  Status open(const LedsConfig& config);
  void close();

  // A LED that is not wired takes its state and shows nothing.
  Status on(Led led) override { return set(led, {LedMode::on, 0}); }
  Status off(Led led) override { return set(led, {LedMode::off, 0}); }
  Status blink(Led led, int period_ms) override;
  LedState state(Led led) const override;
  // The first line-write failure of the blink thread, if any (it keeps trying).
  Status health() const;

 private:
  using TimePoint = std::chrono::steady_clock::time_point;
  struct Slot {
    gpiod_line* line = nullptr;
    LedState state;
    TimePoint since{};
    bool lit = false;
  };
  Status set(Led led, const LedState& state);
  void apply_locked(Slot& slot, TimePoint now);
  void run();

  LedsConfig config_;
  gpiod_chip* chip_ = nullptr;
  std::array<Slot, kLedCount> slots_{};
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::thread thread_;
  bool quit_ = false;
  Status health_;
};

}  // namespace sf::hal::gpiod
