#include "firmware/frame_ring.hpp"

#include <algorithm>
#include <chrono>

namespace sf::fw {

void FrameRing::init(std::size_t capacity, const hal::DepthMode& mode, Policy policy) {
  capacity = std::clamp<std::size_t>(capacity, 2, kMaxSlots);
  policy_ = policy;
  slots_.clear();
  slots_.resize(capacity);
  for (auto& slot : slots_) slot.allocate(mode);
  state_.fill(State::free);
  fifo_head_ = fifo_size_ = 0;
  writing_ = reading_ = -1;
  closed_ = stopped_ = false;
  closing_status_ = Status::ok();
  dropped_ = published_ = 0;
}

std::size_t FrameRing::memory_bytes() const {
  std::size_t bytes = 0;
  for (const auto& slot : slots_)
    bytes += slot.depth_mm.size() * sizeof(std::uint16_t) + slot.color.size() * sizeof(pipe::Rgb8);
  return bytes;
}

int FrameRing::take_free_slot() const {
  for (std::size_t i = 0; i < slots_.size(); ++i)
    if (state_[i] == State::free) return static_cast<int>(i);
  return -1;
}

int FrameRing::pop_oldest() {
  const int slot = fifo_[fifo_head_];
  fifo_head_ = (fifo_head_ + 1) % kMaxSlots;
  --fifo_size_;
  return slot;
}

hal::DepthFrame* FrameRing::begin_write() {
  std::unique_lock lock(mutex_);
  int slot = -1;
  if (policy_ == Policy::lossless) {
    slot_freed_.wait(lock, [&] { return stopped_ || take_free_slot() >= 0; });
    if (stopped_) return nullptr;
    slot = take_free_slot();
  } else {
    if (stopped_) return nullptr;
    slot = take_free_slot();
    if (slot < 0) {  // every other slot holds a frame not taken yet: the oldest one goes
      slot = pop_oldest();
      ++dropped_;
    }
  }
  state_[slot] = State::writing;
  writing_ = slot;
  return &slots_[slot];
}

void FrameRing::end_write() {
  {
    std::lock_guard lock(mutex_);
    if (writing_ < 0) return;
    state_[writing_] = State::filled;
    fifo_[(fifo_head_ + fifo_size_) % kMaxSlots] = writing_;
    ++fifo_size_;
    ++published_;
    writing_ = -1;
  }
  frame_ready_.notify_one();
}

void FrameRing::abort_write() {
  std::lock_guard lock(mutex_);
  if (writing_ < 0) return;
  state_[writing_] = State::free;
  writing_ = -1;
}

void FrameRing::close(Status status) {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
    closing_status_ = std::move(status);
  }
  frame_ready_.notify_all();
}

hal::DepthFrame* FrameRing::begin_read() {
  std::unique_lock lock(mutex_);
  frame_ready_.wait(lock, [&] { return fifo_size_ > 0 || closed_; });
  if (fifo_size_ == 0) return nullptr;
  return take_locked(lock);
}

hal::DepthFrame* FrameRing::begin_read_for(int timeout_ms) {
  std::unique_lock lock(mutex_);
  frame_ready_.wait_for(lock, std::chrono::milliseconds(timeout_ms > 0 ? timeout_ms : 0),
                        [&] { return fifo_size_ > 0 || closed_; });
  if (fifo_size_ == 0) return nullptr;
  return take_locked(lock);
}

bool FrameRing::drained() const {
  std::lock_guard lock(mutex_);
  return closed_ && fifo_size_ == 0;
}

bool FrameRing::has_frame() const {
  std::lock_guard lock(mutex_);
  return fifo_size_ > 0;
}

hal::DepthFrame* FrameRing::take_locked(std::unique_lock<std::mutex>& lock) {
  int slot = pop_oldest();
  if (policy_ == Policy::drop_oldest) {
    while (fifo_size_ > 0) {  // behind: the newest frame is the one worth tracking
      state_[slot] = State::free;
      ++dropped_;
      slot = pop_oldest();
    }
  }
  state_[slot] = State::reading;
  reading_ = slot;
  lock.unlock();
  slot_freed_.notify_one();
  return &slots_[slot];
}

void FrameRing::end_read() {
  {
    std::lock_guard lock(mutex_);
    if (reading_ < 0) return;
    state_[reading_] = State::free;
    reading_ = -1;
  }
  slot_freed_.notify_one();
}

void FrameRing::stop() {
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  slot_freed_.notify_all();
}

Status FrameRing::closing_status() const {
  std::lock_guard lock(mutex_);
  return closing_status_;
}

std::uint64_t FrameRing::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

std::uint64_t FrameRing::published() const {
  std::lock_guard lock(mutex_);
  return published_;
}

}  // namespace sf::fw
