// The OpenNI2 backend through the real libOpenNI2, with no camera: tools/with-openni2-sim
// runs a command seeing one simulated device (the project's driver plugin) that plays a TUM
// clip or the synthetic scene. The in-process checks (suite OpenNI2SimChild) run in a copy
// of this test binary started under the simulator by the OpenNI2Sim tests; run directly they
// skip. Then whole runs of the binary: record an .oni through openni::Recorder, scan it, and
// compare with scanning the source itself.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hal/openni2/depth_sensor_openni2.hpp"
#include "hal/openni2/frame_recorder_oni.hpp"
#include "hal/replay/depth_sensor_tum.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"
#include "run_command.hpp"

namespace sf::testing {
namespace {

namespace fs = std::filesystem;
const fs::path kClip = fs::path(SF_SOURCE_DIR) / "data" / "tum_fr1_rpy_clip";
const fs::path kScript = fs::path(SF_SOURCE_DIR) / "tools" / "with-openni2-sim";
const fs::path kPlugin =
    fs::path(SF_SCANFORGE_BIN).parent_path().parent_path() / "tools" / "openni2_sim" / "libscanforge_openni2_sim.so";
constexpr const char* kChildEnv = "SF_OPENNI2_SIM_CHILD";
constexpr const char* kIntrinsics = "517.3,516.5,318.6,255.3";

std::string quoted(const std::string& text) { return "'" + text + "'"; }

// Why the simulator cannot run here, or empty when it can.
std::string sim_unavailable() {
  if (!fs::exists(kPlugin)) return "the plugin is not built: " + kPlugin.string();
  if (std::system("unshare -rm true 2>/dev/null") != 0) return "unshare -rm is refused here (no user namespaces)";
  return "";
}

// Runs `command` (a shell fragment) in dir under with-openni2-sim playing source.
CommandResult run_in_sim(const std::string& source, const std::string& command, const TempDir& dir,
                         const std::string& env = "") {
  const std::string out = dir / "stdout.txt";
  const std::string err = dir / "stderr.txt";
  const std::string line = "cd " + quoted(dir.path().string()) + " && " + env +
                           " SCANFORGE_SIM_PLUGIN=" + quoted(kPlugin.string()) + " " + quoted(kScript.string()) + " " +
                           quoted(source) + " " + command + " >" + out + " 2>" + err;
  const int status = std::system(line.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

// This test binary, under the simulator, running only the child tests that filter names.
void run_child(const std::string& source, const std::string& filter, const std::string& env = "") {
  TempDir dir;
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const CommandResult r = run_in_sim(source, quoted(self) + " --gtest_filter=" + quoted(filter) + " --gtest_brief=1",
                                     dir, env + " " + kChildEnv + "=1");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.find("SKIPPED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("PASSED"), std::string::npos) << r.out << r.err;
}

#define SKIP_UNLESS_SIM()                                                             \
  do {                                                                                \
    if (const std::string why = sim_unavailable(); !why.empty()) GTEST_SKIP() << why; \
  } while (0)

#define SKIP_UNLESS_CHILD()                                                                      \
  do {                                                                                           \
    if (std::getenv(kChildEnv) == nullptr)                                                       \
      GTEST_SKIP() << "runs only under tools/with-openni2-sim, started by the OpenNI2Sim tests"; \
  } while (0)

// ---- In-process checks, under the simulator playing the shipped TUM clip. -----------------

TEST(OpenNI2SimChild, EnumeratesExactlyTheSimulatedDevice) {
  SKIP_UNLESS_CHILD();
  hal::openni2::OpenNI2DepthSensor sensor;
  std::vector<hal::SensorInfo> devices;
  ASSERT_TRUE(sensor.enumerate(devices).is_ok());
  ASSERT_EQ(devices.size(), 1u);
  EXPECT_EQ(devices[0].uri, "openni2:scanforge-sim://0");
  EXPECT_EQ(devices[0].model, "scanforge simulated depth camera");
  ASSERT_EQ(devices[0].modes.size(), 1u);
  EXPECT_EQ(devices[0].modes[0], (hal::DepthMode{640, 480, 30, hal::PixelFormat::depth_mm}));
  EXPECT_TRUE(devices[0].color_modes.empty());
}

TEST(OpenNI2SimChild, StreamsTheSourceFramesExactlyWithTheirTimestamps) {
  SKIP_UNLESS_CHILD();
  hal::openni2::OpenNI2DepthSensor sensor;
  ASSERT_TRUE(sensor.open("openni2").is_ok());
  hal::replay::TumDepthSensor tum;
  ASSERT_TRUE(tum.open("tum:" + kClip.string()).is_ok());
  ASSERT_EQ(sensor.mode(), (hal::DepthMode{640, 480, 30, hal::PixelFormat::depth_mm}));
  pipe::Intrinsics K;
  ASSERT_TRUE(sensor.intrinsics(K).is_ok());
  EXPECT_NEAR(K.fx, 517.3f, 0.01f);  // carried as a field of view
  EXPECT_NEAR(K.fy, 516.5f, 0.01f);
  EXPECT_EQ(K.cx, 320.0f);
  hal::DepthFrame got, want;
  got.allocate(sensor.mode());
  want.allocate(tum.mode());
  ASSERT_TRUE(sensor.start().is_ok());
  ASSERT_TRUE(tum.start().is_ok());
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(tum.read(want).is_ok());
    const Status s = sensor.read_for(got, 2000);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_EQ(got.index, static_cast<std::uint64_t>(i));
    EXPECT_EQ(got.timestamp_s, want.timestamp_s) << "frame " << i;
    EXPECT_EQ(got.device_timestamp_us, static_cast<std::uint64_t>(std::llround(want.timestamp_s * 1e6)));
    ASSERT_TRUE(std::equal(want.depth_mm.data(), want.depth_mm.data() + want.depth_mm.size(), got.depth_mm.data()))
        << "frame " << i;
  }
  EXPECT_EQ(sensor.counters().corrupt_dropped, 0u);
}

TEST(OpenNI2SimChild, AModeTheDeviceLacksIsAnErrorListingItsModes) {
  SKIP_UNLESS_CHILD();
  hal::openni2::OpenNI2DepthSensor sensor;
  ASSERT_TRUE(sensor.open("openni2:scanforge-sim://0").is_ok());
  const Status s = sensor.select_mode({320, 240, 30, hal::PixelFormat::depth_mm});
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_NE(s.message().find("has no mode 320x240@30 depth_mm (it has 640x480@30 depth_mm)"), std::string::npos)
      << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos);
}

TEST(OpenNI2SimChild, RegistrationAndColourTheDeviceLacksAreUnsupported) {
  SKIP_UNLESS_CHILD();
  hal::openni2::OpenNI2DepthSensor sensor;
  ASSERT_TRUE(sensor.open("openni2").is_ok());
  EXPECT_EQ(sensor.set_depth_to_color_registration(true).code(), StatusCode::unsupported);
  EXPECT_TRUE(sensor.set_depth_to_color_registration(false).is_ok());
  std::vector<hal::DepthMode> modes;
  EXPECT_EQ(sensor.list_color_modes(modes).code(), StatusCode::unsupported);
}

TEST(OpenNI2SimChild, RecordsWithOpenNIRecorderAndPlaysBackTheSameFramesAndTimes) {
  SKIP_UNLESS_CHILD();
  TempDir dir;
  const std::string file = dir / "take.oni";
  constexpr int kFrames = 8;
  std::vector<hal::DepthFrame> sent(kFrames);
  {
    hal::openni2::OpenNI2DepthSensor sensor;
    ASSERT_TRUE(sensor.open("openni2").is_ok());
    hal::openni2::OniFrameRecorder recorder;
    ASSERT_TRUE(recorder.open(file, sensor).is_ok());
    ASSERT_TRUE(sensor.start().is_ok());
    for (auto& frame : sent) {
      frame.allocate(sensor.mode());
      ASSERT_TRUE(sensor.read(frame).is_ok());
      ASSERT_TRUE(recorder.write(frame).is_ok());
    }
    ASSERT_TRUE(sensor.stop().is_ok());
    const Status closed = recorder.close();
    ASSERT_TRUE(closed.is_ok()) << closed.message();
  }
  // Played by OpenNI2's own file driver.
  hal::openni2::OpenNI2DepthSensor player;
  const Status opened = player.open("oni:" + file);
  ASSERT_TRUE(opened.is_ok()) << opened.message();
  EXPECT_TRUE(player.is_file());
  EXPECT_EQ(player.stream_length(), static_cast<std::uint64_t>(kFrames));
  hal::DepthFrame got;
  got.allocate(player.mode());
  ASSERT_TRUE(player.start().is_ok());
  for (int i = 0; i < kFrames; ++i) {
    const Status s = player.read(got);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_EQ(got.timestamp_s, sent[i].timestamp_s) << "frame " << i;  // the TUM clock, to the microsecond
    ASSERT_TRUE(
        std::equal(sent[i].depth_mm.data(), sent[i].depth_mm.data() + sent[i].depth_mm.size(), got.depth_mm.data()))
        << "frame " << i;
  }
  EXPECT_EQ(player.read(got).code(), StatusCode::end_of_stream);
  // The first frame's time is the clip's first depth timestamp, as depth.txt has it.
  EXPECT_EQ(sent[0].device_timestamp_us, 1305031229528784u);
}

TEST(OpenNI2SimChild, RecordsAFrameCaughtBeforeTheFirstReadWithTheRightTimes) {
  SKIP_UNLESS_CHILD();
  // As a live camera's recorder may: the stream's first frame is recorded, but the first frame
  // written to the recorder is the second one. The file then holds one frame more, and the
  // time appended must still be the file's first frame's.
  TempDir dir;
  const std::string file = dir / "take.oni";
  hal::DepthFrame early, second;
  {
    hal::openni2::OpenNI2DepthSensor sensor;
    ASSERT_TRUE(sensor.open("openni2").is_ok());
    hal::openni2::OniFrameRecorder recorder;
    ASSERT_TRUE(recorder.open(file, sensor).is_ok());
    early.allocate(sensor.mode());
    second.allocate(sensor.mode());
    ASSERT_TRUE(sensor.start().is_ok());
    ASSERT_TRUE(sensor.read(early).is_ok());  // recorded, never written
    ASSERT_TRUE(sensor.read(second).is_ok());
    ASSERT_TRUE(recorder.write(second).is_ok());
    ASSERT_TRUE(sensor.stop().is_ok());
    const Status closed = recorder.close();
    ASSERT_TRUE(closed.is_ok()) << closed.message();
  }
  hal::openni2::OpenNI2DepthSensor player;
  ASSERT_TRUE(player.open("oni:" + file).is_ok());
  EXPECT_EQ(player.stream_length(), 2u);
  hal::DepthFrame got;
  got.allocate(player.mode());
  ASSERT_TRUE(player.start().is_ok());
  ASSERT_TRUE(player.read(got).is_ok());
  EXPECT_EQ(got.timestamp_s, early.timestamp_s);
  ASSERT_TRUE(player.read(got).is_ok());
  EXPECT_EQ(got.timestamp_s, second.timestamp_s);
}

// ---- Under the simulator playing synthetic:tabletop?frames=6. -------------------------------

TEST(OpenNI2SimChild, ReportsDisconnectedAfterTheSourceEnds) {
  SKIP_UNLESS_CHILD();
  hal::openni2::OpenNI2DepthSensor sensor;
  ASSERT_TRUE(sensor.open("openni2").is_ok());
  hal::DepthFrame slot;
  slot.allocate(sensor.mode());
  ASSERT_TRUE(sensor.start().is_ok());
  for (int i = 0; i < 6; ++i) ASSERT_TRUE(sensor.read_for(slot, 2000).is_ok()) << i;
  const Status s = sensor.read_for(slot, 2000);
  EXPECT_EQ(s.code(), StatusCode::disconnected) << s.message();
  EXPECT_NE(s.message().find("disconnected after 6 frames"), std::string::npos) << s.message();
  // Gone for good: opening again finds no device, and says so on one line.
  const Status again = sensor.open("openni2");
  EXPECT_EQ(again.code(), StatusCode::not_found);
  EXPECT_EQ(again.message().find('\n'), std::string::npos);
}

TEST(OpenNI2SimChild, DropsAndCountsShortFrames) {
  SKIP_UNLESS_CHILD();
  // Started with SCANFORGE_SIM_SHORT_EVERY=2: frames 2, 4 and 6 arrive half-length.
  hal::openni2::OpenNI2DepthSensor sensor;
  ASSERT_TRUE(sensor.open("openni2").is_ok());
  hal::synthetic::SyntheticDepthSensor synthetic;
  ASSERT_TRUE(synthetic.open("synthetic:tabletop?frames=6").is_ok());
  std::vector<hal::DepthFrame> source(6);
  ASSERT_TRUE(synthetic.start().is_ok());
  for (auto& frame : source) {
    frame.allocate(synthetic.mode());
    ASSERT_TRUE(synthetic.read(frame).is_ok());
  }
  hal::DepthFrame got;
  got.allocate(sensor.mode());
  ASSERT_TRUE(sensor.start().is_ok());
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(sensor.read_for(got, 2000).is_ok()) << i;
    EXPECT_EQ(got.index, static_cast<std::uint64_t>(i));                    // the reader's count: whole frames only
    const hal::DepthFrame& want = source[static_cast<std::size_t>(2 * i)];  // the 1st, 3rd and 5th
    EXPECT_TRUE(std::equal(want.depth_mm.data(), want.depth_mm.data() + want.depth_mm.size(), got.depth_mm.data()))
        << "frame " << i;
  }
  EXPECT_EQ(sensor.counters().corrupt_dropped, 2u);  // frames 2 and 4 so far
  EXPECT_EQ(sensor.read_for(got, 2000).code(), StatusCode::disconnected);
  EXPECT_EQ(sensor.counters().corrupt_dropped, 3u);
}

// ---- The parents: start the children under the simulator. --------------------------------

TEST(OpenNI2Sim, BackendChecksPassUnderTheSimulatorPlayingTheTumClip) {
  SKIP_UNLESS_SIM();
  run_child("tum:" + kClip.string(),
            "OpenNI2SimChild.Enumerates*:OpenNI2SimChild.Streams*:OpenNI2SimChild.AMode*:OpenNI2SimChild.Registration*:"
            "OpenNI2SimChild.Records*");  // both Records* tests
}

TEST(OpenNI2Sim, BackendSeesTheDeviceGoAwayWhenTheSourceEnds) {
  SKIP_UNLESS_SIM();
  run_child("synthetic:tabletop?frames=6", "OpenNI2SimChild.ReportsDisconnected*");
}

TEST(OpenNI2Sim, BackendDropsShortFrames) {
  SKIP_UNLESS_SIM();
  run_child("synthetic:tabletop?frames=6", "OpenNI2SimChild.DropsAndCounts*", "SCANFORGE_SIM_SHORT_EVERY=2");
}

// ---- Whole runs of the binary. ------------------------------------------------------------

TEST(OpenNI2Sim, RecordThenScanOfTheOniGivesTheSameTrajectoryAsTheSource) {
  SKIP_UNLESS_SIM();
  TempDir dir;
  std::ofstream(dir / "no_undistort.toml") << "[preprocess]\nundistort = false\n";
  const std::string bin = quoted(SF_SCANFORGE_BIN);
  const CommandResult rec =
      run_in_sim("tum:" + kClip.string(), bin + " record --source openni2 --out take.oni --frames 20", dir);
  ASSERT_EQ(rec.exit_code, 0) << rec.err;
  EXPECT_NE(rec.out.find("recorded 20 frames of openni2 to take.oni (oni)"), std::string::npos) << rec.out;
  const std::string common = std::string(" --intrinsics ") + kIntrinsics + " --config no_undistort.toml --quiet";
  const CommandResult direct = run_scanforge("scan --source tum:" + kClip.string() +
                                                 " --frames 20 --mesh direct.ply "
                                                 "--trajectory direct.txt" +
                                                 common,
                                             dir);
  ASSERT_EQ(direct.exit_code, 0) << direct.err;
  // Played through OpenNI2's file driver, under the simulator so that no real camera matters.
  const CommandResult replay =
      run_in_sim("none", bin + " scan --source oni:take.oni --mesh oni.ply --trajectory oni.txt" + common, dir);
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const std::string want = read_text(dir / "direct.txt");
  EXPECT_EQ(count_lines(want), 21);
  EXPECT_EQ(read_text(dir / "oni.txt"), want);  // bit-identical, TUM timestamps included
}

// Everything after the timestamp: folders have no clock, so poses are compared frame by frame.
std::vector<std::string> poses_of(const std::string& trajectory) {
  std::vector<std::string> out;
  std::istringstream in(trajectory);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out.push_back(line.substr(line.find(' ')));
  return out;
}

TEST(RecordRoundTrip, FolderRecordingScansToTheSamePosesAsTheSource) {
  TempDir dir;
  std::ofstream(dir / "no_undistort.toml") << "[preprocess]\nundistort = false\n";
  const CommandResult rec = run_scanforge("record --source tum:" + kClip.string() + " --out take --frames 20", dir);
  ASSERT_EQ(rec.exit_code, 0) << rec.err;
  EXPECT_NE(rec.out.find("recorded 20 frames"), std::string::npos) << rec.out;
  const std::string common = std::string(" --intrinsics ") + kIntrinsics + " --config no_undistort.toml --quiet";
  const CommandResult direct = run_scanforge("scan --source tum:" + kClip.string() +
                                                 " --frames 20 --mesh direct.ply "
                                                 "--trajectory direct.txt" +
                                                 common,
                                             dir);
  ASSERT_EQ(direct.exit_code, 0) << direct.err;
  const CommandResult folder =
      run_scanforge("scan --source folder:take --mesh folder.ply --trajectory folder.txt" + common, dir);
  ASSERT_EQ(folder.exit_code, 0) << folder.err;
  const std::vector<std::string> want = poses_of(read_text(dir / "direct.txt"));
  EXPECT_EQ(want.size(), 20u);
  EXPECT_EQ(poses_of(read_text(dir / "folder.txt")), want);  // bit-identical, as printed
}

TEST(OpenNI2Sim, NoDeviceIsAClearOneLineError) {
  SKIP_UNLESS_SIM();
  TempDir dir;
  const CommandResult r =
      run_in_sim("none", quoted(SF_SCANFORGE_BIN) + " record --source openni2 --out take.oni --frames 5", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("openni2: no device found"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "take.oni"));
}

TEST(OpenNI2Sim, ScriptNamesAnUnknownSourceAndAMissingPlugin) {
  TempDir dir;
  const CommandResult unknown = run_in_sim("bogus:thing", "true", dir);
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(unknown.err,
            "with-openni2-sim: unknown source 'bogus:thing' (use tum:DIR, folder:DIR or synthetic:NAME)\n");
  const std::string line = "SCANFORGE_SIM_PLUGIN=/nonexistent/lib.so " + quoted(kScript.string()) +
                           " synthetic:tabletop true 2>" + (dir / "err.txt");
  EXPECT_NE(std::system(line.c_str()), 0);
  const std::string err = read_text(dir / "err.txt");
  EXPECT_NE(err.find("with-openni2-sim: plugin not built: '/nonexistent/lib.so'"), std::string::npos) << err;
  EXPECT_EQ(count_lines(err), 1);
}

}  // namespace
}  // namespace sf::testing
