// Unplug, replug and corrupt frames, through ReconnectingSensor on a ManualClock (waits jump
// straight to their deadline), with the flaky test source and with a fake device that restarts
// its frame numbers and forgets its mode when reopened.
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hal/reconnecting_sensor.hpp"
#include "hal/sim/depth_sensor_flaky.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"

namespace sf::hal {
namespace {

using sim::FlakyDepthSensor;

std::unique_ptr<FlakyDepthSensor> make_flaky(const std::string& uri, Clock& clock) {
  sim::FlakyOptions options;
  std::string inner_uri;
  EXPECT_TRUE(sim::parse_flaky_uri(uri, options, inner_uri));
  auto inner = std::make_unique<synthetic::SyntheticDepthSensor>();
  EXPECT_TRUE(inner->open(inner_uri));
  auto flaky = std::make_unique<FlakyDepthSensor>(std::move(inner), clock);
  EXPECT_TRUE(flaky->open(uri));
  return flaky;
}

TEST(ReconnectingSensor, UnplugMidStreamKeepsEveryFrameAndCountsTheReconnect) {
  ManualClock clock;
  const std::string uri = "flaky:disconnect_at=10&return_after_ms=300@synthetic:tabletop?frames=25&noise=off";
  ReconnectingSensor sensor(make_flaky(uri, clock), uri, {}, clock);
  std::vector<std::string> told;
  sensor.set_listener([&](const Status& s) { told.push_back(s.message()); });
  ASSERT_TRUE(sensor.start());

  DepthFrame slot;
  slot.allocate(sensor.mode());
  std::vector<std::uint64_t> indices;
  for (;;) {
    const Status s = sensor.read(slot);
    if (s.code() == StatusCode::end_of_stream) break;
    ASSERT_TRUE(s) << s.message();
    indices.push_back(slot.index);
  }
  ASSERT_EQ(indices.size(), 25u);
  for (std::size_t i = 0; i < indices.size(); ++i) EXPECT_EQ(indices[i], i);
  EXPECT_EQ(sensor.counters().reconnects, 1u);
  EXPECT_GE(clock.now_ms(), 300);
  EXPECT_TRUE(sensor.connected());
  // Unplugged, one failed attempt at 100 ms (not back yet), back at the 300 ms attempt.
  ASSERT_EQ(told.size(), 3u);
  EXPECT_NE(told[0].find("disconnected (flaky: device unplugged at frame 10)"), std::string::npos) << told[0];
  EXPECT_NE(told[1].find("attempt 1 failed (flaky: no device (unplugged)); next in 200 ms"), std::string::npos)
      << told[1];
  EXPECT_NE(told[2].find("reconnected after 300 ms (reconnect 1, 2 attempts)"), std::string::npos) << told[2];
}

TEST(ReconnectingSensor, TimedReadWhileUnpluggedSaysSoAndResumesWhenBack) {
  ManualClock clock;
  const std::string uri = "flaky:disconnect_at=2@synthetic:tabletop?frames=10&noise=off";
  auto flaky_owned = make_flaky(uri, clock);
  FlakyDepthSensor* flaky = flaky_owned.get();
  ReconnectingSensor sensor(std::move(flaky_owned), uri, {50, 400, 0}, clock);
  ASSERT_TRUE(sensor.start());
  DepthFrame slot;
  slot.allocate(sensor.mode());
  ASSERT_TRUE(sensor.read_for(slot, 100));
  ASSERT_TRUE(sensor.read_for(slot, 100));

  const Status waiting = sensor.read_for(slot, 100);
  EXPECT_EQ(waiting.code(), StatusCode::disconnected);
  EXPECT_EQ(clock.now_ms(), 100);
  EXPECT_FALSE(sensor.connected());
  EXPECT_EQ(waiting.message(),
            "source 'flaky:disconnect_at=2@synthetic:tabletop?frames=10&noise=off' disconnected 50 ms ago; attempt 1 "
            "failed (flaky: no device (unplugged)); next in 100 ms");
  EXPECT_EQ(sensor.waiting_status().code(), StatusCode::disconnected);
  // Back-off doubles up to its cap: attempts at 50, 150, 350, 750, 1150, ...
  EXPECT_EQ(sensor.read_for(slot, 1000).code(), StatusCode::disconnected);
  EXPECT_NE(sensor.waiting_status().message().find("next in 400 ms"), std::string::npos);

  flaky->plug();
  ASSERT_TRUE(sensor.read_for(slot, 1000));
  EXPECT_EQ(slot.index, 2u);
  EXPECT_EQ(sensor.counters().reconnects, 1u);
  EXPECT_TRUE(sensor.waiting_status().is_ok());
}

TEST(ReconnectingSensor, GivesUpAfterTheConfiguredTime) {
  ManualClock clock;
  const std::string uri = "flaky:disconnect_at=0@synthetic:tabletop?frames=5";
  ReconnectingSensor sensor(make_flaky(uri, clock), uri, {100, 2000, 1000}, clock);
  ASSERT_TRUE(sensor.start());
  DepthFrame slot;
  slot.allocate(sensor.mode());
  const Status s = sensor.read(slot);
  EXPECT_EQ(s.code(), StatusCode::disconnected);
  EXPECT_EQ(clock.now_ms(), 1000);
  EXPECT_NE(s.message().find("still disconnected after 1000 ms and 3 attempts; giving up"), std::string::npos)
      << s.message();
}

TEST(ReconnectingSensor, CorruptFrameIsDroppedAndCounted) {
  ManualClock clock;
  const std::string uri = "flaky:corrupt_at=3@synthetic:tabletop?frames=8&noise=off";
  ReconnectingSensor sensor(make_flaky(uri, clock), uri, {}, clock);
  ASSERT_TRUE(sensor.start());
  DepthFrame slot;
  slot.allocate(sensor.mode());
  std::vector<std::uint64_t> indices;
  while (sensor.read(slot)) indices.push_back(slot.index);
  EXPECT_EQ(indices, (std::vector<std::uint64_t>{0, 1, 2, 4, 5, 6, 7}));
  EXPECT_EQ(sensor.counters().corrupt_dropped, 1u);
  EXPECT_EQ(sensor.counters().reconnects, 0u);
}

// A device that forgets everything when reopened: frame numbers restart at 0, the mode is reset,
// and every other frame can be made corrupt.
class FakeDevice final : public DepthSensor {
 public:
  static constexpr DepthMode kSmall{8, 6, 30};
  static constexpr DepthMode kLarge{16, 12, 30};
  bool plugged = true;
  bool all_corrupt = false;
  int opens = 0;
  int starts = 0;
  DepthMode selected = kLarge;
  std::uint64_t next = 0;
  bool started = false;

