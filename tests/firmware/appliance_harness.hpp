#pragma once
// Runs the Appliance in-process for tests: a real replay sensor (the project's TUM clip, through
// open_source as `scanforge run` opens it), simulated buttons fed line by line through a pipe
// (so that a test presses a button when it has seen what it waits for), simulated LEDs, and LCM
// over memq:// (subscriptions made on the appliance's own bus, which memq requires).
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bus/channels.hpp"
#include "bus/mesh_chunks.hpp"
#include "bus/messages.hpp"
#include "firmware/appliance/appliance.hpp"
#include "firmware/appliance/open_later_sensor.hpp"
#include "firmware/sources.hpp"
#include "hal/sim/buttons_sim.hpp"
#include "hal/sim/leds_sim.hpp"

namespace sf::testing {

inline std::string clip_uri() { return std::string("tum:") + SF_SOURCE_DIR + "/data/tum_fr1_rpy_clip"; }
inline std::string long_scan_uri() { return "synthetic:tabletop"; }

// A config for the clip: lossless (every frame scanned, the replay waits while idle), the
// pipeline's defaults.
inline fw::app::ApplianceConfig clip_config(const std::string& export_dir) {
  fw::app::ApplianceConfig c;
  c.sensor.uri = clip_uri();
  c.sensor.realtime = false;
  c.buttons.backend = fw::app::ButtonsBackend::fifo;
  c.leds.backend = fw::app::LedsBackend::sim;
  c.export_files.dir = export_dir;
  c.lcm.url = "memq://";
  c.lcm.status_hz = 20;
  return c;
}

// For tests that press a button mid-scan and expect the scan still going: the synthetic scene's
// 300 frames, lossless. The clip's 85 frames, replayed as fast as a quiet machine takes them,
// can run out during a press (300 ms) and pause the scan.
inline fw::app::ApplianceConfig long_scan_config(const std::string& export_dir) {
  fw::app::ApplianceConfig c = clip_config(export_dir);
  c.sensor.uri = long_scan_uri();
  return c;
}

class ApplianceHarness {
 public:
  explicit ApplianceHarness(fw::app::ApplianceConfig config, bool exit_when_idle = true)
      : config_(std::move(config)), exit_when_idle_(exit_when_idle) {}
  ~ApplianceHarness() {
    if (thread_.joinable()) {
      appliance_->request_terminate();
      end_buttons();
      thread_.join();
    }
  }

  // Opens the devices and starts Appliance::run() on a thread. false with why in error.
  // open_at_boot: the Appliance opens the sensor itself, as `scanforge run` does (it may be
  // missing then: ERROR, and retries).
  bool start(std::string& error, fw::app::ApplianceRunOptions run = {}, bool open_at_boot = false) {
    fw::SourceOptions source_options;
    if (open_at_boot) {
      sensor_ = std::make_unique<fw::app::OpenLaterSensor>(source_options, hal::ReconnectPolicy{});
    } else if (Status s = fw::open_source(config_.sensor.uri, source_options, sensor_); !s) {
      error = s.message();
      return false;
    }
    int fds[2];
    if (::pipe(fds) != 0) {
      error = "pipe failed";
      return false;
    }
    write_fd_ = fds[1];
    buttons_ = std::make_unique<hal::sim::ButtonsSim>(config_.buttons.timing);
    if (Status s = buttons_->open_stream(fds[0], "test buttons", true); !s) {
      error = s.message();
      return false;
    }
    leds_ = std::make_unique<hal::sim::LedsSim>();
    run.exit_when_idle = exit_when_idle_;
    auto tick = run.on_io_tick;
    run.on_bus_open = [this](bus::LcmBus& bus) { subscribe(bus); };
    run.on_io_tick = [this, tick](bus::LcmBus& bus) {
      std::vector<scanforge::command_t> outgoing;
      {
        std::lock_guard lock(mutex_);
        outgoing.swap(outgoing_);
      }
      for (const auto& command : outgoing) (void)bus.publish(command);
      if (tick) tick(bus);
    };
    appliance_ = std::make_unique<fw::app::Appliance>(
        config_,
        fw::app::ApplianceDevices{*sensor_, *buttons_, *leds_, hal::SteadyClock::instance(), false, open_at_boot},
        std::move(run));
    thread_ = std::thread([this] { exit_code_ = appliance_->run(); });
    return true;
  }

