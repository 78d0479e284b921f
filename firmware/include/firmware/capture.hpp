#pragma once
// The capture thread: reads the sensor into the ring's slots until the stream ends, an error
// stops it, enough frames were read, or the pipeline stops the ring. File sources can be paced
// at the sensor's 30 Hz (`scan --realtime`), so that a replay exercises the deadline policy.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>

#include "firmware/frame_ring.hpp"
#include "hal/depth_sensor.hpp"
#include "hal/usb_cameras.hpp"

namespace sf::fw {

struct CaptureOptions {
  double pace_hz = 0.0;        // > 0: read frame n no earlier than n / pace_hz after the first
  std::size_t max_frames = 0;  // 0 = until the stream ends
  // > 0: reads use read_for(slot, read_timeout_ms), and `timeout` and `disconnected` are waited
  // out rather than ending capture, so that the ring's stop() is seen while a live device is
  // away (the appliance; a ReconnectingSensor reconnects meanwhile). 0: read(), and any error
  // ends capture (scan).
  int read_timeout_ms = 0;
  // With read_timeout_ms: the USB camera behind the source (usb_device_for_source), reset when
  // reads keep timing out while it stays plugged in (a wedged firmware); when resets do not
  // help, capture ends with its one-line error. Not owned; nullptr: no such guard.
  hal::usb::WedgeRecovery* wedge = nullptr;
};

class CaptureThread {
 public:
  ~CaptureThread() { join(); }
  // The sensor must be started. The ring is closed when capture ends, with the reason.
  void start(hal::DepthSensor& sensor, FrameRing& ring, const CaptureOptions& options);
  void join();
  // Heap allocations the capture thread made in its reads after the first frame: with
  // allocations_after_init, what the board's per-frame work allocates.
  std::uint64_t allocations() const { return allocations_.load(); }
  // With read_timeout_ms: the last read said `disconnected` (the device is away).
  bool sensor_away() const { return away_.load(); }

 private:
  void run(hal::DepthSensor& sensor, FrameRing& ring, CaptureOptions options);

  std::thread thread_;
  std::atomic<std::uint64_t> allocations_{0};
  std::atomic<bool> away_{false};
};

}  // namespace sf::fw
