#include "firmware/appliance/appliance.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <thread>
#include <utility>

#include "base/allocation_counter.hpp"
#include "base/env.hpp"
#include "base/quote.hpp"
#include "bus/lcm_bus.hpp"
#include "firmware/appliance/preview.hpp"

namespace sf::fw::app {
namespace {

// The loop's longest wait for a frame: how soon a button or a command is seen.
constexpr int kLoopWaitMs = 10;

}  // namespace

Appliance::Appliance(const ApplianceConfig& config, const ApplianceDevices& devices, ApplianceRunOptions options)
    : config_(config), devices_(devices), options_(std::move(options)) {
  // Test hook (docs/appliance.md, "systemd, watchdog and the test hook"): the loop sleeps SCANFORGE_TEST_STALL_MS once,
  // when it takes frame SCANFORGE_TEST_STALL_AT_FRAME (default 30) from the sensor, in any state.
  stall_ms_ = static_cast<int>(env_integer("SCANFORGE_TEST_STALL_MS", 0));
  stall_at_frame_ = static_cast<std::uint64_t>(env_integer("SCANFORGE_TEST_STALL_AT_FRAME", 30));
  force_scalar_ = env_flag("SCANFORGE_FORCE_SCALAR");
  trace_ = env_flag("SCANFORGE_TRACE");  // as for scan: events the table ignores go to stderr
  status_period_ms_ = static_cast<std::int64_t>(1000.0 / config_.lcm.status_hz + 0.5);
  preview_period_ms_ =
      config_.lcm.preview_hz > 0 ? static_cast<std::int64_t>(1000.0 / config_.lcm.preview_hz + 0.5) : 0;
}

Appliance::~Appliance() { shut_down_threads(); }

int Appliance::run() {
  notifier_.start(heartbeat_);
  apply_leds();
  std::string error;
  if (!boot_io(error)) {
    set_error(error);
    raise(Event::boot_failed);
    std::fprintf(stderr, "scanforge: %s\n", error.c_str());
    shut_down_threads();
    return 1;
  }
  bool fatal = false;
  if (boot_sensor(error, fatal)) {
    raise(Event::booted);
  } else if (fatal) {  // the config cannot work with this sensor: retrying will not help
    set_error(error);
    raise(Event::boot_failed);
    std::fprintf(stderr, "scanforge: %s\n", error.c_str());
    publish_status();
    shut_down_threads();
    return 1;
  } else {
    // No sensor: wait for it in ERROR (lit, and why in status) rather than exit into a restart loop.
    sensor_missing_ = true;
    std::fprintf(stderr, "scanforge: sensor: %s (retrying every %lld s, and at RESET)\n", error.c_str(),
                 static_cast<long long>(kSensorRetryMs / 1000));
    set_sensor_missing_error(error);
    next_sensor_retry_ms_ = devices_.clock.now_ms() + kSensorRetryMs;
    raise(Event::boot_failed);
  }
  loop();
  retry_held_export_before_exit();
  shut_down_threads();
  if (exports_pending_ > 0) {
    // last_error names the file and why; what it says about EXPORT no longer holds.
    std::string_view why(last_error_.data(), last_error_size_);
    why = why.substr(0, why.find("; the scan is kept"));
    std::fprintf(stderr, "scanforge: %d finished scan%s not written before exit, the last try too: %.*s\n",
                 exports_pending_, exports_pending_ == 1 ? " was" : "s were", static_cast<int>(why.size()), why.data());
    return 1;
  }
  return 0;
}

void Appliance::shut_down_threads() {
  ring_.stop();
  capture_.join();
  if (sensor_started_) (void)devices_.sensor.stop();
  sensor_started_ = false;
  exporter_.stop();
  io_.finish();  // after the exporter: it publishes the last mesh's chunks
  notifier_.stop();
}

bool Appliance::scanning_state() const {
  const State s = state_.load();
  return s == State::scanning || s == State::lost_tracking || s == State::paused;
}

void Appliance::loop() {
  const bool drain_when_idle = devices_.live_source || config_.sensor.realtime;
  while (!shut_down_) {
    heartbeat_.fetch_add(1, std::memory_order_relaxed);
    const int transitions_before = transitions_;
    AllocationScope scope;
    poll_buttons();
    poll_remote();
    poll_exports();
    if (terminate_.load()) raise(Event::terminate);
    if (options_.exit_when_idle && buttons_done_ && state_ == State::idle && exports_pending_ == 0 &&
        !export_in_flight_)
      shut_down_ = true;
    if (shut_down_) break;
    check_sensor();
    const std::int64_t now = devices_.clock.now_ms();
    if (sensor_missing_ && now >= next_sensor_retry_ms_) retry_sensor();
    const int wait = static_cast<int>(std::clamp<std::int64_t>(next_status_ms_ - now, 0, kLoopWaitMs));
    if (!sensor_missing_ && (scanning_state() || drain_when_idle)) {
      take_frame(wait);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(wait));  // a lossless replay waits for START
    }
    if (devices_.clock.now_ms() >= next_status_ms_) publish_status();
    if (transitions_ == transitions_before) steady_allocations_ += scope.count();
  }
  publish_status();  // the last word: idle (or error), seen by every listener
}

