#include "hal/sim/leds_sim.hpp"

#include <cerrno>
#include <cinttypes>
#include <cstring>

#include "base/quote.hpp"

namespace sf::hal::sim {

LedsSim::LedsSim(Clock& clock) : clock_(clock), start_ms_(clock.now_ms()) {
  for (Slot& slot : slots_) slot.since_ms = start_ms_;
}

LedsSim::~LedsSim() {
  if (own_log_ && log_ != nullptr) std::fclose(log_);
}

Status LedsSim::open_log(const std::string& path) {
  std::FILE* file = path == "-" ? stdout : std::fopen(path.c_str(), "a");
  if (file == nullptr)
    return {StatusCode::io_error, "leds: cannot open log " + quote_text(path) + ": " + std::strerror(errno)};
  if (own_log_ && log_ != nullptr) std::fclose(log_);
  log_ = file;
  own_log_ = file != stdout;
  log_path_ = path;
  return Status::ok();
}

Status LedsSim::blink(Led led, int period_ms) {
  if (Status s = validate_blink(led, period_ms); !s) return s;
  return set(led, {LedMode::blink, period_ms});
}

bool LedsSim::lit(Led led, std::int64_t now_ms) const {
  const Slot& slot = slots_[static_cast<std::size_t>(led)];
  return led_lit(slot.state, slot.since_ms, now_ms);
}

Status LedsSim::set(Led led, const LedState& state) {
  Slot& slot = slots_[static_cast<std::size_t>(led)];
  if (slot.state == state) return Status::ok();
  const std::int64_t now = clock_.now_ms();
  slot.state = state;
  slot.since_ms = now;
  changes_.push_back({now - start_ms_, led, state});
  if (log_ != nullptr) {
    int written =
        state.mode == LedMode::blink
            ? std::fprintf(log_, "%" PRId64 " %s blink %d\n", now - start_ms_, to_string(led), state.period_ms)
            : std::fprintf(log_, "%" PRId64 " %s %s\n", now - start_ms_, to_string(led), to_string(state.mode));
    if (written < 0 || std::fflush(log_) != 0)
      return {StatusCode::io_error, "leds: cannot write log " + quote_text(log_path_) + ": " + std::strerror(errno)};
  }
  return Status::ok();
}

}  // namespace sf::hal::sim
