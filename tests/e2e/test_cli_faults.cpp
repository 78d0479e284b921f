// The HAL's failure behaviours through the binary: no hardware for `scanforge devices`, a sensor
// unplugged mid-scan that comes back, and a corrupt frame, with the flaky: test source.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_command.hpp"

namespace sf::testing {
namespace {

namespace fs = std::filesystem;

int count_lines(const std::string& text) {
  int n = 0;
  for (const char c : text) n += c == '\n';
  return n;
}

TEST(CliDevices, WithoutHardwareSaysSoAndListsTheBuiltInScenes) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/dev", ec))
    if (entry.path().filename().string().starts_with("video"))
      GTEST_SKIP() << "this machine has " << entry.path() << ": not a machine without hardware";
  TempDir dir;
  const auto r = run_scanforge("devices", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("no depth sensors found (tried: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("v4l2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  synthetic:tabletop  "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("    depth: 640x480@30 depth_mm\n"), std::string::npos) << r.out;
}

TEST(CliFaults, AutoSourceWithNoDeviceIsOneLineNamingTheBackendsTried) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/dev", ec))
    if (entry.path().filename().string().starts_with("video"))
      GTEST_SKIP() << "this machine has " << entry.path() << ": not a machine without hardware";
  TempDir dir;
  const auto r = run_scanforge("scan --source auto --mesh " + (dir / "m.ply"), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("scanforge: no depth sensors found (tried: openni2, v4l2, freenect); "), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "m.ply"));
}

TEST(CliFaults, ScanOverAnUnplugKeepsTheEarlierFramesAndGoesOnAfterTheReconnect) {
  TempDir dir;
  const std::string uri = "flaky:disconnect_at=20&return_after_ms=300@synthetic:tabletop?frames=40";
  const auto r =
      run_scanforge("scan --source '" + uri + "' --config " + SF_SOURCE_DIR + "/config/object.toml" + " --trajectory " +
                        (dir / "t.txt") + " --stats " + (dir / "s.json") + " --mesh " + (dir / "m.ply"),
                    dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("disconnected (flaky: device unplugged at frame 20)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("reconnected after "), std::string::npos) << r.err;
  EXPECT_EQ(count_lines(read_text(dir / "t.txt")), 1 + 40);
  const auto report = nlohmann::json::parse(read_text(dir / "s.json"));
  EXPECT_EQ(report["frames"].get<int>(), 40);
  EXPECT_EQ(report["tracked"].get<int>(), 40);
  EXPECT_EQ(report["sensor"]["reconnects"].get<int>(), 1);
  EXPECT_FALSE(report.value("partial", false));
  EXPECT_TRUE(fs::exists(dir / "m.ply"));
  EXPECT_FALSE(fs::exists(dir / "m.partial.ply"));
}

TEST(CliFaults, CorruptFrameIsDroppedAndTheScanGoesOn) {
  TempDir dir;
  const std::string uri = "flaky:corrupt_at=5@synthetic:tabletop?frames=30";
  const auto r =
      run_scanforge("scan --source '" + uri + "' --config " + SF_SOURCE_DIR + "/config/object.toml" + " --trajectory " +
                        (dir / "t.txt") + " --stats " + (dir / "s.json") + " --mesh " + (dir / "m.ply"),
                    dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_lines(read_text(dir / "t.txt")), 1 + 29) << "frame 5 is never passed on";
  const auto report = nlohmann::json::parse(read_text(dir / "s.json"));
  EXPECT_EQ(report["frames"].get<int>(), 29);
  EXPECT_EQ(report["tracked"].get<int>(), 29);
  EXPECT_EQ(report["sensor"]["corrupt_dropped"].get<int>(), 1);
}

TEST(CliFaults, BadFlakyUriIsNamedBeforeAnyFrame) {
  TempDir dir;
  const auto r = run_scanforge("scan --source 'flaky:disconnect_at=x@synthetic:tabletop'", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("flaky: bad value 'x' for 'disconnect_at'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sf::testing
