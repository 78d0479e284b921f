#pragma once
// The appliance (`scanforge run`): buttons, LEDs, the scan state machine (state_machine.hpp),
// the pipeline, export and LCM. It is given devices already opened, so that `scanforge run`
// wires real backends from config and tests run it in-process with simulated ones over memq://.
//
// Threads: capture (CaptureThread into the FrameRing), the pipeline loop (run(): buttons polled
// without blocking, the state machine, one frame at a time; it never blocks on I/O and its
// steady path allocates nothing), the I/O thread (io_thread.hpp: LCM), the export worker
// (export_worker.hpp: marching cubes and files) and the systemd notifier.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include <scanforge/preview_t.hpp>
#include <scanforge/status_t.hpp>

#include "firmware/appliance/appliance_config.hpp"
#include "firmware/appliance/export_worker.hpp"
#include "firmware/appliance/io_thread.hpp"
#include "firmware/appliance/state_machine.hpp"
#include "firmware/appliance/systemd_notifier.hpp"
#include "firmware/capture.hpp"
#include "firmware/frame_ring.hpp"
#include "hal/buttons.hpp"
#include "hal/clock.hpp"
#include "hal/depth_sensor.hpp"
#include "hal/leds.hpp"
#include "pipeline/pipeline.hpp"

namespace sf::fw::app {

// The next due time on a fixed grid of period_ms, so that a loop that wakes a little late does
// not stretch the period; after a long stall the grid starts again from now.
inline void advance_on_grid(std::int64_t& next_ms, std::int64_t period_ms, std::int64_t now_ms) {
  next_ms += period_ms;
  if (next_ms <= now_ms) next_ms = now_ms + period_ms;
}

struct ApplianceDevices {
  hal::DepthSensor& sensor;  // opened, not started
  hal::Buttons& buttons;
  hal::Leds& leds;
  hal::Clock& clock;         // status and preview rates, button handling
  bool live_source = false;  // a live sensor: never paced, frames dropped when behind
  // The sensor is not open yet: boot opens it (sensor.open(config.sensor.uri)). When that fails
  // the appliance waits in ERROR, says why in last_error, and tries again every kSensorRetryMs
  // and at each RESET (`scanforge run` passes an OpenLaterSensor).
  bool open_at_boot = false;
};

struct ApplianceRunOptions {
  // Exit 0 once the buttons can send no more (a script has run out), the appliance is idle and
  // no scan waits for export (tests; `scanforge run --exit-when-idle`).
  bool exit_when_idle = false;
  bus::CommandKey command_key;  // used when config.commands.enabled
  // Test hooks on the I/O thread (see IoOptions).
  std::function<void(bus::LcmBus&)> on_bus_open;
  std::function<void(bus::LcmBus&)> on_io_tick;
};

class Appliance {
 public:
  static constexpr std::int64_t kSensorRetryMs = 3000;

  Appliance(const ApplianceConfig& config, const ApplianceDevices& devices, ApplianceRunOptions options);
  ~Appliance();
  Appliance(const Appliance&) = delete;
  Appliance& operator=(const Appliance&) = delete;

  // Boots, runs the loop until SIGTERM/SIGINT (request_terminate) or, with exit_when_idle, the
  // end of the button script, then shuts down. A scan in progress at terminate is finalized and
  // exported first. Returns the exit code: 0, or 1 after a boot failure or when a finished scan
  // could not be written before exit (one line on stderr says which).
  int run();
  // Async-signal-safe: a lock-free atomic store.
  void request_terminate() { terminate_.store(true); }

  State state() const { return state_.load(); }
  // Heap allocations seen in the loop's steady path (iterations that changed no state: frames,
  // buttons, status, previews), from the first frame on. The test proves it is 0.
  std::uint64_t steady_allocations() const { return steady_allocations_.load(); }
  std::uint64_t frames_processed() const { return frames_processed_total_.load(); }
  std::shared_ptr<const pipe::Mesh> last_mesh() const { return exporter_.last_mesh(); }