void Appliance::take_frame(int wait_ms) {
  hal::DepthFrame* frame = ring_.begin_read_for(wait_ms);
  if (!frame) return;
  ++frames_seen_;
  maybe_stall_for_test();
  if (state_ == State::paused) {
    set_error("");  // the sensor is back: what paused the scan no longer holds
    raise(Event::sensor_back);
  }
  if (state_ == State::scanning || state_ == State::lost_tracking) process(*frame);
  ring_.end_read();
}

void Appliance::maybe_stall_for_test() {
  if (stall_ms_ > 0 && frames_seen_ == stall_at_frame_) {
    std::fprintf(stderr, "scanforge: test hook: the pipeline loop stalls for %d ms at frame %llu\n", stall_ms_,
                 static_cast<unsigned long long>(frames_seen_));
    std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms_));
  }
}

void Appliance::process(const hal::DepthFrame& frame) {
  last_result_ = pipeline_.process(frame.depth_mm.view());
  frames_processed_total_.fetch_add(1, std::memory_order_relaxed);
  ++scan_frames_;
  frame_times_ms_[frame_times_count_++ % frame_times_ms_.size()] = devices_.clock.now_ms();
  const bool tracked = last_result_.track.state == pipe::TrackingState::ok;
  if (tracked) ++scan_tracked_;
  else ++scan_lost_;
  if (last_result_.deadline_level > 0) ++degraded_frames_;

  const std::int64_t now = devices_.clock.now_ms();
  if (preview_period_ms_ > 0 && now >= next_preview_ms_) {
    advance_on_grid(next_preview_ms_, preview_period_ms_, now);  // 5 Hz stays 5 Hz when a frame ends late
    const Eigen::Matrix3f R_volume_from_cam =
        (pipeline_.T_world_from_volume().inverse() * pipeline_.T_world_from_cam()).linear().cast<float>();
    preview_.utime = bus::wall_utime();
    preview_.frame = scan_frames_;
    preview_.width = scanforge::preview_t::WIDTH;
    preview_.height = scanforge::preview_t::HEIGHT;
    render_preview(pipeline_.model_maps(), R_volume_from_cam, reinterpret_cast<std::uint8_t*>(preview_.pixels),
                   preview_.width, preview_.height);
    (void)io_.previews().push(preview_);  // full: the I/O thread is behind, and this one is dropped
  }
  if (state_ == State::scanning && !tracked) raise(Event::tracking_lost);
  else if (state_ == State::lost_tracking && tracked) raise(Event::tracking_recovered);
}

void Appliance::check_sensor() {
  const State s = state_.load();
  if (s != State::scanning && s != State::lost_tracking) return;
  if (ring_.drained()) {
    const Status why = ring_.closing_status();
    set_error("the sensor delivers no more frames (" + why.message() + "); STOP finishes the scan",
              ErrorScope::until_scan_ends);
    raise(Event::sensor_lost);
  } else if (capture_.sensor_away() && !ring_.has_frame()) {  // the frames read before go first
    set_error("the sensor is away (unplugged?); the scan resumes when it is back");
    raise(Event::sensor_lost);
  }
}

void Appliance::poll_buttons() {
  for (int i = 0; i < 8 && !buttons_done_; ++i) {
    hal::ButtonEvent event;
    const Status s = devices_.buttons.poll(event, 0);
    if (s.code() == StatusCode::timeout) return;
    if (s.code() == StatusCode::end_of_stream) {
      buttons_done_ = true;
      return;
    }
    if (!s) {
      std::fprintf(stderr, "scanforge: buttons: %s (no more button input; remote commands still work)\n",
                   s.message().c_str());
      set_error("buttons: " + s.message());
      buttons_done_ = true;
      return;
    }
    switch (event.button) {
      case hal::Button::start_stop:
        // A short press acts on release, so that a long press is never also a START or STOP.
        if (event.edge == hal::ButtonEdge::long_press) raise(Event::start_stop_long);
        else if (event.edge == hal::ButtonEdge::release && event.held_ms < config_.buttons.timing.long_press_ms)
          raise(Event::start_stop_pressed);
        break;
      case hal::Button::reset:
        if (event.edge == hal::ButtonEdge::press) raise(Event::reset_pressed);
        break;
      case hal::Button::export_mesh:
        if (event.edge == hal::ButtonEdge::press) raise(Event::export_pressed);
        break;
    }
  }
}

