#include "hal/reconnecting_sensor.hpp"

#include <algorithm>
#include <limits>

#include "base/quote.hpp"

namespace sf::hal {
namespace {

// A device that sends nothing but bad frames for 3 s at 30 fps is broken, not unlucky.
constexpr int kMaxCorruptInARow = 90;

}  // namespace

Status validate(const ReconnectPolicy& policy) {
  auto bad = [](const char* field, int value, const char* range) {
    return Status{StatusCode::invalid_argument,
                  std::string("reconnect: ") + field + " = " + std::to_string(value) + " is out of range " + range};
  };
  if (policy.initial_backoff_ms < 1 || policy.initial_backoff_ms > 60000)
    return bad("initial_backoff_ms", policy.initial_backoff_ms, "[1, 60000]");
  if (policy.max_backoff_ms < policy.initial_backoff_ms || policy.max_backoff_ms > 600000)
    return bad("max_backoff_ms", policy.max_backoff_ms, "[initial_backoff_ms, 600000]");
  if (policy.give_up_after_ms < 0) return bad("give_up_after_ms", policy.give_up_after_ms, "[0, ...) (0: never)");
  return Status::ok();
}

ReconnectingSensor::ReconnectingSensor(std::unique_ptr<DepthSensor> inner, std::string uri, ReconnectPolicy policy,
                                       Clock& clock)
    : inner_(std::move(inner)), uri_(std::move(uri)), policy_(policy), clock_(clock) {
  // A policy out of range is the caller's bug; clamp rather than throw.
  policy_.initial_backoff_ms = std::clamp(policy_.initial_backoff_ms, 1, 60000);
  policy_.max_backoff_ms = std::clamp(policy_.max_backoff_ms, policy_.initial_backoff_ms, 600000);
  policy_.give_up_after_ms = std::max(policy_.give_up_after_ms, 0);
}

Status ReconnectingSensor::open(std::string_view uri) {
  Status s = inner_->open(uri);
  if (s) {
    uri_ = std::string(uri);
    connected_ = true;
  }
  return s;
}

Status ReconnectingSensor::select_mode(const DepthMode& mode) {
  Status s = inner_->select_mode(mode);
  if (s) {
    mode_ = mode;
    mode_selected_ = true;
  }
  return s;
}

Status ReconnectingSensor::select_color_mode(const DepthMode& mode) {
  Status s = inner_->select_color_mode(mode);
  if (s) {
    color_mode_ = mode;
    color_selected_ = true;
  }
  return s;
}

Status ReconnectingSensor::set_depth_to_color_registration(bool on) {
  Status s = inner_->set_depth_to_color_registration(on);
  if (s) registration_ = on;
  return s;
}

Status ReconnectingSensor::start() {
  Status s = inner_->start();
  if (s) started_ = true;
  return s;
}

Status ReconnectingSensor::stop() {
  started_ = false;
  if (!connected_) return Status::ok();  // nothing to stop: the device is gone
  return inner_->stop();
}

Status ReconnectingSensor::intrinsics(pipe::Intrinsics& out) const { return inner_->intrinsics(out); }

SensorCounters ReconnectingSensor::counters() const {
  SensorCounters c = inner_->counters();
  c.reconnects += reconnects_;
  c.corrupt_dropped += corrupt_dropped_;
  return c;
}

Status ReconnectingSensor::read(DepthFrame& slot) {
  return read_until(slot, std::numeric_limits<std::int64_t>::max(), false);
}

Status ReconnectingSensor::read_for(DepthFrame& slot, int timeout_ms) {
  return read_until(slot, clock_.now_ms() + std::max(timeout_ms, 0), true);
}

void ReconnectingSensor::lost(const Status& why, std::int64_t now_ms) {
  (void)inner_->stop();  // the device is gone; its stop() may fail, and that changes nothing
  connected_ = false;
  lost_at_ms_ = now_ms;
  backoff_ms_ = policy_.initial_backoff_ms;
  next_attempt_ms_ = now_ms + backoff_ms_;
  attempts_ = 0;
  waiting_ = {StatusCode::disconnected, "source " + quote_text(uri_) + " disconnected (" + why.message() +
                                            "); reconnecting, first attempt in " + std::to_string(backoff_ms_) + " ms"};
  tell(waiting_);
}

Status ReconnectingSensor::reopen() {
  if (Status s = inner_->open(uri_); !s) return s;
  if (mode_selected_) {
    if (Status s = inner_->select_mode(mode_); !s) return s;
  }
  if (color_selected_) {
    if (Status s = inner_->select_color_mode(color_mode_); !s) return s;
  }
  if (registration_) {
    if (Status s = inner_->set_depth_to_color_registration(true); !s) return s;
  }
  if (started_) return inner_->start();
  return Status::ok();
}

void ReconnectingSensor::try_reconnect(std::int64_t now_ms) {
  ++attempts_;
  const Status s = reopen();
  if (s) {
    connected_ = true;
    ++reconnects_;
    renumber_ = true;
    waiting_ = Status::ok();
    tell({StatusCode::ok, "source " + quote_text(uri_) + " reconnected after " + std::to_string(now_ms - lost_at_ms_) +
                              " ms (reconnect " + std::to_string(reconnects_) + ", " + std::to_string(attempts_) +
                              (attempts_ == 1 ? " attempt)" : " attempts)")});
    return;
  }
  backoff_ms_ = std::min(backoff_ms_ * 2, policy_.max_backoff_ms);
  next_attempt_ms_ = now_ms + backoff_ms_;
  waiting_ = {StatusCode::disconnected, "source " + quote_text(uri_) + " disconnected " +
                                            std::to_string(now_ms - lost_at_ms_) + " ms ago; attempt " +
                                            std::to_string(attempts_) + " failed (" + s.message() + "); next in " +
                                            std::to_string(backoff_ms_) + " ms"};
  tell(waiting_);
}

Status ReconnectingSensor::read_until(DepthFrame& slot, std::int64_t deadline_ms, bool timed) {
  int corrupt_in_a_row = 0;
  for (;;) {
    std::int64_t now = clock_.now_ms();
    if (!connected_) {
      if (now >= next_attempt_ms_) try_reconnect(now);
      if (!connected_) {
        if (!timed && policy_.give_up_after_ms > 0 && now - lost_at_ms_ >= policy_.give_up_after_ms)
          return {StatusCode::disconnected, "source " + quote_text(uri_) + " still disconnected after " +
                                                std::to_string(now - lost_at_ms_) + " ms and " +
                                                std::to_string(attempts_) + " attempts; giving up"};
        if (now >= deadline_ms) return waiting_;
        std::int64_t wake = std::min(next_attempt_ms_, deadline_ms);
        if (!timed && policy_.give_up_after_ms > 0) wake = std::min(wake, lost_at_ms_ + policy_.give_up_after_ms);
        clock_.sleep_until_ms(wake);
        continue;
      }
      now = clock_.now_ms();
    }

    Status s;
    if (timed) {
      const std::int64_t left = std::max<std::int64_t>(deadline_ms - now, 0);
      s = inner_->read_for(slot, static_cast<int>(std::min<std::int64_t>(left, 1 << 30)));
    } else {
      s = inner_->read(slot);
    }
    if (s) {
      std::uint64_t index = slot.index + index_offset_;
      if (renumber_ && delivered_ && index <= last_index_) {
        index_offset_ += last_index_ + 1 - index;
        index = last_index_ + 1;
      }
      renumber_ = false;
      slot.index = index;
      last_index_ = index;
      delivered_ = true;
      return s;
    }
    switch (s.code()) {
      case StatusCode::disconnected: lost(s, clock_.now_ms()); continue;
      case StatusCode::corrupt_data:
        ++corrupt_dropped_;  // dropped, never passed on; the next frame may be fine
        if (policy_.tell_corrupt_frames) tell({s.code(), "corrupt frame dropped: " + s.message()});
        if (++corrupt_in_a_row >= kMaxCorruptInARow)
          return {StatusCode::corrupt_data, "source " + quote_text(uri_) + ": " + std::to_string(corrupt_in_a_row) +
                                                " corrupt frames in a row (last: " + s.message() + ")"};
        if (timed && clock_.now_ms() >= deadline_ms) return {StatusCode::timeout, "no frame"};
        continue;
      default: return s;
    }
  }
}

}  // namespace sf::hal