 private:
  bool boot_io(std::string& error);
  // fatal: the config does not fit the sensor (retrying cannot help).
  bool boot_sensor(std::string& error, bool& fatal);
  void retry_sensor();
  void set_sensor_missing_error(const std::string& why);
  void retry_held_export_before_exit();
  void loop();
  void shut_down_threads();

  // One event through the table, with the Appliance's guards; performs the row's action.
  void raise(Event event);
  void perform(Action action);
  // One stdout line, printed by the I/O thread (the loop never writes to stdout itself).
  void say(const char* format, ...) __attribute__((format(printf, 2, 3)));
  void entered(State from, Event event);
  void apply_leds();
  // until_scan_ends: what the text says is true only inside the scan ("STOP finishes the
  // scan"), so finishing or discarding the scan clears it.
  enum class ErrorScope { until_cleared, until_scan_ends };
  void set_error(std::string_view text, ErrorScope scope = ErrorScope::until_cleared);

  void poll_buttons();
  void poll_remote();
  void poll_exports();
  void check_sensor();
  void take_frame(int wait_ms);
  void process(const hal::DepthFrame& frame);
  void publish_status();
  void maybe_stall_for_test();
  bool scanning_state() const;

  ApplianceConfig config_;
  ApplianceDevices devices_;
  ApplianceRunOptions options_;

  pipe::Pipeline pipeline_;
  FrameRing ring_;
  // A live USB camera's wedge guard (CaptureOptions::wedge), when its device is found at boot.
  std::unique_ptr<hal::usb::UsbResetter> usb_resetter_;
  std::unique_ptr<hal::usb::WedgeRecovery> wedge_;
  CaptureThread capture_;
  IoThread io_;
  ExportWorker exporter_;
  SystemdNotifier notifier_;

  std::atomic<State> state_{State::boot};
  std::atomic<bool> terminate_{false};
  std::atomic<std::uint64_t> heartbeat_{0};
  std::atomic<std::uint64_t> steady_allocations_{0};
  std::atomic<std::uint64_t> frames_processed_total_{0};
  bool shut_down_ = false;
  bool buttons_done_ = false;
  bool sensor_started_ = false;
  bool sensor_missing_ = false;  // boot could not open it: ERROR until a retry does
  std::int64_t next_sensor_retry_ms_ = 0;
  int transitions_ = 0;  // counts every state change: the loop's steady path made none

  // Status, filled in place (status_t and preview_t are fixed size).
  scanforge::status_t status_{};
  scanforge::preview_t preview_{};
  std::int64_t status_seq_ = 0;
  std::int64_t next_status_ms_ = 0;
  std::int64_t next_preview_ms_ = 0;
  std::int64_t status_period_ms_ = 100;
  std::int64_t preview_period_ms_ = 200;
  // The times of the last frames processed, for fps over the last second (or the scan so far).
  std::array<std::int64_t, 128> frame_times_ms_{};
  std::size_t frame_times_count_ = 0;
  std::int64_t scan_started_ms_ = 0;
  pipe::FrameResult last_result_{};
  std::int64_t scan_frames_ = 0, scan_tracked_ = 0, scan_lost_ = 0;
  std::int64_t degraded_frames_ = 0;
  std::int32_t scans_exported_ = 0;
  int exports_pending_ = 0;
  bool held_after_failure_ = false;  // the last write failed and scans wait: status export_pending
  bool export_in_flight_ = false;    // a finalize or write request not answered yet
  std::array<char, 200> last_error_{};
  std::size_t last_error_size_ = 0;
  bool error_ends_with_scan_ = false;  // last_error was set with ErrorScope::until_scan_ends
  std::uint64_t frames_seen_ = 0;      // taken from the ring, any state (the stall hook counts these)
  std::uint64_t stall_at_frame_ = 0;
  int stall_ms_ = 0;
  bool trace_ = false;
  bool force_scalar_ = false;
};

}  // namespace sf::fw::app
