#pragma once
// Hands raw frames from libfreenect's USB thread (the producer, inside freenect_process_events)
// to read() (the consumer) through three preallocated buffers: the producer fills its back
// buffer and swaps it with the middle one in one atomic exchange, the consumer swaps the middle
// one for its front buffer when it holds a fresh frame. Neither side ever waits for the other
// on a lock: publish() is an exchange and a sem_post, so a slow reader never stalls the USB
// thread, it only misses frames (counted in overwritten()). Nothing allocates after init().
//
// A lossless producer (fakenect, a file replay) instead waits in wait_taken() until the reader
// has taken the last frame before it asks libfreenect for the next one.
#include <semaphore.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "base/status.hpp"

namespace sf::hal::freenect {

struct RawFrame {
  std::vector<std::uint16_t> pixels;  // sized by init(), never resized
  std::uint32_t device_ticks = 0;     // the device's 32-bit timestamp, as libfreenect gave it
  std::uint64_t unwrapped_ticks = 0;  // the same clock with its wraps counted (monotonic)
  bool suspect = false;               // libfreenect logged lost or short packets for this frame
};

class FrameExchange {
 public:
  FrameExchange();
  ~FrameExchange();
  FrameExchange(const FrameExchange&) = delete;
  FrameExchange& operator=(const FrameExchange&) = delete;

  // Sizes the three buffers and forgets any frame, wrap count and finish status.
  void init(std::size_t pixels);
  std::size_t pixels() const { return buffers_[0].pixels.size(); }

  // Producer. The buffer to fill next (at least pixels() elements).
  std::uint16_t* back() { return buffers_[back_].pixels.data(); }
  // Publishes the back buffer as the newest frame, stamped with the device's 32-bit clock.
  void publish(std::uint32_t device_ticks, bool suspect);
  // Lossless producers: waits until the last published frame was taken or timeout_ms passed;
  // true when it was taken (or none is pending).
  bool wait_taken(int timeout_ms);
  // No frame will follow: take() returns status once the frames before it are taken.
  void finish(Status status);

  // Consumer. The newest frame in out, waiting at most timeout_ms (< 0: without limit). ok with
  // out set (valid until the next take()); timeout; or the finish status.
  Status take(int timeout_ms, const RawFrame*& out);

  // Frames published but replaced by a newer one before the reader took them.
  std::uint64_t overwritten() const { return overwritten_.load(std::memory_order_relaxed); }

 private:
  static constexpr unsigned kFresh = 4;  // in middle_: the middle buffer holds an untaken frame
  RawFrame buffers_[3];
  unsigned back_ = 0;                // producer's
  unsigned front_ = 1;               // consumer's
  std::atomic<unsigned> middle_{2};  // index | kFresh
  std::atomic<bool> finished_{false};
  Status finish_status_;          // written before finished_ is set
  std::uint32_t last_ticks_ = 0;  // producer's unwrap state
  std::uint64_t wraps_ = 0;
  bool have_ticks_ = false;
  std::atomic<std::uint64_t> overwritten_{0};
  sem_t published_;  // posted per publish() and by finish()
  sem_t taken_;      // posted per take() of a frame
};

}  // namespace sf::hal::freenect