  Status enumerate(std::vector<SensorInfo>& out) override {
    out.clear();
    return Status::ok();
  }
  Status open(std::string_view) override {
    if (!plugged) return {StatusCode::not_found, "fake: no device"};
    ++opens;
    selected = kLarge;
    next = 0;
    started = false;
    return Status::ok();
  }
  Status list_modes(std::vector<DepthMode>& out) const override {
    out = {kSmall, kLarge};
    return Status::ok();
  }
  Status select_mode(const DepthMode& mode) override {
    selected = mode;
    return Status::ok();
  }
  DepthMode mode() const override { return selected; }
  Status start() override {
    ++starts;
    started = true;
    return Status::ok();
  }
  Status stop() override {
    started = false;
    return Status::ok();
  }
  Status read(DepthFrame& slot) override {
    if (!plugged) return {StatusCode::disconnected, "fake: unplugged"};
    if (!started) return {StatusCode::not_started, "fake: not started"};
    if (all_corrupt) return {StatusCode::corrupt_data, "fake: bad frame"};
    slot.index = next++;
    return Status::ok();
  }
  Status intrinsics(pipe::Intrinsics&) const override { return Status::ok(); }
};

TEST(ReconnectingSensor, ReconnectRestoresModeAndKeepsIndicesRising) {
  ManualClock clock;
  auto owned = std::make_unique<FakeDevice>();
  FakeDevice* device = owned.get();
  ASSERT_TRUE(device->open("fake:"));
  ReconnectingSensor sensor(std::move(owned), "fake:", {}, clock);
  ASSERT_TRUE(sensor.select_mode(FakeDevice::kSmall));
  ASSERT_TRUE(sensor.start());
  DepthFrame slot;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(sensor.read(slot));
  EXPECT_EQ(slot.index, 4u);

  device->plugged = false;
  EXPECT_EQ(sensor.read_for(slot, 10).code(), StatusCode::disconnected);
  device->plugged = true;
  ASSERT_TRUE(sensor.read(slot));
  EXPECT_EQ(device->opens, 2);
  EXPECT_EQ(device->starts, 2);
  EXPECT_EQ(device->selected, FakeDevice::kSmall);
  EXPECT_EQ(slot.index, 5u);  // the device said 0
  ASSERT_TRUE(sensor.read(slot));
  EXPECT_EQ(slot.index, 6u);
}

TEST(ReconnectingSensor, EndlessCorruptFramesEndInAnError) {
  ManualClock clock;
  auto owned = std::make_unique<FakeDevice>();
  owned->all_corrupt = true;
  ReconnectingSensor sensor(std::move(owned), "fake:", {}, clock);
  ASSERT_TRUE(sensor.start());
  DepthFrame slot;
  const Status s = sensor.read(slot);
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  EXPECT_EQ(s.message(), "source 'fake:': 90 corrupt frames in a row (last: fake: bad frame)");
  EXPECT_EQ(sensor.counters().corrupt_dropped, 90u);
}

TEST(ReconnectPolicy, OutOfRangeFieldsAreNamed) {
  EXPECT_TRUE(validate(ReconnectPolicy{}));
  EXPECT_EQ(validate(ReconnectPolicy{0, 100, 0}).message(),
            "reconnect: initial_backoff_ms = 0 is out of range [1, 60000]");
  EXPECT_EQ(validate(ReconnectPolicy{100, 50, 0}).message(),
            "reconnect: max_backoff_ms = 50 is out of range [initial_backoff_ms, 600000]");
}

TEST(FlakyUri, SplitsOptionsFromTheInnerUri) {
  sim::FlakyOptions options;
  std::string inner;
  ASSERT_TRUE(
      sim::parse_flaky_uri("flaky:disconnect_at=20&return_after_ms=300@synthetic:tabletop?frames=60", options, inner));
  EXPECT_EQ(inner, "synthetic:tabletop?frames=60");
  EXPECT_EQ(options.disconnect_at, 20u);
  EXPECT_EQ(options.return_after_ms, 300);
  EXPECT_FALSE(options.corrupt_at);
  ASSERT_TRUE(sim::parse_flaky_uri("flaky:@tum:/data/x", options, inner));
  EXPECT_EQ(inner, "tum:/data/x");
  EXPECT_FALSE(options.disconnect_at);
}

TEST(FlakyUri, ErrorsNameTheKeyOrValue) {
  const std::pair<const char*, const char*> cases[] = {
      {"flaky:synthetic:tabletop", "flaky: URI 'flaky:synthetic:tabletop' has no '@INNER_URI'"},
      {"flaky:disconnect_at=x@synthetic:tabletop", "flaky: bad value 'x' for 'disconnect_at'"},
      {"flaky:unplug=1@synthetic:tabletop", "flaky: unknown key 'unplug'"},
      {"flaky:corrupt_at=1&corrupt_at=2@synthetic:tabletop", "flaky: key 'corrupt_at' given twice"},
      {"flaky:disconnect_at=1@", "flaky: URI 'flaky:disconnect_at=1@' has an empty inner URI"},
      {"flaky:@flaky:@synthetic:tabletop", "flaky: inner URI 'flaky:@synthetic:tabletop' is flaky: itself"},
  };
  for (const auto& [uri, message] : cases) {
    sim::FlakyOptions options;
    std::string inner = "kept";
    const Status s = sim::parse_flaky_uri(uri, options, inner);
    ASSERT_FALSE(s) << uri;
    EXPECT_EQ(s.code(), StatusCode::invalid_argument);
    EXPECT_EQ(s.message().rfind(message, 0), 0u) << s.message();
    EXPECT_EQ(inner, "kept");
  }
}

}  // namespace
}  // namespace sf::hal
