// The appliance end to end over a real network stack: inside a private network namespace,
// `scanforge run` replays the real TUM frames under a button script and publishes over LCM
// multicast; lcm-logger (LCM's own client) records every channel while scanmon reassembles the
// meshes live; then scanmon reads the logger's file. Host Release builds only (scanmon and the
// shims are built there).
#include <gtest/gtest.h>

#include <regex>

#include "appliance_network.hpp"

namespace sf::testing {
namespace {

#if defined(SF_SCANMON_BIN) && defined(SF_DROP_MESH_CHUNKS_SHIM) && defined(SF_PUBLISH_UNSIGNED_COMMAND)
constexpr const char* kScanmon = SF_SCANMON_BIN;
constexpr const char* kDropShim = SF_DROP_MESH_CHUNKS_SHIM;
constexpr const char* kUnsignedPublisher = SF_PUBLISH_UNSIGNED_COMMAND;
#else
constexpr const char* kScanmon = nullptr;
constexpr const char* kDropShim = nullptr;
constexpr const char* kUnsignedPublisher = nullptr;
#endif

const std::vector<std::string> kOneScan{"boot", "idle", "scanning", "finalizing", "exporting", "idle"};

class ApplianceNetwork : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kScanmon == nullptr) GTEST_SKIP() << "scanmon and the shims are built in host non-sanitizer builds only";
    if (std::system("command -v lcm-logger >/dev/null && command -v lcm-logplayer >/dev/null") != 0)
      GTEST_SKIP() << "lcm-logger / lcm-logplayer (liblcm-bin) not installed";
    if (const std::string why = private_netns_unavailable(); !why.empty()) GTEST_SKIP() << why;
    scene_ = find_network_scene();
    if (scene_.sequence.empty()) GTEST_SKIP() << "no shared TUM fr1/rpy frames under " << SF_SHARED_DATA_DIR;
  }

  // Makes dir/command.key with scanmon --make-key.
  void make_key() {
    const std::string command =
        std::string(kScanmon) + " --make-key " + shell_quote(dir_ / "command.key") + " >/dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }

  std::string scanmon_log(const std::string& log, const std::string& mesh_dir, std::string& out) {
    const CommandResult r = run_command(std::string(kScanmon) + " --log " + shell_quote(dir_ / log) + " --mesh-dir " +
                                        shell_quote(dir_ / mesh_dir) + " --summary");
    out = r.out;
    log_err_ = r.err;
    return r.exit_code == 0 ? std::string() : "scanmon --log exit " + std::to_string(r.exit_code) + ": " + r.err;
  }

  CommandResult run_command(const std::string& command) {
    const std::string full = command + " >" + shell_quote(dir_ / "cmd.out") + " 2>" + shell_quote(dir_ / "cmd.err");
    const int status = std::system(full.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(dir_ / "cmd.out"), read_text(dir_ / "cmd.err")};
  }

  std::string text(const std::string& name) const { return read_text(dir_ / name); }

  // The exported files, and that dir holds byte-identical copies of them.
  void expect_same_files_as_export(const std::string& dir) {
    const auto exported = file_names(dir_.path() / "export");
    ASSERT_EQ(exported.size(), 2u) << "one scan as PLY and STL";
    for (const auto& name : exported) {
      EXPECT_TRUE(std::regex_match(name, std::regex(R"(scan-[0-9]{8}-[0-9]{6}\.(ply|stl))"))) << name;
      EXPECT_TRUE(same_bytes(dir_.path() / "export" / name, dir_.path() / dir / name)) << dir << "/" << name << "\n"
                                                                                       << log_err_;
    }
    EXPECT_EQ(file_names(dir_.path() / dir), exported) << dir << "\n" << log_err_;
  }

  TempDir dir_;
  NetworkScene scene_;
  std::string log_err_;  // the last scanmon --log's stderr (incomplete meshes are named there)
};

// One live scan: logger and scanmon listening, the appliance started, SIGTERM once scanmon
// has both files and the appliance has had a second to go back to idle.
std::string live_scan_script(const std::string& config, const std::string& preload, bool with_key) {
  const std::string url = shell_quote(kNetnsListenerUrl);
  std::string s;
  s += "lcm-logger -q -f --lcm-url=" + url + " all.lcmlog >logger.out 2>&1 &\nLOGGER=$!\n";
  s += "( " + shell_quote(kScanmon) + " --lcm " + url + " --mesh-dir live --save-previews previews" +
       (with_key ? " --key command.key --sender scanmon@test" : "") +
       " --until-meshes 2 --timeout 60 >live.out 2>live.err & echo $! >live.pid; wait $!; echo $? >live.rc ) &\n";
  s += "sleep 0.7\n";
  s += "( " + preload + shell_quote(SF_SCANFORGE_BIN) + " run --config " + shell_quote(config) +
       " >run.out 2>run.err & echo $! >run.pid; wait $!; echo $? >run.rc ) &\n";
  s += "while [ ! -e live.rc ] && [ ! -e run.rc ]; do sleep 0.1; done\n";
  s += "sleep 1\n";
  s += "kill -TERM $(cat run.pid) 2>/dev/null\n";
  s += "while [ ! -e run.rc ]; do sleep 0.1; done\n";
  s += "i=0; while [ ! -e live.rc ] && [ $i -lt 30 ]; do sleep 0.1; i=$((i+1)); done\n";
  s += "[ -e live.rc ] || kill -TERM $(cat live.pid)\n";
  s += "while [ ! -e live.rc ]; do sleep 0.1; done\n";
  s += "sleep 0.3\nkill -INT $LOGGER; wait $LOGGER\n";
  return s;
}

