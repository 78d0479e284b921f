// The appliance waits out what a kiosk must survive without a restart loop: a sensor missing at
// boot (ERROR, retried every few seconds and at RESET), and the SCANNING LED says when tracking
// is lost or the sensor is away.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/appliance_harness.hpp"
#include "firmware/private_mounts.hpp"

namespace sf::fw::app {
namespace {

namespace fs = std::filesystem;
using sf::testing::ApplianceHarness;
using sf::testing::clip_config;

class ApplianceRecovery : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = sf::testing::fresh_test_dir("scanforge-recovery-"); }
  void TearDown() override { fs::remove_all(dir_); }
  // The clip appears at dir_/clip, as a camera that is plugged in.
  void plug_in_sensor() {
    fs::create_directory_symlink(std::string(SF_SOURCE_DIR) + "/data/tum_fr1_rpy_clip", dir_ / "clip");
  }
  ApplianceConfig config_without_sensor() {
    ApplianceConfig config = clip_config((dir_ / "scans").string());
    config.sensor.uri = "tum:" + (dir_ / "clip").string();
    return config;
  }
  fs::path dir_;
};

bool error_led_was_lit(hal::sim::LedsSim& leds) {
  for (const auto& change : leds.changes())
    if (change.led == hal::Led::error && change.state.mode == hal::LedMode::on) return true;
  return false;
}

TEST_F(ApplianceRecovery, BootWithoutSensorWaitsInErrorAndRetriesUntilItOpens) {
  ApplianceHarness h(config_without_sensor());
  std::string error;
  ASSERT_TRUE(h.start(error, {}, true)) << error;
  ASSERT_TRUE(h.wait_state(State::error, 5000)) << "no ERROR without a sensor";
  const auto in_error = std::chrono::steady_clock::now();
  const std::string why = ApplianceHarness::last_error(h.last_status());
  EXPECT_NE(why.find("sensor: "), std::string::npos) << why;
  EXPECT_NE(why.find("retrying every"), std::string::npos) << why;
  EXPECT_NE(why.find((dir_ / "clip").string()), std::string::npos) << "the reason does not name the source: " << why;
  // Status goes on while it waits (20 Hz here).
  const std::size_t before = h.statuses().size();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_GE(h.statuses().size(), before + 5) << "status stopped while the sensor was missing";
  EXPECT_EQ(h.last_status().state, static_cast<int>(State::error));
  plug_in_sensor();
  ASSERT_TRUE(h.wait_state(State::idle, 3 * static_cast<int>(Appliance::kSensorRetryMs)))
      << "the retry never opened the sensor";
  const auto waited_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - in_error).count();
  EXPECT_GE(waited_ms, Appliance::kSensorRetryMs - 500) << "idle before the first retry was due";
  EXPECT_EQ(ApplianceHarness::last_error(h.last_status()), "") << "the error was not cleared";
  // And it scans as if it had booted with the sensor.
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_frames(20));
  h.press(hal::Button::start_stop);
  EXPECT_EQ(h.join(), 0);
  EXPECT_EQ(h.last_status().scans_exported, 1);
  EXPECT_EQ(h.states(), (std::vector<State>{State::boot, State::error, State::idle, State::scanning, State::finalizing,
                                            State::exporting, State::idle}));
  EXPECT_TRUE(error_led_was_lit(h.leds())) << "the ERROR LED was never lit";
  EXPECT_EQ(h.leds().state(hal::Led::error).mode, hal::LedMode::off);
}

TEST_F(ApplianceRecovery, ResetRetriesTheMissingSensorAtOnce) {
  ApplianceHarness h(config_without_sensor());
  std::string error;
  ASSERT_TRUE(h.start(error, {}, true)) << error;
  ASSERT_TRUE(h.wait_state(State::error, 5000));
  h.press(hal::Button::reset, 50);  // still missing: RESET does not clear the error
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(h.last_status().state, static_cast<int>(State::error));
  EXPECT_NE(ApplianceHarness::last_error(h.last_status()).find("sensor: "), std::string::npos);
  plug_in_sensor();
  const auto pressed = std::chrono::steady_clock::now();
  h.press(hal::Button::reset, 50);
  ASSERT_TRUE(h.wait_state(State::idle, 5000));
  const auto took_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - pressed).count();
  // Well inside the retry period (the first retry is due kSensorRetryMs after boot, later than this).
  EXPECT_LT(took_ms, 1000) << "RESET did not retry at once";
  EXPECT_EQ(h.join(), 0);
}

TEST_F(ApplianceRecovery, ScanningLedBlinksFastWhileTrackingIsLostAndSlowWhilePaused) {
  ApplianceConfig config = clip_config((dir_ / "scans").string());
  // Every frame fails the inlier test, so tracking is lost from the second frame on; the
  // sensor leaves at frame 25 and is back after 600 ms.
  config.pipeline.icp.min_inlier_fraction = 1.01f;
  config.sensor.uri = "flaky:disconnect_at=25&return_after_ms=600@" + sf::testing::clip_uri();
  ApplianceHarness h(config);
  std::string error;
  ASSERT_TRUE(h.start(error)) << error;
  ASSERT_TRUE(h.wait_state(State::idle));
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_state(State::lost_tracking, 10000)) << "tracking was never lost";
  ASSERT_TRUE(h.wait_state(State::paused, 10000)) << "the unplug did not pause the scan";
  ASSERT_TRUE(h.wait_state(State::lost_tracking, 10000)) << "the scan did not resume";
  h.press(hal::Button::start_stop);
  EXPECT_EQ(h.join(), 0);
  // The SCANNING LED's modes, each change once, leaving out the moments it is lit (a frame
  // that tracks after all, the one frame after the resume) after the first: lit at START, fast
  // blink (lost), slow blink (paused), fast again (lost after the resume), off after STOP.
  using M = hal::LedMode;
  using Mode = std::pair<M, int>;
  std::vector<Mode> modes;
  for (const auto& change : h.leds().changes()) {
    if (change.led != hal::Led::scanning) continue;
    const Mode mode{change.state.mode, change.state.mode == M::blink ? change.state.period_ms : 0};
    if (!modes.empty() && mode.first == M::on) continue;
    if (modes.empty() || modes.back() != mode) modes.push_back(mode);
  }
  // On a loaded machine the clip can run out before STOP lands: its end pauses the scan too.
  if (modes.size() == 6 && modes[4] == Mode{M::blink, 1000}) modes.erase(modes.begin() + 4);
  EXPECT_EQ(modes, (std::vector<Mode>{{M::on, 0}, {M::blink, 250}, {M::blink, 1000}, {M::blink, 250}, {M::off, 0}}));
  // A 250 ms blink is lit half the period and dark the other half.
  hal::sim::LedsSim leds;
  ASSERT_TRUE(leds.blink(hal::Led::scanning, 250));
  const std::int64_t t0 = hal::SteadyClock::instance().now_ms();
  std::set<bool> phases;
  for (std::int64_t t = 0; t < 250; t += 25) phases.insert(leds.lit(hal::Led::scanning, t0 + t));
  EXPECT_EQ(phases.size(), 2u) << "a 250 ms blink is not both lit and dark within one period";
}

}  // namespace
}  // namespace sf::fw::app
