// The Appliance's documented answers to faults: an export directory that is full or read-only
// (in a private mount namespace, as `unshare -rm` makes one), a sensor that is unplugged
// mid-scan and comes back, and remote commands that are unsigned or replayed.
#include <sched.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bus/command_auth.hpp"
#include "firmware/appliance_harness.hpp"
#include "firmware/private_mounts.hpp"

namespace sf::fw::app {
namespace {

namespace fs = std::filesystem;
using sf::testing::ApplianceHarness;
using sf::testing::Checks;
using sf::testing::clip_config;
using sf::testing::expect_clean;
using sf::testing::in_private_mounts;

class ApplianceFaults : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = sf::testing::fresh_test_dir("scanforge-faults-"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// Boots, START, 30 frames, STOP, and waits for the error a failing export leaves.
bool scan_until_the_export_fails(ApplianceHarness& h, Checks& c) {
  std::string error;
  if (!c.check(h.start(error), "start: " + error)) return false;
  if (!c.check(h.wait_state(State::idle), "never idle")) return false;
  h.press(hal::Button::start_stop);
  c.check(h.wait_frames(30), "no 30 frames");
  h.press(hal::Button::start_stop);
  return c.check(h.wait_state(State::error), "no error state after the export failed");
}

// START, a scan, STOP; the export fails; `repair` fixes the directory; EXPORT writes the scan.
std::string export_fails_then_retry_succeeds(const fs::path& exports, const std::string& expected_error,
                                             const std::function<std::string()>& repair) {
  Checks c;
  ApplianceHarness h(clip_config(exports.string()));
  if (!scan_until_the_export_fails(h, c)) return c.failures;
  const scanforge::status_t failed = h.last_status();
  c.check(failed.export_pending == 1, "export_pending is not 1 in error");
  const std::string why = ApplianceHarness::last_error(failed);
  c.check(why.find(expected_error) != std::string::npos, "last_error '" + why + "' lacks '" + expected_error + "'");
  c.check(why.find("EXPORT retries") != std::string::npos, "last_error '" + why + "' does not say EXPORT retries");
  c.check(failed.scans_exported == 0, "scans_exported is not 0 after the failure");
  c.check(h.chunks() == 0, "chunks were sent for a scan that was not written");
  const std::string repaired = repair();
  if (!c.check(repaired.empty(), "repair: " + repaired)) return c.failures;
  h.press(hal::Button::export_mesh);
  c.check(h.wait_state(State::idle), "not idle after the retry");
  c.check(h.join() == 0, "exit code not 0");
  const scanforge::status_t done = h.last_status();
  c.check(done.export_pending == 0, "export_pending still 1 after the retry");
  c.check(done.scans_exported == 1, "scans_exported is not 1 after the retry");
  c.check(h.leds().state(hal::Led::error).mode == hal::LedMode::off, "ERROR LED still lit");
  bool error_led_lit = false;
  for (const auto& change : h.leds().changes())
    error_led_lit = error_led_lit || (change.led == hal::Led::error && change.state.mode == hal::LedMode::on);
  c.check(error_led_lit, "the ERROR LED was never lit");
  int written = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(exports, ec))
    written += entry.path().extension() == ".ply" || entry.path().extension() == ".stl";
  c.check(written == 2, "expected 2 files after the retry, found " + std::to_string(written));
  c.check(h.files().size() == 2, "the retried files were not sent over LCM");
  const auto states = h.states();
  const std::vector<State> expected{State::boot,      State::idle,  State::scanning,  State::finalizing,
                                    State::exporting, State::error, State::exporting, State::idle};
  c.check(states == expected, "unexpected state sequence");
  return c.failures;
}

TEST_F(ApplianceFaults, FullDiskHoldsTheScanAndExportRetries) {
  const fs::path exports = dir_ / "scans";
  const std::string result = in_private_mounts([&]() -> std::string {
    if (mount("tmpfs", exports.c_str(), "tmpfs", 0, "size=256k") != 0)
      return std::string("SKIP: cannot mount a tmpfs: ") + std::strerror(errno);
    {  // fill it
      std::ofstream filler(exports / "filler", std::ios::binary);
      const std::string block(4096, 'x');
      for (int i = 0; i < 1024 && filler; ++i) filler << block;
    }
    return export_fails_then_retry_succeeds(exports, "No space left on device", [&] {
      std::error_code ec;
      fs::remove(exports / "filler", ec);
      // The clip's mesh needs a few MB: make room by remounting larger.
      if (mount("tmpfs", exports.c_str(), "tmpfs", MS_REMOUNT, "size=64m") != 0)
        return std::string("remount: ") + std::strerror(errno);
      return std::string();
    });
  });
  expect_clean(result);
}

TEST_F(ApplianceFaults, ReadOnlyDirectoryHoldsTheScanAndExportRetries) {
  const fs::path exports = dir_ / "scans";
  const std::string result = in_private_mounts([&]() -> std::string {
    // Root ignores file modes: only a read-only mount stops its writes.
    if (mount(exports.c_str(), exports.c_str(), nullptr, MS_BIND, nullptr) != 0 ||
        mount(nullptr, exports.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr) != 0)
      return std::string("SKIP: cannot bind-mount read-only: ") + std::strerror(errno);
    return export_fails_then_retry_succeeds(exports, "Read-only file system", [&] {
      if (mount(nullptr, exports.c_str(), nullptr, MS_REMOUNT | MS_BIND, nullptr) != 0)
        return std::string("remount rw: ") + std::strerror(errno);
      return std::string();
    });
  });
  expect_clean(result);
}

// A full tmpfs holds the scan (error, export_pending); then, repaired or not, SIGTERM: the
// appliance tries the write once more before it exits, 0 when it was written, else 1.
std::string terminate_with_held_export(const fs::path& exports, bool repair) {
  Checks c;
  if (mount("tmpfs", exports.c_str(), "tmpfs", 0, "size=64k") != 0)
    return std::string("SKIP: cannot mount a tmpfs: ") + std::strerror(errno);
  ApplianceHarness h(clip_config(exports.string()));
  if (!scan_until_the_export_fails(h, c)) return c.failures;
  c.check(h.last_status().export_pending == 1, "export_pending is not 1 in error");
  if (repair && mount("tmpfs", exports.c_str(), "tmpfs", MS_REMOUNT, "size=64m") != 0)
    return std::string("remount: ") + std::strerror(errno);
  h.appliance().request_terminate();  // what SIGTERM does
  const int code = h.join();
  int written = 0;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(exports, ec))
    written += entry.path().extension() == ".ply" || entry.path().extension() == ".stl";
  const auto states = h.states();
  const std::vector<State> tried{State::boot,      State::idle,  State::scanning, State::finalizing,
                                 State::exporting, State::error, State::exporting};
  c.check(states.size() == tried.size() + 1 && std::equal(tried.begin(), tried.end(), states.begin()),
          "no second try of the write at terminate");
  if (repair) {
    c.check(code == 0, "exit code " + std::to_string(code) + ", not 0, after the last try wrote the scan");
    c.check(written == 2, "expected 2 files written at terminate, found " + std::to_string(written));
    c.check(!states.empty() && states.back() == State::idle, "not idle after the write at terminate");
    c.check(h.last_status().export_pending == 0, "export_pending still 1 after the write at terminate");
  } else {
    c.check(code == 1, "exit code " + std::to_string(code) + ", not 1, with the scan still unwritten");
    c.check(written == 0, "files written on a full disk");
    c.check(!states.empty() && states.back() == State::error, "not back in error after the last try failed");
  }
  return c.failures;
}

TEST_F(ApplianceFaults, TerminateWritesAHeldScanWhenTheDiskHasRoomAgain) {
  const fs::path exports = dir_ / "scans";
  expect_clean(in_private_mounts([&] { return terminate_with_held_export(exports, true); }));
}

TEST_F(ApplianceFaults, TerminateExitsOneWhenTheHeldScanStillCannotBeWritten) {
  const fs::path exports = dir_ / "scans";
  expect_clean(in_private_mounts([&] { return terminate_with_held_export(exports, false); }));
}

TEST_F(ApplianceFaults, SensorUnpluggedMidScanPausesAndResumesTheSameScan) {
  auto config = sf::testing::long_scan_config((dir_ / "scans").string());
  config.sensor.uri = "flaky:disconnect_at=25&return_after_ms=600@" + sf::testing::long_scan_uri();
  ApplianceHarness h(config);
  std::string error;
  ASSERT_TRUE(h.start(error)) << error;
  ASSERT_TRUE(h.wait_state(State::idle));
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_state(State::paused, 10000)) << "the unplug did not pause the scan";
  const scanforge::status_t paused = h.last_status();
  EXPECT_EQ(paused.tracking, 1);
  EXPECT_NE(ApplianceHarness::last_error(paused).find("sensor is away"), std::string::npos)
      << ApplianceHarness::last_error(paused);
  const std::int64_t frames_at_pause = paused.frames;
  EXPECT_GE(frames_at_pause, 20);
  ASSERT_TRUE(h.wait_state(State::scanning, 10000)) << "the scan did not resume";
  ASSERT_TRUE(h.wait_frames(frames_at_pause + 20)) << "frames did not go on from where they were";
  h.press(hal::Button::start_stop);
  EXPECT_EQ(h.join(), 0);
  const auto states = h.states();
  EXPECT_EQ(states, (std::vector<State>{State::boot, State::idle, State::scanning, State::paused, State::scanning,
                                        State::finalizing, State::exporting, State::idle}));
  // The scan was kept across the unplug: one scan, counting on, exported once.
  const scanforge::status_t last = h.last_status();
  EXPECT_GE(last.frames, frames_at_pause + 20);
  EXPECT_EQ(last.scans_exported, 1);
}