TEST_F(ApplianceNetwork, LiveAndLoggedReassemblyEqualTheExportedScan) {
  const std::string config = write_appliance_files(
      scene_,
      {.commands = false, .buttons = press("start_stop", scene_.start_ms) + press("start_stop", scene_.stop_ms)}, dir_);
  const CommandResult r = run_in_private_netns(live_scan_script(config, "", false), dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(text("run.rc"), "0\n") << text("run.err");
  EXPECT_EQ(text("live.rc"), "0\n") << text("live.err");
  expect_same_files_as_export("live");
  EXPECT_NE(text("live.out").find("state idle -> scanning\n"), std::string::npos)
      << without_status_lines(text("live.out"));
  EXPECT_GE(file_names(dir_.path() / "previews").size(), 10u) << "5 Hz previews over a 6.7 s scan";

  std::string replay_out;
  ASSERT_EQ(scanmon_log("all.lcmlog", "replay", replay_out), "");
  expect_same_files_as_export("replay");
  EXPECT_EQ(without_lost_tracking(states_printed(replay_out)), kOneScan) << without_status_lines(replay_out);

  // --summary against LCM's own reading of the logger's file.
  std::vector<std::string> malformed;
  const auto summary = summary_lines(replay_out, malformed);
  EXPECT_TRUE(malformed.empty()) << malformed.front();
  const auto logged = logged_channels(dir_ / "all.lcmlog");
  for (const char* channel : {"SCANFORGE_STATUS", "SCANFORGE_PREVIEW", "SCANFORGE_MESH"}) {
    ASSERT_TRUE(logged.count(channel)) << channel << " not in the log";
    ASSERT_TRUE(summary.count(channel)) << channel << " not in the summary:\n" << without_status_lines(replay_out);
    const LoggedChannel& c = logged.at(channel);
    EXPECT_EQ(summary.at(channel).messages, c.messages) << channel;
    const double rate = static_cast<double>(c.messages - 1) * 1e6 / static_cast<double>(c.last_utime - c.first_utime);
    EXPECT_NEAR(summary.at(channel).rate_hz, rate, 0.01) << channel;
  }
  const LoggedChannel& status = logged.at("SCANFORGE_STATUS");
  EXPECT_GE(summary.at("SCANFORGE_STATUS").rate_hz, 8.0);
  EXPECT_LE(status.max_gap_us, 500'000) << "status kept coming while finalizing and exporting";
}

TEST_F(ApplianceNetwork, TwentyPercentOfMeshChunksLostAreResentOnSignedRequests) {
  make_key();
  const std::string config = write_appliance_files(
      scene_, {.commands = true, .buttons = press("start_stop", scene_.start_ms) + press("start_stop", scene_.stop_ms)},
      dir_);
  const std::string preload = "LD_PRELOAD=" + shell_quote(kDropShim) + " ";
  const CommandResult r = run_in_private_netns(live_scan_script(config, preload, true), dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(text("run.rc"), "0\n") << text("run.err");
  EXPECT_EQ(text("live.rc"), "0\n") << text("live.err");
  EXPECT_NE(text("live.out").find("resend mesh "), std::string::npos) << without_status_lines(text("live.out"));
  expect_same_files_as_export("live");
  // The resent chunks went over the network too, so the log holds every chunk.
  std::string replay_out;
  ASSERT_EQ(scanmon_log("all.lcmlog", "replay", replay_out), "");
  expect_same_files_as_export("replay");
}

// A signed START from scanmon is obeyed; an unsigned STOP during the scan, and the START
// replayed from lcm-logger's file by lcm-logplayer once the scan is done, are rejected and named
// in the appliance's log and change nothing; a signed STOP finishes the one scan, which is
// exported.
TEST_F(ApplianceNetwork, ReplayedAndUnsignedCommandsAreRejectedAndTheScanIsKept) {
  make_key();
  const std::string config = write_appliance_files(scene_, {.commands = true, .buttons = ""}, dir_);
  const std::string url = shell_quote(kNetnsListenerUrl);
  const std::string scanmon = shell_quote(kScanmon);
  std::string s;
  s += "lcm-logger -q -f -c SCANFORGE_COMMAND --lcm-url=" + url + " commands.lcmlog >logger.out 2>&1 &\nLOGGER=$!\n";
  s += "( " + scanmon + " --lcm " + url +
       " --mesh-dir live --until-meshes 2 --timeout 40 >watch.out 2>watch.err & echo $! >watch.pid; wait $!; echo $? "
       ">watch.rc ) &\n";
  s += "sleep 0.7\n";
  s += "( " + shell_quote(SF_SCANFORGE_BIN) + " run --config " + shell_quote(config) +
       " >run.out 2>run.err & echo $! >run.pid; wait $!; echo $? >run.rc ) &\n";
  s += "sleep 2\n";
  s += scanmon + " --lcm " + url + " --send start >unkeyed.out 2>unkeyed.err; echo $? >unkeyed.rc\n";
  s += scanmon + " --lcm " + url +
       " --send start --key command.key --sender laptop >start.out 2>&1; echo $? >start.rc\n";
  s += "sleep 1\nkill -INT $LOGGER; wait $LOGGER\n";
  // Each rejected command comes when an obeyed one would change the state: the unsigned STOP
  // during the scan, the replayed START once it is idle again. What run.out shows then counts.
  s += shell_quote(kUnsignedPublisher) + " " + url + " stop >unsigned.out 2>&1; echo $? >unsigned.rc\n";
  s += "sleep 0.7\ncp run.out after_unsigned_stop.out\n";
  s += scanmon + " --lcm " + url + " --send stop --key command.key --sender laptop >stop.out 2>&1; echo $? >stop.rc\n";
  s += "while [ ! -e watch.rc ] && [ ! -e run.rc ]; do sleep 0.1; done\n";
  s += "lcm-logplayer --lcm-url=" + url + " commands.lcmlog >player.out 2>&1; echo $? >player.rc\n";
  s += "sleep 1\nkill -TERM $(cat run.pid) 2>/dev/null\n";
  s += "while [ ! -e run.rc ]; do sleep 0.1; done\n";
  s += "[ -e watch.rc ] || kill -TERM $(cat watch.pid)\nwhile [ ! -e watch.rc ]; do sleep 0.1; done\n";
  const CommandResult r = run_in_private_netns(s, dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  EXPECT_EQ(text("unkeyed.rc"), "1\n") << "scanmon never sends an unsigned command";
  EXPECT_NE(text("unkeyed.err").find("--send needs --key FILE"), std::string::npos) << text("unkeyed.err");
  EXPECT_EQ(text("start.rc"), "0\n") << text("start.out");
  EXPECT_EQ(text("player.rc"), "0\n") << text("player.out");
  EXPECT_EQ(text("unsigned.rc"), "0\n") << text("unsigned.out");
  EXPECT_EQ(text("stop.rc"), "0\n") << text("stop.out");
  EXPECT_EQ(text("run.rc"), "0\n") << text("run.err");

  const std::string run_err = text("run.err");
  EXPECT_NE(run_err.find("replayed"), std::string::npos) << run_err;
  EXPECT_NE(run_err.find("unsigned"), std::string::npos) << run_err;
  // Had the unsigned STOP been obeyed, the scan would have been finishing before the signed
  // STOP; had the replayed START been, a second scan would have begun in idle.
  const std::string after_unsigned = text("after_unsigned_stop.out");
  EXPECT_NE(after_unsigned.find("state idle -> scanning"), std::string::npos) << after_unsigned;
  EXPECT_EQ(after_unsigned.find("-> finalizing"), std::string::npos) << "the unsigned STOP was obeyed:\n"
                                                                     << after_unsigned;
  const std::string run_out = text("run.out");
  std::size_t scans_begun = 0;
  for (std::size_t at = run_out.find("state idle -> scanning"); at != std::string::npos;
       at = run_out.find("state idle -> scanning", at + 1))
    ++scans_begun;
  EXPECT_EQ(scans_begun, 1u) << "the replayed START was obeyed:\n" << run_out;
  EXPECT_NE(run_out.find("state exporting -> idle"), std::string::npos) << run_out;
  std::vector<std::string> states = without_lost_tracking(states_printed(text("watch.out")));
  if (states.size() + 1 == kOneScan.size()) states.push_back("idle");  // it left once it had the files
  EXPECT_EQ(states, kOneScan) << without_status_lines(text("watch.out"));
  EXPECT_EQ(text("watch.rc"), "0\n") << text("watch.err");
  expect_same_files_as_export("live");
}

}  // namespace
}  // namespace sf::testing