void Appliance::poll_remote() {
  RemoteCommand command;
  while (io_.commands().pop(command)) {
    if (!command.accepted) {
      set_error(command.note.view());
      continue;
    }
    const State s = state_.load();
    // START only starts and STOP only stops: a START that arrives twice never ends the scan.
    if (command.command == scanforge::command_t::START && s == State::idle) raise(Event::start_stop_pressed);
    else if (command.command == scanforge::command_t::STOP && scanning_state()) raise(Event::start_stop_pressed);
    else if (command.command == scanforge::command_t::EXPORT) raise(Event::export_pressed);
  }
}

void Appliance::poll_exports() {
  ExportResult result;
  while (exporter_.poll(result)) {
    export_in_flight_ = false;
    const bool held_before = held_after_failure_;
    exports_pending_ = result.pending;
    if (result.kind == ExportResult::Kind::export_failed) held_after_failure_ = true;
    if (result.kind == ExportResult::Kind::exported && result.pending == 0) held_after_failure_ = false;
    switch (result.kind) {
      case ExportResult::Kind::finalized:
        say("scanforge: mesh extracted: %.*s", static_cast<int>(result.message.size), result.message.bytes.data());
        raise(Event::finalized);
        break;
      case ExportResult::Kind::finalized_empty:
        set_error(result.message.view());
        raise(Event::finalized_empty);
        break;
      case ExportResult::Kind::exported:
        scans_exported_ += result.scans_written;
        raise(Event::exported);
        break;
      case ExportResult::Kind::export_failed:
        set_error(result.message.view());
        raise(Event::export_failed);
        break;
    }
    if (held_before != held_after_failure_) apply_leds();
  }
}

void Appliance::raise(Event event) {
  const State from = state_.load();
  // The table's two guards (state_machine.hpp): EXPORT outside a scan needs a scan to write, and
  // no scan starts while the export worker holds as many unwritten scans as it can.
  if (event == Event::export_pressed && (from == State::idle || from == State::error) && exports_pending_ == 0) return;
  if (event == Event::start_stop_pressed && from == State::idle && exports_pending_ >= ExportWorker::kMaxPending) {
    char text[96];
    std::snprintf(text, sizeof text, "%d scans wait for export: press EXPORT (or free the disk) first",
                  exports_pending_);
    set_error(text);
    return;
  }
  if (event == Event::reset_pressed && from == State::error && sensor_missing_) {
    retry_sensor();  // RESET asks for the sensor at once; the error stays until it opens
    return;
  }
  const Transition* row = find_transition(from, event);
  if (!row) {
    if (trace_) std::fprintf(stderr, "scanforge: trace: %s ignored in %s\n", to_string(event), to_string(from));
    return;
  }
  perform(row->action);
  if (row->to != from) {
    state_ = row->to;
    entered(from, event);
  }
}

void Appliance::perform(Action action) {
  switch (action) {
    case Action::none:
    case Action::report_error:  // the caller has set last_error
      break;
    case Action::begin_scan:
    case Action::reset_volume:
    case Action::discard_scan:
      if (action == Action::discard_scan)
        say("scanforge: scan discarded (long press): %lld frames, nothing exported",
            static_cast<long long>(scan_frames_));
      if (action == Action::reset_volume)
        say("scanforge: volume reset after %lld frames", static_cast<long long>(scan_frames_));
      pipeline_.reset();
      scan_frames_ = scan_tracked_ = scan_lost_ = 0;
      frame_times_count_ = 0;
      scan_started_ms_ = devices_.clock.now_ms();
      last_result_ = {};
      if (action == Action::begin_scan || (action == Action::discard_scan && error_ends_with_scan_)) set_error("");
      break;
    case Action::finalize_scan:
      // "STOP finishes the scan" held while the scan waited for STOP; the scan is finished now.
      if (error_ends_with_scan_) set_error("");
      say("scanforge: scan finished: %lld frames (%lld tracked, %lld lost); extracting the mesh",
          static_cast<long long>(scan_frames_), static_cast<long long>(scan_tracked_),
          static_cast<long long>(scan_lost_));
      export_in_flight_ = exporter_.request(ExportRequest::finalize);
      break;
    case Action::write_export: export_in_flight_ = exporter_.request(ExportRequest::write_pending); break;
    case Action::hold_export:
      say("scanforge: %d scan%s held in memory for export", exports_pending_, exports_pending_ == 1 ? "" : "s");
      break;
    case Action::clear_error: set_error(""); break;
    case Action::shut_down: shut_down_ = true; break;
  }
}

}  // namespace sf::fw::app
