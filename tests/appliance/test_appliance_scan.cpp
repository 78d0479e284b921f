// The Appliance in-process over memq:// with the project's TUM clip and simulated buttons: the
// scan flow, what it exports and broadcasts, LEDs, allocation-free steady path, discard, reset,
// terminate.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "base/allocation_counter.hpp"
#include "firmware/appliance_harness.hpp"
#include "firmware/mesh_export.hpp"

namespace sf::fw::app {
namespace {

namespace fs = std::filesystem;
using sf::testing::ApplianceHarness;
using sf::testing::clip_config;
using sf::testing::long_scan_config;

std::vector<std::uint8_t> bytes_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) out.push_back(entry.path());
  std::sort(out.begin(), out.end());
  return out;
}

class ApplianceScan : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("scanforge-appliance-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
            "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path exports() const { return dir_ / "scans"; }
  fs::path dir_;
};

TEST_F(ApplianceScan, FileSourceThatEndsSaysStopFinishesTheScanOnlyUntilItIsFinished) {
  ApplianceHarness h(clip_config(exports().string()));
  std::string error;
  ASSERT_TRUE(h.start(error)) << error;
  ASSERT_TRUE(h.wait_state(State::idle)) << "never idle";
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_state(State::paused, 60000)) << "the clip never ran out";
  ASSERT_TRUE(h.wait_error("STOP finishes the scan")) << ApplianceHarness::last_error(h.last_status());
  h.press(hal::Button::start_stop);
  EXPECT_EQ(h.join(), 0);
  const scanforge::status_t last = h.last_status();
  EXPECT_EQ(last.state, static_cast<int>(State::idle));
  EXPECT_EQ(last.scans_exported, 1);
  EXPECT_EQ(ApplianceHarness::last_error(last), "") << "the scan is finished: STOP no longer has anything to finish";
}

TEST_F(ApplianceScan, StartStopScansExportsAndBroadcastsTheFiles) {
  ApplianceHarness h(long_scan_config(exports().string()));
  std::string error;
  ASSERT_TRUE(h.start(error)) << error;
  ASSERT_TRUE(h.wait_state(State::idle)) << "never idle";
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_frames(40)) << "the scan did not take 40 frames";
  h.press(hal::Button::start_stop);
  EXPECT_EQ(h.join(), 0);

  EXPECT_EQ(h.states(), (std::vector<State>{State::boot, State::idle, State::scanning, State::finalizing,
                                            State::exporting, State::idle}));
  const scanforge::status_t last = h.last_status();
  EXPECT_EQ(last.scans_exported, 1);
  EXPECT_EQ(last.export_pending, 0);
  EXPECT_EQ(ApplianceHarness::last_error(last), "");
  EXPECT_GE(last.frames, 40);
  EXPECT_LE(last.frames_lost, last.frames / 10);
  EXPECT_EQ(h.bad_messages(), 0);

  // Status while scanning: every field that says how the scan goes is filled.
  bool saw_scanning_status = false;
  for (const auto& s : h.statuses()) {
    if (s.state != static_cast<int>(State::scanning) || s.frames < 20) continue;
    saw_scanning_status = true;
    EXPECT_EQ(s.tracking, 0);
    EXPECT_GT(s.frame_ms, 0.0f);
    EXPECT_GT(s.preprocess_ms, 0.0f);
    EXPECT_GT(s.inlier_ratio, 0.1f);
    EXPECT_GT(s.volume_use, 0.0f);
    EXPECT_LT(s.volume_use, 0.5f);
    EXPECT_GT(s.fps, 0.0f);
    EXPECT_EQ(s.frames, s.frames_tracked + s.frames_lost);
  }
  EXPECT_TRUE(saw_scanning_status);
  // seq counts up by one.
  const auto statuses = h.statuses();
  for (std::size_t i = 1; i < statuses.size(); ++i) EXPECT_EQ(statuses[i].seq, statuses[i - 1].seq + 1);

  // The files: scan-YYYYmmdd-HHMMSS.{ply,stl}, exactly what write_mesh writes of the mesh.
  const auto written = files_in(exports());
  ASSERT_EQ(written.size(), 2u);
  EXPECT_EQ(written[0].extension(), ".ply");
  EXPECT_EQ(written[1].extension(), ".stl");
  EXPECT_EQ(written[0].stem(), written[1].stem());
  EXPECT_EQ(written[0].stem().string().size(), std::string("scan-20261216-190501").size());
  const auto mesh = h.appliance().last_mesh();
  ASSERT_TRUE(mesh);
  EXPECT_GT(mesh->triangles.size(), 1000u);
  for (const auto& path : written) {
    const fs::path reference = dir_ / ("reference" + path.extension().string());
    ASSERT_TRUE(write_mesh(*mesh, reference.string()).is_ok());
    EXPECT_EQ(bytes_of(path), bytes_of(reference)) << path;
  }
  // The PLY parses: its header counts what the mesh holds.
  const auto ply = bytes_of(written[0]);
  const std::string header(ply.begin(), ply.begin() + std::min<std::size_t>(ply.size(), 400));
  EXPECT_EQ(header.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(header.find("element vertex " + std::to_string(mesh->vertices.size()) + "\n"), std::string::npos);
  EXPECT_NE(header.find("element face " + std::to_string(mesh->triangles.size()) + "\n"), std::string::npos);
  const std::size_t body = header.find("end_header\n") + 11;
  EXPECT_EQ(ply.size(), body + mesh->vertices.size() * 24 + mesh->triangles.size() * 13);

  // SCANFORGE_MESH carried both files, byte for byte.
  const auto received = h.files();
  ASSERT_EQ(received.size(), 2u);
  for (const auto& file : received) {
    const fs::path path = exports() / file.file_name;
    EXPECT_EQ(file.bytes, bytes_of(path)) << file.file_name;
  }
  EXPECT_NE(received[0].mesh_id, received[1].mesh_id);

  // Previews while scanning, showing the model.
  EXPECT_GE(h.previews(), 2);
  EXPECT_GE(h.lit_previews(), 1);

  // LEDs: READY in idle, SCANNING while scanning, nothing in ERROR.
  const auto& changes = h.leds().changes();
  const auto turned = [&](hal::Led led, hal::LedMode mode) {
    return std::any_of(changes.begin(), changes.end(),
                       [&](const hal::sim::LedChange& c) { return c.led == led && c.state.mode == mode; });
  };
  EXPECT_TRUE(turned(hal::Led::ready, hal::LedMode::on));
  EXPECT_TRUE(turned(hal::Led::scanning, hal::LedMode::on));
  EXPECT_FALSE(turned(hal::Led::error, hal::LedMode::on));
  EXPECT_EQ(h.leds().state(hal::Led::ready).mode, hal::LedMode::on);
  EXPECT_EQ(h.leds().state(hal::Led::scanning).mode, hal::LedMode::off);

  // The loop's steady path (every frame, button poll and status) allocated nothing.
  EXPECT_GE(h.appliance().frames_processed(), 40u);
  EXPECT_EQ(h.appliance().steady_allocations(), 0u)
      << (allocation_counter_sees_malloc() ? "" : "(operator new only: malloc is the sanitizer's)");
}