  // A press: down, held hold_ms, up. A stream's lines take effect when they are read, and the
  // loop reads between frames: a hold shorter than a slow frame would read as a bounce.
  void press(hal::Button button, int hold_ms = 300) {
    line(std::string("0 ") + hal::to_string(button) + " down\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(hold_ms));
    line(std::string("0 ") + hal::to_string(button) + " up\n");
  }
  // The button stream ends: with exit_when_idle, the appliance exits once idle.
  void end_buttons() {
    if (write_fd_ >= 0) close(write_fd_);
    write_fd_ = -1;
  }
  // Published on SCANFORGE_COMMAND from the I/O thread.
  void send(const scanforge::command_t& command) {
    std::lock_guard lock(mutex_);
    outgoing_.push_back(command);
  }

  // Waits until pred (called under the lock) holds; false after timeout_ms.
  bool wait_for(const std::function<bool()>& pred, int timeout_ms = 20000) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < until) {
      {
        std::lock_guard lock(mutex_);
        if (pred()) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  bool wait_state(fw::app::State state, int timeout_ms = 20000) {
    return wait_for([&] { return !statuses_.empty() && statuses_.back().state == static_cast<int>(state); },
                    timeout_ms);
  }
  bool wait_frames(std::int64_t frames, int timeout_ms = 20000) {
    return wait_for([&] { return !statuses_.empty() && statuses_.back().frames >= frames; }, timeout_ms);
  }
  bool wait_error(const std::string& part, int timeout_ms = 5000) {
    return wait_for([&] { return !statuses_.empty() && last_error(statuses_.back()).find(part) != std::string::npos; },
                    timeout_ms);
  }
  bool wait_files(std::size_t count, int timeout_ms = 20000) {
    return wait_for([&] { return files_.size() >= count; }, timeout_ms);
  }
  bool wait_chunks(int count, int timeout_ms = 5000) {
    return wait_for([&] { return chunks_ >= count; }, timeout_ms);
  }
  int join() {
    end_buttons();
    thread_.join();
    return exit_code_;
  }

  // The states SCANFORGE_STATUS showed, each change once; without lost_tracking when asked
  // (a real clip may lose a frame or two, which is not what a test of buttons looks at).
  std::vector<fw::app::State> states(bool with_lost_tracking = false) {
    std::lock_guard lock(mutex_);
    std::vector<fw::app::State> out;
    for (const auto& s : statuses_) {
      const auto state = static_cast<fw::app::State>(s.state);
      if (!with_lost_tracking && state == fw::app::State::lost_tracking) continue;
      if (out.empty() || out.back() != state) out.push_back(state);
    }
    return out;
  }
  scanforge::status_t last_status() {
    std::lock_guard lock(mutex_);
    return statuses_.empty() ? scanforge::status_t{} : statuses_.back();
  }
  std::vector<scanforge::status_t> statuses() {
    std::lock_guard lock(mutex_);
    return statuses_;
  }
  static std::string last_error(const scanforge::status_t& s) {
    return std::string(reinterpret_cast<const char*>(s.last_error), static_cast<std::size_t>(s.last_error_length));
  }
  std::vector<bus::MeshReassembler::File> files() {
    std::lock_guard lock(mutex_);
    return files_;
  }
  int previews() {
    std::lock_guard lock(mutex_);
    return previews_;
  }
  int lit_previews() {
    std::lock_guard lock(mutex_);
    return lit_previews_;
  }
  int chunks() {
    std::lock_guard lock(mutex_);
    return chunks_;
  }
  int bad_messages() {
    std::lock_guard lock(mutex_);
    return bad_messages_;
  }
  fw::app::Appliance& appliance() { return *appliance_; }
  hal::sim::LedsSim& leds() { return *leds_; }  // read after join()

 private:
  void line(const std::string& text) {
    if (write_fd_ >= 0) (void)!write(write_fd_, text.data(), text.size());
  }
  void subscribe(bus::LcmBus& bus) {
    (void)bus.subscribe(bus::kStatusChannel,
                        [this](const std::string&, const void* data, std::size_t size, std::int64_t) {
                          scanforge::status_t s;
                          std::lock_guard lock(mutex_);
                          if (bus::decode_status(data, size, s)) statuses_.push_back(s);
                          else ++bad_messages_;
                        });
    (void)bus.subscribe(bus::kPreviewChannel,
                        [this](const std::string&, const void* data, std::size_t size, std::int64_t) {
                          scanforge::preview_t p;
                          std::lock_guard lock(mutex_);
                          if (!bus::decode_preview(data, size, p)) {
                            ++bad_messages_;
                            return;
                          }
                          ++previews_;
                          int lit = 0;
                          for (auto pixel : p.pixels) lit += pixel != 0;
                          if (lit > 100) ++lit_previews_;
                        });
    (void)bus.subscribe(bus::kMeshChannel,
                        [this](const std::string&, const void* data, std::size_t size, std::int64_t) {
                          scanforge::mesh_chunk_t chunk;
                          std::lock_guard lock(mutex_);
                          if (!bus::decode_mesh_chunk(data, size, chunk)) {
                            ++bad_messages_;
                            return;
                          }
                          ++chunks_;
                          std::string why;
                          if (reassembler_.add(chunk, &why) == bus::MeshReassembler::Added::completed) {
                            bus::MeshReassembler::File file;
                            while (reassembler_.take(file)) files_.push_back(std::move(file));
                          }
                        });
  }

  fw::app::ApplianceConfig config_;
  bool exit_when_idle_;
  std::unique_ptr<hal::DepthSensor> sensor_;
  std::unique_ptr<hal::sim::ButtonsSim> buttons_;
  std::unique_ptr<hal::sim::LedsSim> leds_;
  std::unique_ptr<fw::app::Appliance> appliance_;
  int write_fd_ = -1;
  std::thread thread_;
  int exit_code_ = -1;

  std::mutex mutex_;
  std::vector<scanforge::status_t> statuses_;
  std::vector<scanforge::command_t> outgoing_;
  std::vector<bus::MeshReassembler::File> files_;
  bus::MeshReassembler reassembler_;
  int previews_ = 0, lit_previews_ = 0, chunks_ = 0, bad_messages_ = 0;
};

}  // namespace sf::testing
