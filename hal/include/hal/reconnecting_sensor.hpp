#pragma once
// A decorator for live depth sensors: when a read says `disconnected` (the device was unplugged),
// it stops the sensor and tries open(uri) + the selected modes + start() again, with exponential
// back-off, until the device is back; the caller's stream simply continues. Corrupt or short
// frames (corrupt_data) are dropped and counted, never passed on. Both show in counters().
//
//   std::unique_ptr<DepthSensor> s = ...opened...;
//   auto live = std::make_unique<ReconnectingSensor>(std::move(s), uri);
//   live->select_mode(m); live->start();
//   live->read(slot);            // blocks across an unplug (give_up_after_ms: 0 = for ever)
//   live->read_for(slot, 100);   // while unplugged: `disconnected` after at most 100 ms, with a
//                                // message saying how long, and when the next attempt is
//
// The inner sensor must accept open() again after stop(), as every backend's does.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hal/clock.hpp"
#include "hal/depth_sensor.hpp"

namespace sf::hal {

struct ReconnectPolicy {
  int initial_backoff_ms = 100;      // first attempt this long after the unplug
  int max_backoff_ms = 2000;         // each failed attempt doubles the wait, up to this
  int give_up_after_ms = 0;          // read() returns `disconnected` after this long (0: never)
  bool tell_corrupt_frames = false;  // each dropped corrupt frame to the listener too (replays)
};
// invalid_argument naming the field.
Status validate(const ReconnectPolicy& policy);

class ReconnectingSensor final : public DepthSensor {
 public:
  // inner is already open() on uri; reconnects reopen the same uri.
  ReconnectingSensor(std::unique_ptr<DepthSensor> inner, std::string uri, ReconnectPolicy policy = {},
                     Clock& clock = SteadyClock::instance());

  // Told each change, one line each: disconnected, an attempt failed, reconnected. Set-up only.
  void set_listener(std::function<void(const Status&)> listener) { listener_ = std::move(listener); }

  Status enumerate(std::vector<SensorInfo>& out) override { return inner_->enumerate(out); }
  Status open(std::string_view uri) override;
  Status list_modes(std::vector<DepthMode>& out) const override { return inner_->list_modes(out); }
  Status select_mode(const DepthMode& mode) override;
  DepthMode mode() const override { return inner_->mode(); }
  Status start() override;
  Status stop() override;
  Status read(DepthFrame& slot) override;
  Status read_for(DepthFrame& slot, int timeout_ms) override;
  Status intrinsics(pipe::Intrinsics& out) const override;
  Status list_color_modes(std::vector<DepthMode>& out) const override { return inner_->list_color_modes(out); }
  Status select_color_mode(const DepthMode& mode) override;
  Status color_intrinsics(pipe::Intrinsics& out) const override { return inner_->color_intrinsics(out); }
  Status set_depth_to_color_registration(bool on) override;
  // The inner sensor's counts plus this decorator's reconnects and dropped frames.
  SensorCounters counters() const override;
  std::uint64_t stream_length() const override { return inner_->stream_length(); }

  bool connected() const { return connected_; }
  // While disconnected: what the last read said (how long, attempts, next try); else ok.
  const Status& waiting_status() const { return waiting_; }
  DepthSensor& inner() { return *inner_; }
  const std::string& uri() const { return uri_; }

 private:
  Status read_until(DepthFrame& slot, std::int64_t deadline_ms, bool timed);
  void lost(const Status& why, std::int64_t now_ms);
  void try_reconnect(std::int64_t now_ms);
  Status reopen();
  void tell(const Status& status) {
    if (listener_) listener_(status);
  }

  std::unique_ptr<DepthSensor> inner_;
  std::string uri_;
  ReconnectPolicy policy_;
  Clock& clock_;
  std::function<void(const Status&)> listener_;

  // What to restore after a reconnect.
  DepthMode mode_{};
  bool mode_selected_ = false;
  DepthMode color_mode_{};
  bool color_selected_ = false;
  bool registration_ = false;
  bool started_ = false;

  bool connected_ = true;
  std::int64_t lost_at_ms_ = 0;
  std::int64_t next_attempt_ms_ = 0;
  int backoff_ms_ = 0;
  int attempts_ = 0;
  Status waiting_;

  // Indices keep counting up across a reconnect, whatever the device restarts at.
  bool renumber_ = false;
  bool delivered_ = false;
  std::uint64_t last_index_ = 0;
  std::uint64_t index_offset_ = 0;

  std::uint64_t reconnects_ = 0;
  std::uint64_t corrupt_dropped_ = 0;
};

}  // namespace sf::hal