scanforge::command_t command(std::int8_t what, std::int64_t nonce, const std::string& sender = "test@laptop") {
  scanforge::command_t c{};
  c.utime = bus::wall_utime();
  c.sender = sender;
  c.nonce = nonce;
  c.command = what;
  c.mac_size = 0;
  return c;
}

TEST_F(ApplianceFaults, UnsignedAndReplayedCommandsAreRejectedAndReported) {
  const std::string key_path = (dir_ / "command.key").string();
  ASSERT_TRUE(bus::make_command_key(key_path).is_ok());
  bus::CommandKey key;
  ASSERT_TRUE(bus::load_command_key(key_path, key).is_ok());
  auto config = clip_config((dir_ / "scans").string());
  config.commands.enabled = true;
  config.commands.key_file = key_path;
  ApplianceHarness h(config);
  ApplianceRunOptions run;
  run.command_key = key;
  std::string error;
  ASSERT_TRUE(h.start(error, run)) << error;
  ASSERT_TRUE(h.wait_state(State::idle));

  h.send(command(scanforge::command_t::START, 1));  // unsigned
  EXPECT_TRUE(h.wait_error("rejected: unsigned"));
  scanforge::status_t s = h.last_status();
  EXPECT_EQ(s.state, static_cast<int>(State::idle)) << "an unsigned START started a scan";
  EXPECT_NE(ApplianceHarness::last_error(s).find("rejected: unsigned"), std::string::npos)
      << ApplianceHarness::last_error(s);
  EXPECT_NE(ApplianceHarness::last_error(s).find("'test@laptop'"), std::string::npos);

  auto start = command(scanforge::command_t::START, 5);
  bus::sign_command(start, key);
  h.send(start);
  ASSERT_TRUE(h.wait_state(State::scanning)) << "a signed START was not obeyed";
  ASSERT_TRUE(h.wait_frames(10));

  auto replay = command(scanforge::command_t::STOP, 5);  // the nonce of the START again
  bus::sign_command(replay, key);
  h.send(replay);
  EXPECT_TRUE(h.wait_error("rejected: replayed"));
  s = h.last_status();
  EXPECT_EQ(s.state, static_cast<int>(State::scanning)) << "a replayed STOP stopped the scan";
  EXPECT_NE(ApplianceHarness::last_error(s).find("rejected: replayed"), std::string::npos)
      << ApplianceHarness::last_error(s);
  EXPECT_NE(ApplianceHarness::last_error(s).find("(2 rejected this run)"), std::string::npos)
      << ApplianceHarness::last_error(s);

  auto stop = command(scanforge::command_t::STOP, 6);
  bus::sign_command(stop, key);
  h.send(stop);
  ASSERT_TRUE(h.wait_files(2)) << "the scan was not sent";
  EXPECT_EQ(h.last_status().scans_exported, 1);

  // RESEND: chunk 0 of the first file again.
  const int chunks_before = h.chunks();
  auto resend = command(scanforge::command_t::RESEND, 7);
  resend.mesh_id = h.files()[0].mesh_id;
  resend.first_chunk = 0;
  resend.last_chunk = 0;
  bus::sign_command(resend, key);
  h.send(resend);
  EXPECT_TRUE(h.wait_chunks(chunks_before + 1)) << "RESEND did not republish the chunk";
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(h.chunks(), chunks_before + 1) << "RESEND sent more than the chunk asked for";
  EXPECT_EQ(h.join(), 0);
}

}  // namespace
}  // namespace sf::fw::app
