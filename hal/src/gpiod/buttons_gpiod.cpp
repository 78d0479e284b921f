#include "hal/gpiod/buttons_gpiod.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

#include "gpiod_common.hpp"

namespace sf::hal::gpiod {

GpiodButtons::GpiodButtons(Clock& clock) : clock_(clock) {}

GpiodButtons::~GpiodButtons() { close(); }

void GpiodButtons::close() {
  for (gpiod_line*& line : lines_) {
    if (line != nullptr) ::gpiod_line_release(line);
    line = nullptr;
  }
  if (chip_ != nullptr) ::gpiod_chip_close(chip_);
  chip_ = nullptr;
  gpiod_line_bulk_init(&bulk_);
}

Status GpiodButtons::open(const ButtonsConfig& config) {
  close();
  if (Status s = validate(config.timing); !s) return s;
  if (std::all_of(config.lines.begin(), config.lines.end(), [](int line) { return line < 0; }))
    return {StatusCode::invalid_argument, "gpio: no button lines configured on chip " + quote_text(config.chip)};
  config_ = config;
  logic_ = ButtonLogic(config.timing);
  if (Status s = open_chip(config.chip, chip_); !s) return s;

  for (int i = 0; i < kButtonCount; ++i) {
    const int offset = config.lines[i];
    if (offset < 0) continue;
    const auto button = static_cast<Button>(i);
    const char* name = to_string(button);
    gpiod_line* line = nullptr;
    if (Status s = get_line(chip_, config.chip, offset, name, line); !s) {
      close();
      return s;
    }
    // Edges are requested as the pin sees them and active_low applied here: the v1 uAPI's
    // ACTIVE_LOW flag did not invert edge events on every kernel.
    int flags = config.pull_up ? GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP : 0;
    int rc = ::gpiod_line_request_both_edges_events_flags(line, kConsumer, flags);
    if (rc != 0 && flags != 0 && (errno == EINVAL || errno == EOPNOTSUPP)) {
      flags = 0;  // a kernel without bias support: rely on an external pull-up
      rc = ::gpiod_line_request_both_edges_events_flags(line, kConsumer, flags);
    }
    if (rc != 0) {
      Status s = request_failed(config.chip, offset, name);
      close();
      return s;
    }
    lines_[i] = line;
    gpiod_line_bulk_add(&bulk_, line);
    const int value = ::gpiod_line_get_value(line);
    if (value < 0) {
      Status s{StatusCode::io_error, "gpio: cannot read " + std::string(name) + " line " + std::to_string(offset) +
                                         " of chip " + quote_text(config.chip) + ": " + std::strerror(errno)};
      close();
      return s;
    }
    logic_.seed(button, (value != 0) != config.active_low, clock_.now_ms());
  }
  return Status::ok();
}

Status GpiodButtons::read_events(gpiod_line* line, Button button) {
  gpiod_line_event events[16];
  const int n = ::gpiod_line_event_read_multiple(line, events, 16);
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return Status::ok();
    return {StatusCode::io_error,
            std::string("gpio: cannot read ") + to_string(button) + " events: " + std::strerror(errno)};
  }
  const std::int64_t now = clock_.now_ms();
  const bool steady = dynamic_cast<SteadyClock*>(&clock_) != nullptr;
  for (int i = 0; i < n; ++i) {
    std::int64_t t = now;
    if (steady) {  // CLOCK_MONOTONIC since Linux 5.7; an older kernel's realtime stamp is ignored
      const std::int64_t stamp = events[i].ts.tv_sec * 1000LL + events[i].ts.tv_nsec / 1000000;
      if (stamp <= now && stamp > now - 10000) t = stamp;
    }
    const bool high = events[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE;
    logic_.raw(button, high != config_.active_low, t);
  }
  return Status::ok();
}

Status GpiodButtons::poll(ButtonEvent& out, int timeout_ms) {
  if (chip_ == nullptr) return {StatusCode::not_started, "not opened"};
  const std::int64_t deadline = timeout_ms < 0 ? ButtonLogic::kNever : clock_.now_ms() + timeout_ms;
  for (;;) {
    const std::int64_t now = clock_.now_ms();
    logic_.advance(now);
    if (logic_.pop(out)) return Status::ok();
    if (now >= deadline) return {StatusCode::timeout, "no event"};
    const std::int64_t next = std::min(deadline, logic_.next_deadline_ms());
    timespec wait{};
    const timespec* wait_ptr = nullptr;
    if (next != ButtonLogic::kNever) {
      const std::int64_t ms = std::max<std::int64_t>(next - now, 0);
      wait.tv_sec = static_cast<time_t>(ms / 1000);
      wait.tv_nsec = static_cast<long>(ms % 1000) * 1000000L;
      wait_ptr = &wait;
    }
    gpiod_line_bulk ready;
    gpiod_line_bulk_init(&ready);
    const int rc = ::gpiod_line_event_wait_bulk(&bulk_, wait_ptr, &ready);
    if (rc < 0) {
      if (errno == EINTR) continue;
      return {StatusCode::io_error, std::string("gpio: waiting for button events failed: ") + std::strerror(errno)};
    }
    for (unsigned k = 0; rc > 0 && k < ready.num_lines; ++k) {
      for (int i = 0; i < kButtonCount; ++i) {
        if (lines_[i] != ready.lines[k]) continue;
        if (Status s = read_events(lines_[i], static_cast<Button>(i)); !s) return s;
      }
    }
  }
}

}  // namespace sf::hal::gpiod
