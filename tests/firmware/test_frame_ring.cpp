#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/frame_ring.hpp"

namespace sf::fw {
namespace {

const hal::DepthMode kMode{4, 2, 30};

// Writes frames 0..count-1 (index and first pixel both say which), then closes.
void produce(FrameRing& ring, int count, std::chrono::microseconds gap) {
  for (int i = 0; i < count; ++i) {
    hal::DepthFrame* slot = ring.begin_write();
    if (!slot) return;
    slot->index = static_cast<std::uint64_t>(i);
    slot->depth_mm.at(0, 0) = static_cast<std::uint16_t>(i);
    ring.end_write();
    std::this_thread::sleep_for(gap);
  }
  ring.close({StatusCode::end_of_stream, "end"});
}

TEST(FrameRing, LosslessDeliversEveryFrameInOrderToASlowConsumer) {
  FrameRing ring;
  ring.init(3, kMode, FrameRing::Policy::lossless);
  std::thread producer(produce, std::ref(ring), 40, std::chrono::microseconds(0));
  std::vector<std::uint64_t> seen;
  while (hal::DepthFrame* frame = ring.begin_read()) {
    EXPECT_EQ(frame->depth_mm.at(0, 0), frame->index) << "a slot is never torn";
    seen.push_back(frame->index);
    std::this_thread::sleep_for(std::chrono::microseconds(300));
    ring.end_read();
  }
  producer.join();
  ASSERT_EQ(seen.size(), 40u);
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], i);
  EXPECT_EQ(ring.dropped(), 0u);
  EXPECT_EQ(ring.closing_status().code(), StatusCode::end_of_stream);
}

TEST(FrameRing, LiveNeverBlocksTheProducerAndCountsEveryDrop) {
  FrameRing ring;
  ring.init(3, kMode, FrameRing::Policy::drop_oldest);
  // Nobody reads: the producer must still get a slot for every frame.
  for (int i = 0; i < 10; ++i) {
    hal::DepthFrame* slot = ring.begin_write();
    ASSERT_NE(slot, nullptr);
    slot->index = static_cast<std::uint64_t>(i);
    ring.end_write();
  }
  EXPECT_EQ(ring.dropped(), 7u);  // 3 slots hold the last 3 frames
  // The consumer takes the newest and drops the two older ones.
  hal::DepthFrame* newest = ring.begin_read();
  ASSERT_NE(newest, nullptr);
  EXPECT_EQ(newest->index, 9u);
  EXPECT_EQ(ring.dropped(), 9u);
  ring.end_read();
  EXPECT_EQ(ring.published(), 10u);
  EXPECT_EQ(ring.published() - ring.dropped(), 1u) << "every frame is either taken or counted";
}

TEST(FrameRing, LiveConsumerSeesIncreasingFramesAndAccountsForAll) {
  FrameRing ring;
  ring.init(3, kMode, FrameRing::Policy::drop_oldest);
  std::thread producer(produce, std::ref(ring), 200, std::chrono::microseconds(50));
  std::uint64_t taken = 0;
  std::uint64_t last = 0;
  bool first = true;
  while (hal::DepthFrame* frame = ring.begin_read()) {
    EXPECT_TRUE(first || frame->index > last);
    last = frame->index;
    first = false;
    ++taken;
    std::this_thread::sleep_for(std::chrono::microseconds(400));  // slower than the sensor
    ring.end_read();
  }
  producer.join();
  EXPECT_GT(ring.dropped(), 0u);
  EXPECT_EQ(taken + ring.dropped(), 200u);
}

TEST(FrameRing, StopReleasesAProducerWaitingForASlot) {
  FrameRing ring;
  ring.init(2, kMode, FrameRing::Policy::lossless);
  std::atomic<bool> released{false};
  std::thread producer([&] {
    while (ring.begin_write() != nullptr) ring.end_write();
    released = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(released.load()) << "two slots filled, nobody reading: the producer waits";
  ring.stop();
  producer.join();
  EXPECT_TRUE(released.load());
}

TEST(FrameRing, FramesBeforeAnErrorAreDeliveredThenTheErrorIsKept) {
  FrameRing ring;
  ring.init(4, kMode, FrameRing::Policy::lossless);
  for (int i = 0; i < 2; ++i) {
    ring.begin_write()->index = static_cast<std::uint64_t>(i);
    ring.end_write();
  }
  ring.begin_write();
  ring.abort_write();  // the third read failed
  ring.close({StatusCode::corrupt_data, "frame 2: bad PNG"});
  int delivered = 0;
  while (hal::DepthFrame* frame = ring.begin_read()) {
    EXPECT_EQ(frame->index, static_cast<std::uint64_t>(delivered));
    ++delivered;
    ring.end_read();
  }
  EXPECT_EQ(delivered, 2);
  EXPECT_EQ(ring.closing_status().code(), StatusCode::corrupt_data);
  EXPECT_EQ(ring.closing_status().message(), "frame 2: bad PNG");
}

}  // namespace
}  // namespace sf::fw
