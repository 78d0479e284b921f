#pragma once
// The capture ring: a fixed number of preallocated frame slots between one capture thread (the
// producer, which reads the sensor into a slot) and the pipeline thread (the consumer).
//
//  - lossless (file replays, the default): the producer waits for a free slot, and the consumer
//    takes frames oldest first, so a run sees every frame and repeats exactly.
//  - live (sensors, and `scan --realtime`): the producer never waits. With no free slot it
//    reuses the oldest frame not yet taken; the consumer always takes the newest frame and
//    drops the older ones. Every frame lost either way is counted in dropped().
//
// Slots are handed out whole (the reader and the writer never share one), so a frame is never
// torn. Nothing allocates after init().
#include <array>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include "base/status.hpp"
#include "hal/depth_sensor.hpp"

namespace sf::fw {

class FrameRing {
 public:
  enum class Policy { lossless, drop_oldest };
  static constexpr std::size_t kMaxSlots = 16;

  // Allocates capacity slots (2..kMaxSlots) for frames of this mode. Not thread-safe: call first.
  void init(std::size_t capacity, const hal::DepthMode& mode, Policy policy);
  std::size_t capacity() const { return slots_.size(); }
  std::size_t memory_bytes() const;

  // Producer. A slot to fill: lossless waits for one; nullptr once the consumer has stopped.
  hal::DepthFrame* begin_write();
  void end_write();    // publishes the slot begin_write() gave
  void abort_write();  // gives it back unpublished (the read failed)
  // No more frames will come: status says why (end_of_stream, or the error that stopped capture).
  void close(Status status);

  // Consumer. The next frame: waits for one; nullptr when the ring is closed and drained, and
  // closing_status() then says why.
  hal::DepthFrame* begin_read();
  // As begin_read(), waiting at most timeout_ms: nullptr also on a timeout; drained() then
  // tells the two apart. For a consumer with other work to poll (the appliance's loop).
  hal::DepthFrame* begin_read_for(int timeout_ms);
  // Closed and every frame taken: no frame will ever come.
  bool drained() const;
  // A frame waits to be taken.
  bool has_frame() const;
  void end_read();  // gives the slot back
  // The consumer is done (an error, or enough frames): the producer's waits return nullptr.
  void stop();

  Status closing_status() const;
  std::uint64_t dropped() const;
  std::uint64_t published() const;

 private:
  enum class State : std::uint8_t { free, writing, filled, reading };
  int take_free_slot() const;                                        // -1 when none; with the lock held
  int pop_oldest();                                                  // from the filled FIFO; with the lock held
  hal::DepthFrame* take_locked(std::unique_lock<std::mutex>& lock);  // a frame is there

  Policy policy_ = Policy::lossless;
  std::vector<hal::DepthFrame> slots_;
  std::array<State, kMaxSlots> state_{};
  std::array<int, kMaxSlots> fifo_{};  // filled slots, oldest first, from fifo_head_
  std::size_t fifo_head_ = 0, fifo_size_ = 0;
  int writing_ = -1, reading_ = -1;
  bool closed_ = false, stopped_ = false;
  Status closing_status_;
  std::uint64_t dropped_ = 0, published_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable slot_freed_, frame_ready_;
};

}  // namespace sf::fw
