// What the appliance shows: status_t, the LEDs, systemd's STATUS line and the state-change line.
#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "firmware/appliance/appliance.hpp"

namespace sf::fw::app {
namespace {

constexpr int kFastBlinkMs = 250;   // tracking lost; busy (booting, finalizing, exporting)
constexpr int kSlowBlinkMs = 1000;  // the sensor is away; a scan waits for export

}  // namespace

void Appliance::say(const char* format, ...) {
  va_list args;
  va_start(args, format);
  io_.lines().say_v(OutputLines::From::pipeline, format, args);
  va_end(args);
}

void Appliance::set_error(std::string_view text, ErrorScope scope) {
  error_ends_with_scan_ = scope == ErrorScope::until_scan_ends;
  last_error_size_ = std::min(text.size(), last_error_.size());
  std::memcpy(last_error_.data(), text.data(), last_error_size_);
}

void Appliance::entered(State from, Event event) {
  ++transitions_;
  const State now = state_.load();
  say("scanforge: state %s -> %s (%s)", to_string(from), to_string(now), to_string(event));
  apply_leds();
  char line[256];
  if (last_error_size_ > 0)
    std::snprintf(line, sizeof line, "%s: %.*s", to_string(now), static_cast<int>(last_error_size_),
                  last_error_.data());
  else std::snprintf(line, sizeof line, "%s", to_string(now));
  notifier_.status(line);
  // Up, also when it waits for a sensor in ERROR: systemd must not restart what reports why.
  if (from == State::boot && (now == State::idle || sensor_missing_)) notifier_.ready();
  publish_status();
}

void Appliance::apply_leds() {
  hal::Leds& leds = devices_.leds;
  const State s = state_.load();
  // LED failures change nothing about the scan; a gpiod backend reports its own health.
  const auto set = [&](hal::Led led, hal::LedMode mode, int period_ms) {
    if (mode == hal::LedMode::on) (void)leds.on(led);
    else if (mode == hal::LedMode::off) (void)leds.off(led);
    else (void)leds.blink(led, period_ms);
  };
  using M = hal::LedMode;
  const bool busy = s == State::boot || s == State::finalizing || s == State::exporting;
  set(hal::Led::ready, s == State::idle ? M::on : (busy ? M::blink : M::off), kFastBlinkMs);
  if (s == State::scanning) set(hal::Led::scanning, M::on, 0);
  else if (s == State::lost_tracking) set(hal::Led::scanning, M::blink, kFastBlinkMs);
  else if (s == State::paused) set(hal::Led::scanning, M::blink, kSlowBlinkMs);
  else set(hal::Led::scanning, M::off, 0);
  if (s == State::error) set(hal::Led::error, M::on, 0);
  else if (held_after_failure_) set(hal::Led::error, M::blink, kSlowBlinkMs);
  else set(hal::Led::error, M::off, 0);
}

void Appliance::publish_status() {
  const std::int64_t now = devices_.clock.now_ms();
  // A state change's extra status does not move the grid.
  if (now >= next_status_ms_) advance_on_grid(next_status_ms_, status_period_ms_, now);
  // Frames over the last second, or over the scan so far when it is younger.
  const std::size_t kept = std::min(frame_times_count_, frame_times_ms_.size());
  int recent = 0;
  for (std::size_t i = 0; i < kept; ++i) recent += frame_times_ms_[i] > now - 1000;
  const std::int64_t window_ms = std::clamp<std::int64_t>(now - scan_started_ms_, 1, 1000);
  const float fps = static_cast<float>(recent * 1000.0 / static_cast<double>(window_ms));
  const State s = state_.load();
  scanforge::status_t& m = status_;
  m.utime = bus::wall_utime();
  m.seq = ++status_seq_;
  m.state = static_cast<std::int8_t>(s);
  m.tracking = s == State::scanning ? 0 : (s == State::lost_tracking || s == State::paused ? 1 : 2);
  m.fps = scanning_state() ? fps : 0.0f;
  const pipe::StageTimes& t = last_result_.times;
  m.frame_ms = static_cast<float>(t.total_ms);
  m.preprocess_ms = static_cast<float>(t.preprocess_ms);
  m.track_ms = static_cast<float>(t.track_ms);
  m.integrate_ms = static_cast<float>(t.integrate_ms);
  m.raycast_ms = static_cast<float>(t.raycast_ms);
  m.tracking_rms_m = last_result_.track.residual_rms_m;
  m.inlier_ratio = last_result_.track.valid_pixels > 0 ? static_cast<float>(last_result_.track.inliers) /
                                                             static_cast<float>(last_result_.track.valid_pixels)
                                                       : 0.0f;
  m.frames = scan_frames_;
  m.frames_tracked = scan_tracked_;
  m.frames_lost = scan_lost_;
  m.frames_dropped = static_cast<std::int64_t>(ring_.dropped());
  m.volume_use = pipeline_.surface_brick_fraction();
  m.deadline_level = static_cast<std::int8_t>(pipeline_.deadline().level());
  m.degraded_frames = degraded_frames_;
  m.scans_exported = scans_exported_;
  m.export_pending = held_after_failure_ ? 1 : 0;
  m.last_error_length = static_cast<std::int16_t>(last_error_size_);
  std::memset(m.last_error, 0, sizeof m.last_error);
  std::memcpy(m.last_error, last_error_.data(), last_error_size_);
  (void)io_.statuses().push(m);  // full: the I/O thread is behind; the next one says the same
}

}  // namespace sf::fw::app
