// The hand-over between libfreenect's USB thread and read(): three buffers, no waiting on the
// producer's side, the newest frame for a slow reader, lossless hand-over for replays, and the
// 32-bit device clock unwrapped.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "hal/freenect/frame_exchange.hpp"

namespace sf::hal::freenect {
namespace {

using Clock = std::chrono::steady_clock;

void publish_value(FrameExchange& x, std::uint16_t value, std::uint32_t ticks, bool suspect = false) {
  std::uint16_t* p = x.back();
  for (std::size_t i = 0; i < x.pixels(); ++i) p[i] = value;
  x.publish(ticks, suspect);
}

TEST(FreenectExchange, TakeTimesOutWhenNoFrameCame) {
  FrameExchange x;
  x.init(16);
  const RawFrame* frame = nullptr;
  const auto t0 = Clock::now();
  const Status status = x.take(50, frame);
  const auto waited = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count();
  EXPECT_EQ(status.code(), StatusCode::timeout);
  EXPECT_EQ(frame, nullptr);
  EXPECT_GE(waited, 45);
  EXPECT_LT(waited, 1000);
}

TEST(FreenectExchange, PublishedFrameIsTakenWithItsClock) {
  FrameExchange x;
  x.init(16);
  publish_value(x, 700, 123456, true);
  const RawFrame* frame = nullptr;
  ASSERT_TRUE(x.take(0, frame).is_ok());
  EXPECT_EQ(frame->pixels[0], 700);
  EXPECT_EQ(frame->pixels[15], 700);
  EXPECT_EQ(frame->device_ticks, 123456u);
  EXPECT_EQ(frame->unwrapped_ticks, 123456u);
  EXPECT_TRUE(frame->suspect);
  // Taken once: the next take has nothing new.
  EXPECT_EQ(x.take(0, frame).code(), StatusCode::timeout);
}

TEST(FreenectExchange, SlowReaderGetsNewestAndMissedFramesAreCounted) {
  FrameExchange x;
  x.init(16);
  for (std::uint16_t v = 1; v <= 5; ++v) publish_value(x, v, v * 1000u);
  const RawFrame* frame = nullptr;
  ASSERT_TRUE(x.take(0, frame).is_ok());
  EXPECT_EQ(frame->pixels[0], 5);
  EXPECT_EQ(x.overwritten(), 4u);
  // The reader's buffer is never written while it holds it.
  publish_value(x, 6, 6000);
  publish_value(x, 7, 7000);
  EXPECT_EQ(frame->pixels[0], 5);
}

TEST(FreenectExchange, ClockWrapsAreCounted) {
  FrameExchange x;
  x.init(4);
  const RawFrame* frame = nullptr;
  publish_value(x, 1, 0xFFFF0000u);
  ASSERT_TRUE(x.take(0, frame).is_ok());
  EXPECT_EQ(frame->unwrapped_ticks, 0xFFFF0000ull);
  publish_value(x, 2, 0x00010000u);  // 2 ms later at 60 MHz, past the wrap
  ASSERT_TRUE(x.take(0, frame).is_ok());
  EXPECT_EQ(frame->device_ticks, 0x00010000u);
  EXPECT_EQ(frame->unwrapped_ticks, 0x100010000ull);
  publish_value(x, 3, 0x0000F000u);  // a small step back is a glitch, not 71 s
  ASSERT_TRUE(x.take(0, frame).is_ok());
  EXPECT_EQ(frame->unwrapped_ticks, 0x10000F000ull);
}

TEST(FreenectExchange, FramesBeforeFinishAreDeliveredFirst) {
  FrameExchange x;
  x.init(4);
  publish_value(x, 9, 1);
  x.finish({StatusCode::end_of_stream, "freenect: end of the fakenect dump"});
  const RawFrame* frame = nullptr;
  ASSERT_TRUE(x.take(0, frame).is_ok());
  EXPECT_EQ(frame->pixels[0], 9);
  EXPECT_EQ(x.take(1000, frame).code(), StatusCode::end_of_stream);
  EXPECT_EQ(x.take(0, frame).code(), StatusCode::end_of_stream);
}

TEST(FreenectExchange, ReaderWakesWhenAnotherThreadPublishes) {
  FrameExchange x;
  x.init(64);
  std::thread producer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    publish_value(x, 42, 7);
  });
  const RawFrame* frame = nullptr;
  const Status status = x.take(5000, frame);
  producer.join();
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(frame->pixels[63], 42);
}

TEST(FreenectExchange, LosslessProducerLosesNoFrameToSlowReader) {
  constexpr int kFrames = 40;
  FrameExchange x;
  x.init(1024);
  std::thread producer([&] {
    for (int i = 0; i < kFrames; ++i) {
      publish_value(x, static_cast<std::uint16_t>(i), static_cast<std::uint32_t>(i));
      while (!x.wait_taken(100)) {}
    }
    x.finish({StatusCode::end_of_stream, "end"});
  });
  std::vector<int> seen;
  for (;;) {
    const RawFrame* frame = nullptr;
    const Status status = x.take(5000, frame);
    if (status.code() == StatusCode::end_of_stream) break;
    ASSERT_TRUE(status.is_ok()) << status.message();
    seen.push_back(frame->pixels[1023]);
    if (seen.size() % 8 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  producer.join();
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i);
  EXPECT_EQ(x.overwritten(), 0u);
}

TEST(FreenectExchange, LiveProducerNeverWaitsForReader) {
  FrameExchange x;
  x.init(307200);
  const auto t0 = Clock::now();
  for (int i = 0; i < 100; ++i) publish_value(x, static_cast<std::uint16_t>(i), static_cast<std::uint32_t>(i));
  const auto took = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count();
  EXPECT_LT(took, 2000);  // 100 frames with no reader at all: nothing blocks
  EXPECT_EQ(x.overwritten(), 99u);
}

}  // namespace
}  // namespace sf::hal::freenect
