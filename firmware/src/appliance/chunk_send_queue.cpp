#include "firmware/appliance/chunk_send_queue.hpp"

#include <algorithm>
#include <utility>

namespace sf::fw::app {

ChunkSendQueue::Added ChunkSendQueue::add(std::shared_ptr<const MeshFile> file, std::int32_t first, std::int32_t last) {
  last = std::min(last, static_cast<std::int32_t>(file->chunks.size()) - 1);
  first = std::max(first, 0);
  if (first > last) {
    ++duplicates_;
    return Added::duplicate;
  }
  for (std::size_t i = 0; i < size_; ++i) {
    Run& run = at(i);
    if (run.file->mesh_id != file->mesh_id) continue;
    if (first >= run.next && last <= run.last) {
      ++duplicates_;
      return Added::duplicate;
    }
    if (first <= run.last + 1 && last + 1 >= run.next) {  // overlaps or touches: one run
      run.next = std::min(run.next, first);
      run.last = std::max(run.last, last);
      ++merged_;
      return Added::merged;
    }
  }
  if (full()) {
    ++dropped_;
    return Added::dropped;
  }
  runs_[(head_ + size_) % kCapacity] = {std::move(file), first, last};
  ++size_;
  return Added::queued;
}

const scanforge::mesh_chunk_t* ChunkSendQueue::front() const {
  if (size_ == 0) return nullptr;
  const Run& run = runs_[head_];
  return &run.file->chunks[static_cast<std::size_t>(run.next)];
}

void ChunkSendQueue::pop_chunk() {
  if (size_ == 0) return;
  Run& run = runs_[head_];
  if (++run.next <= run.last) return;
  run.file.reset();
  head_ = (head_ + 1) % kCapacity;
  --size_;
}

}  // namespace sf::fw::app