// A long press shorter than the default's 1.5 s, so that the tests stay short.
fw::app::ApplianceConfig short_long_press(fw::app::ApplianceConfig config) {
  config.buttons.timing.long_press_ms = 400;  // above ApplianceHarness::press's 300 ms
  return config;
}
constexpr int kLongPressMs = 500;  // past short_long_press's long_press_ms

TEST_F(ApplianceScan, LongPressDiscardsTheScan) {
  ApplianceHarness h(short_long_press(long_scan_config(exports().string())));
  std::string error;
  ASSERT_TRUE(h.start(error)) << error;
  ASSERT_TRUE(h.wait_state(State::idle));
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_frames(10));
  h.press(hal::Button::start_stop, kLongPressMs);
  ASSERT_TRUE(h.wait_state(State::idle));
  EXPECT_EQ(h.join(), 0);
  EXPECT_EQ(h.states(), (std::vector<State>{State::boot, State::idle, State::scanning, State::idle}));
  EXPECT_TRUE(files_in(exports()).empty());
  EXPECT_EQ(h.last_status().scans_exported, 0);
  EXPECT_EQ(h.chunks(), 0);
}

TEST_F(ApplianceScan, ResetClearsTheVolumeAndKeepsScanning) {
  ApplianceHarness h(long_scan_config(exports().string()));
  std::string error;
  ASSERT_TRUE(h.start(error)) << error;
  ASSERT_TRUE(h.wait_state(State::idle));
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_frames(25));
  const std::int64_t before = h.last_status().frames;
  const float use_before = h.last_status().volume_use;
  h.press(hal::Button::reset);
  // The count starts again from the reset.
  bool dropped = false;
  for (int i = 0; i < 400 && !dropped; ++i) {
    const auto s = h.last_status();
    dropped = s.frames < before && s.state == static_cast<int>(State::scanning);
    if (!dropped) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(dropped) << "frames did not start again after RESET";
  EXPECT_GT(use_before, 0.0f);
  h.press(hal::Button::start_stop);
  EXPECT_EQ(h.join(), 0);
  const auto states = h.states();
  // RESET stays in the scan: no state between the two scanning statuses.
  EXPECT_EQ(std::count(states.begin(), states.end(), State::scanning), 1);
  EXPECT_EQ(h.last_status().scans_exported, 1);
}

TEST_F(ApplianceScan, TerminateFinishesAndExportsTheScanInProgress) {
  ApplianceHarness h(clip_config(exports().string()), /*exit_when_idle=*/false);
  std::string error;
  ASSERT_TRUE(h.start(error)) << error;
  ASSERT_TRUE(h.wait_state(State::idle));
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_frames(20));
  h.appliance().request_terminate();  // as SIGTERM does
  EXPECT_EQ(h.join(), 0);
  EXPECT_EQ(files_in(exports()).size(), 2u);
  EXPECT_EQ(h.states().back(), State::idle);
  EXPECT_EQ(h.last_status().scans_exported, 1);
}

TEST_F(ApplianceScan, TerminateAfterADiscardExportsNothing) {
  ApplianceHarness h(short_long_press(long_scan_config(exports().string())), /*exit_when_idle=*/false);
  std::string error;
  ASSERT_TRUE(h.start(error)) << error;
  ASSERT_TRUE(h.wait_state(State::idle));
  h.press(hal::Button::start_stop);
  ASSERT_TRUE(h.wait_frames(10));
  h.press(hal::Button::start_stop, kLongPressMs);
  ASSERT_TRUE(h.wait_state(State::idle));
  h.appliance().request_terminate();
  EXPECT_EQ(h.join(), 0);
  EXPECT_TRUE(files_in(exports()).empty());
}

}  // namespace
}  // namespace sf::fw::app
