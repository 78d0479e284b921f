// The Appliance's start-up: LCM and the export worker first (so that every failure after them
// is seen in status), then the sensor, which may be missing: the appliance then waits for it in
// ERROR and tries again every kSensorRetryMs and at each RESET. And the last try of a held export
// when SIGTERM comes.
#include <chrono>
#include <cstdio>
#include <thread>
#include <utility>

#include "base/quote.hpp"
#include "firmware/appliance/appliance.hpp"
#include "firmware/backends.hpp"
#include "firmware/sources.hpp"

namespace sf::fw::app {
namespace {

constexpr double kSensorHz = 30.0;
// As `scan`: live, one slot being written, one tracked, one waiting; replays a little read-ahead.
constexpr std::size_t kLiveRingSlots = 3;
constexpr std::size_t kReplayRingSlots = 4;
// The capture thread's longest wait in one read: how soon it sees the ring stop.
constexpr int kReadTimeoutMs = 100;
// How long the last try of a held export may take at exit (marching cubes is done: only writes).
constexpr std::int64_t kExitExportBudgetMs = 30'000;

}  // namespace

bool Appliance::boot_io(std::string& error) {
  IoOptions io;
  io.url = config_.lcm.url;
  io.commands_enabled = config_.commands.enabled;
  io.key = options_.command_key;
  io.max_age_us = static_cast<std::int64_t>(config_.commands.max_age_s * 1e6);
  io.on_open = options_.on_bus_open;
  io.on_tick = options_.on_io_tick;
  if (Status s = io_.start(std::move(io)); !s) {
    error = s.message();
    return false;
  }
  publish_status();  // boot, the first state every listener sees
  ExportOptions exports;
  exports.dir = config_.export_files.dir;
  exports.formats = config_.export_files.formats;
  exports.zstd = config_.lcm.mesh_zstd;
  exporter_.start(pipeline_, std::move(exports), io_.files(), io_.lines());
  return true;
}

bool Appliance::boot_sensor(std::string& error, bool& fatal) {
  fatal = false;
  hal::DepthSensor& sensor = devices_.sensor;
  if (devices_.open_at_boot) {
    if (Status s = sensor.open(config_.sensor.uri); !s) {
      error = s.message();
      return false;
    }
  }
  pipe::Intrinsics K;
  if (Status s = sensor.intrinsics(K); !s) {
    error = s.message();
    return false;
  }
  if (config_.sensor.has_intrinsics) {
    K.fx = config_.sensor.intrinsics[0];
    K.fy = config_.sensor.intrinsics[1];
    K.cx = config_.sensor.intrinsics[2];
    K.cy = config_.sensor.intrinsics[3];
  }
  const bool paced = devices_.live_source || config_.sensor.realtime;
  pipe::PipelineConfig pipeline_config = config_.pipeline;
  pipeline_config.deadline.enabled = paced;
  pipeline_config.force_scalar = force_scalar_;
  if (!pipeline_.init(pipeline_config, K, &error)) {
    error = "config: " + error + ", for " + escape_text(config_.sensor.uri) + " (" + std::to_string(K.width) + "x" +
            std::to_string(K.height) + ")";
    fatal = true;
    return false;
  }
  ring_.init(devices_.live_source ? kLiveRingSlots : kReplayRingSlots, sensor.mode(),
             paced ? FrameRing::Policy::drop_oldest : FrameRing::Policy::lossless);
  if (Status s = sensor.start(); !s) {
    error = s.message();
    return false;
  }
  sensor_started_ = true;
  CaptureOptions capture;
  capture.pace_hz = !devices_.live_source && config_.sensor.realtime ? kSensorHz : 0.0;
  capture.read_timeout_ms = kReadTimeoutMs;
  hal::usb::UsbDeviceInfo usb_device;
  if (devices_.live_source && usb_device_for_source(config_.sensor.uri, usb_device)) {
    // Tests inject a resetter; a build without libusb has none and resets nothing.
    if (!usb_resetter_) {
      if (Status made = backends::make_usb_resetter(usb_resetter_); !made)
        say("scanforge: %s is not reset if its frames stop: %s", hal::usb::describe(usb_device).c_str(),
            made.message().c_str());
    }
    if (usb_resetter_) {
      wedge_ = std::make_unique<hal::usb::WedgeRecovery>(usb_device, *usb_resetter_);
      capture.wedge = wedge_.get();
      say("scanforge: %s is reset if its frames stop while it stays plugged in",
          hal::usb::describe(usb_device).c_str());
    }
  }
  capture_.start(sensor, ring_, capture);

  const Eigen::Vector3i& cells = pipeline_.volume().resolution();
  say("scanforge: appliance on %s %dx%d, volume %dx%dx%d, kernels %s, %.1f MiB fixed at start-up; "
      "exports to %s",
      escape_text(config_.sensor.uri).c_str(), K.width, K.height, cells.x(), cells.y(), cells.z(),
      pipeline_.kernels_name(),
      static_cast<double>(pipeline_.memory_bytes() + ring_.memory_bytes()) / (1024.0 * 1024.0),
      escape_text(config_.export_files.dir).c_str());
  return true;
}

void Appliance::set_sensor_missing_error(const std::string& why) {
  set_error("sensor: " + why + " (retrying every " + std::to_string(kSensorRetryMs / 1000) +
            " s; RESET retries at once)");
}

void Appliance::retry_sensor() {
  next_sensor_retry_ms_ = devices_.clock.now_ms() + kSensorRetryMs;
  std::string error;
  bool fatal = false;  // a config that does not fit the sensor stays an error in status too
  if (!boot_sensor(error, fatal)) {
    set_sensor_missing_error(error);
    return;
  }
  sensor_missing_ = false;
  raise(Event::booted);  // error -> idle, the error cleared
}

void Appliance::retry_held_export_before_exit() {
  // SIGTERM while a failed export is held: one more try (the disk may have room by now), so that
  // stopping the service does not lose a scan that can be written.
  const State s = state_.load();
  if (exports_pending_ == 0 || export_in_flight_ || (s != State::idle && s != State::error)) return;
  raise(Event::export_pressed);  // -> exporting, write_export
  const std::int64_t give_up_ms = devices_.clock.now_ms() + kExitExportBudgetMs;
  while (export_in_flight_ && devices_.clock.now_ms() < give_up_ms) {
    heartbeat_.fetch_add(1, std::memory_order_relaxed);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    poll_exports();
    if (devices_.clock.now_ms() >= next_status_ms_) publish_status();
  }
  publish_status();
}

}  // namespace sf::fw::app
