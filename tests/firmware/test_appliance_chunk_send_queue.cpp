// The I/O thread's queue of chunks to send stays bounded however many RESENDs arrive: duplicates
// are dropped, overlapping or touching runs merged, and a new run past capacity dropped, each
// counted.
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/appliance/chunk_send_queue.hpp"

namespace sf::fw::app {
namespace {

std::shared_ptr<const MeshFile> file_with(std::int64_t mesh_id, int chunks) {
  auto file = std::make_shared<MeshFile>();
  file->mesh_id = mesh_id;
  file->chunks.resize(static_cast<std::size_t>(chunks));
  for (int i = 0; i < chunks; ++i) {
    file->chunks[static_cast<std::size_t>(i)].mesh_id = mesh_id;
    file->chunks[static_cast<std::size_t>(i)].index = i;
  }
  return file;
}

// Publishes everything queued; the (mesh, index) pairs in order.
std::vector<std::pair<std::int64_t, std::int32_t>> drain(ChunkSendQueue& queue) {
  std::vector<std::pair<std::int64_t, std::int32_t>> out;
  while (const scanforge::mesh_chunk_t* chunk = queue.front()) {
    out.emplace_back(chunk->mesh_id, chunk->index);
    queue.pop_chunk();
  }
  return out;
}

TEST(ChunkSendQueue, SendsRunsInOrder) {
  ChunkSendQueue queue;
  const auto a = file_with(1, 3), b = file_with(2, 2);
  EXPECT_EQ(queue.add(a, 0, 2), ChunkSendQueue::Added::queued);
  EXPECT_EQ(queue.add(b, 0, 99), ChunkSendQueue::Added::queued);  // clamped to the last chunk
  EXPECT_EQ(drain(queue), (std::vector<std::pair<std::int64_t, std::int32_t>>{{1, 0}, {1, 1}, {1, 2}, {2, 0}, {2, 1}}));
  EXPECT_TRUE(queue.empty());
}

TEST(ChunkSendQueue, ARepeatedResendIsDroppedAsADuplicate) {
  ChunkSendQueue queue;
  const auto file = file_with(7, 100);
  ASSERT_EQ(queue.add(file, 10, 19), ChunkSendQueue::Added::queued);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(queue.add(file, 12, 15), ChunkSendQueue::Added::duplicate);
  EXPECT_EQ(queue.runs(), 1u);
  EXPECT_EQ(queue.duplicates(), 1000u);
  EXPECT_EQ(drain(queue).size(), 10u);
}

TEST(ChunkSendQueue, OverlappingAndTouchingRunsMerge) {
  ChunkSendQueue queue;
  const auto file = file_with(7, 100);
  ASSERT_EQ(queue.add(file, 10, 19), ChunkSendQueue::Added::queued);
  EXPECT_EQ(queue.add(file, 15, 25), ChunkSendQueue::Added::merged);
  EXPECT_EQ(queue.add(file, 26, 30), ChunkSendQueue::Added::merged);  // touches
  EXPECT_EQ(queue.add(file, 5, 9), ChunkSendQueue::Added::merged);
  EXPECT_EQ(queue.add(file, 40, 41), ChunkSendQueue::Added::queued);  // a gap: its own run
  EXPECT_EQ(queue.runs(), 2u);
  EXPECT_EQ(queue.merged(), 3u);
  const auto sent = drain(queue);
  ASSERT_EQ(sent.size(), 28u);  // 5..30 and 40..41, each chunk once
  EXPECT_EQ(sent.front().second, 5);
  EXPECT_EQ(sent[25].second, 30);
  EXPECT_EQ(sent.back().second, 41);
}

TEST(ChunkSendQueue, ANewRunPastCapacityIsDroppedAndCounted) {
  ChunkSendQueue queue;
  const auto file = file_with(3, 1000);
  for (std::size_t i = 0; i < ChunkSendQueue::kCapacity; ++i)
    ASSERT_EQ(queue.add(file, static_cast<std::int32_t>(i * 10), static_cast<std::int32_t>(i * 10)),
              ChunkSendQueue::Added::queued);
  EXPECT_TRUE(queue.full());
  for (int i = 0; i < 500; ++i) EXPECT_EQ(queue.add(file, 900, 900), ChunkSendQueue::Added::dropped);
  EXPECT_EQ(queue.dropped(), 500u);
  EXPECT_EQ(queue.runs(), ChunkSendQueue::kCapacity);
  // A request inside a queued run still counts as a duplicate, not a drop, when full.
  EXPECT_EQ(queue.add(file, 20, 20), ChunkSendQueue::Added::duplicate);
  EXPECT_EQ(drain(queue).size(), ChunkSendQueue::kCapacity);
  EXPECT_EQ(queue.add(file, 900, 900), ChunkSendQueue::Added::queued);  // room again
}

TEST(ChunkSendQueue, ARunForChunksAlreadySentIsSentAgain) {
  ChunkSendQueue queue;
  const auto file = file_with(5, 10);
  ASSERT_EQ(queue.add(file, 0, 9), ChunkSendQueue::Added::queued);
  for (int i = 0; i < 5; ++i) queue.pop_chunk();                    // 0..4 sent
  EXPECT_EQ(queue.add(file, 2, 4), ChunkSendQueue::Added::merged);  // lost on the way: again
  EXPECT_EQ(drain(queue).size(), 8u);                               // 2..9
}

}  // namespace
}  // namespace sf::fw::app
