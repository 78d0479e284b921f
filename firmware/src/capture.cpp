#include "firmware/capture.hpp"

#include <chrono>
#include <utility>

#include "base/allocation_counter.hpp"

namespace sf::fw {

void CaptureThread::start(hal::DepthSensor& sensor, FrameRing& ring, const CaptureOptions& options) {
  join();
  allocations_ = 0;
  away_ = false;
  thread_ = std::thread([this, &sensor, &ring, options] { run(sensor, ring, options); });
}

void CaptureThread::join() {
  if (thread_.joinable()) thread_.join();
}

void CaptureThread::run(hal::DepthSensor& sensor, FrameRing& ring, CaptureOptions options) {
  using Clock = std::chrono::steady_clock;
  const auto period =
      options.pace_hz > 0 ? std::chrono::duration<double>(1.0 / options.pace_hz) : std::chrono::duration<double>(0);
  const auto t0 = Clock::now();
  const auto now_ms = [] {
    return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now().time_since_epoch()).count();
  };
  if (options.wedge) options.wedge->start(now_ms());
  std::size_t read = 0;
  Status final_status(StatusCode::end_of_stream, "end of stream");
  while (options.max_frames == 0 || read < options.max_frames) {
    if (options.pace_hz > 0)
      std::this_thread::sleep_until(t0 +
                                    std::chrono::duration_cast<Clock::duration>(period * static_cast<double>(read)));
    hal::DepthFrame* slot = ring.begin_write();
    if (!slot) {  // the pipeline has stopped
      final_status = Status::ok();
      break;
    }
    Status status;
    std::uint64_t allocated = 0;
    const auto read_started = Clock::now();
    {
      AllocationScope scope;
      status = options.read_timeout_ms > 0 ? sensor.read_for(*slot, options.read_timeout_ms) : sensor.read(*slot);
      allocated = scope.count();
    }
    const bool wait_out = options.read_timeout_ms > 0 &&
                          (status.code() == StatusCode::timeout || status.code() == StatusCode::disconnected);
    if (wait_out) {
      ring.abort_write();
      if (options.wedge && status.code() == StatusCode::timeout) {
        Status verdict = options.wedge->poll(now_ms());          // may reset the device
        if (!verdict && options.wedge->watchdog().given_up()) {  // resets did not help
          final_status = std::move(verdict);
          break;
        }
      }
      if (status.code() == StatusCode::disconnected) {
        away_ = true;
        // A source that says so at once (no reconnecting wrapper) is not asked again at once.
        const auto timeout = std::chrono::milliseconds(options.read_timeout_ms);
        if (Clock::now() - read_started < timeout) std::this_thread::sleep_until(read_started + timeout);
      }
      continue;
    }
    if (!status) {  // the error text itself may allocate: only good reads are counted
      ring.abort_write();
      final_status = std::move(status);
      break;
    }
    if (read > 0) allocations_ += allocated;  // the first read may size lazily, as init would
    away_ = false;
    if (options.wedge) options.wedge->frame_arrived(now_ms());
    ring.end_write();
    ++read;
  }
  if (options.max_frames > 0 && read == options.max_frames) final_status = Status::ok();
  ring.close(std::move(final_status));
}

}  // namespace sf::fw
