// scanmon's command line as a user meets it: errors are one line and exit 1, keys are made
// private, and --log reads a file written with LCM's own log writer, malformed messages and
// all.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <regex>
#include <scanforge/status_t.hpp>

#include "run_command.hpp"

namespace sf::testing {
namespace {

#ifdef SF_SCANMON_BIN
constexpr const char* kScanmon = SF_SCANMON_BIN;
#else
constexpr const char* kScanmon = nullptr;
#endif

class ScanmonCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kScanmon == nullptr) GTEST_SKIP() << "scanmon is built in host non-sanitizer builds only";
  }
  CommandResult scanmon(const std::string& args) {
    const std::string out = dir_ / "out.txt", err = dir_ / "err.txt";
    const std::string command =
        "cd '" + dir_.path().string() + "' && " + kScanmon + " " + args + " >" + out + " 2>" + err;
    const int status = std::system(command.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read_text(out), read_text(err)};
  }
  TempDir dir_;
};

void expect_one_line_error(const CommandResult& r, const std::string& says) {
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
}

TEST_F(ScanmonCli, BadCommandLinesAreOneLineErrors) {
  expect_one_line_error(scanmon(""), "give exactly one of --lcm URL and --log FILE");
  { std::ofstream(dir_ / "x.lcmlog") << ""; }
  expect_one_line_error(scanmon("--lcm memq:// --log x.lcmlog"), "give exactly one of --lcm URL and --log FILE");
  expect_one_line_error(scanmon("--log missing.lcmlog"), "missing.lcmlog");
  expect_one_line_error(scanmon("--lcm memq:// --send start"), "--send needs --key FILE");
  expect_one_line_error(scanmon("--lcm memq:// --send launch --key k"), "launch");
  expect_one_line_error(scanmon("--lcm memq:// --until-meshes 0"), "--until-meshes");
  { std::ofstream(dir_ / "a-file") << "not a directory"; }
  expect_one_line_error(scanmon("--lcm memq:// --mesh-dir a-file/meshes"), "cannot create --mesh-dir 'a-file/meshes'");
  expect_one_line_error(scanmon("--lcm memq:// --save-previews a-file"), "cannot create --save-previews 'a-file'");
}

TEST_F(ScanmonCli, MissingOutputDirectoriesAreMadeAsTheApplianceMakesItsExportDir) {
  { lcm::LogFile log(dir_ / "empty.lcmlog", "w"); }
  const CommandResult r = scanmon("--log empty.lcmlog --mesh-dir new/meshes --save-previews new/previews");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::is_directory(dir_ / "new/meshes"));
  EXPECT_TRUE(std::filesystem::is_directory(dir_ / "new/previews"));
}

TEST_F(ScanmonCli, MakeKeyWritesAPrivateKeyAndNeverOverwrites) {
  const CommandResult made = scanmon("--make-key k.key");
  ASSERT_EQ(made.exit_code, 0) << made.err;
  struct stat info {};
  ASSERT_EQ(::stat((dir_ / "k.key").c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600u);
  EXPECT_TRUE(std::regex_match(read_text(dir_ / "k.key"), std::regex("[0-9a-f]{64}\n")));
  const std::string first = read_text(dir_ / "k.key");
  EXPECT_EQ(scanmon("--make-key k.key").exit_code, 1);
  EXPECT_EQ(read_text(dir_ / "k.key"), first);
  // A key others may read is refused, naming the file.
  ::chmod((dir_ / "k.key").c_str(), 0644);
  const CommandResult r = scanmon("--lcm memq:// --send start --key k.key");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("k.key"), std::string::npos) << r.err;
}

TEST_F(ScanmonCli, LogModeCountsMalformedMessagesAndSummarisesEveryChannel) {
  {
    lcm::LogFile log(dir_ / "t.lcmlog", "w");
    ASSERT_TRUE(log.good());
    scanforge::status_t status{};
    status.tracking = 2;
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(status.getEncodedSize()));
    std::uint8_t garbage[5] = {9, 9, 9, 9, 9};
    for (int i = 0; i < 21; ++i) {
      status.state = static_cast<std::int8_t>(i < 10 ? 1 : 2);  // idle, then scanning
      status.seq = i;
      status.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
      lcm::LogEvent event{i, 1'000'000 + i * 100'000, "SCANFORGE_STATUS", static_cast<std::int32_t>(bytes.size()),
                          bytes.data()};
      ASSERT_EQ(log.writeEvent(&event), 0);
    }
    lcm::LogEvent bad{21, 1'500'000, "SCANFORGE_PREVIEW", sizeof(garbage), garbage};
    ASSERT_EQ(log.writeEvent(&bad), 0);
    lcm::LogEvent other{22, 1'600'000, "SOMEONE_ELSE", sizeof(garbage), garbage};
    ASSERT_EQ(log.writeEvent(&other), 0);
  }
  const CommandResult r = scanmon("--log t.lcmlog --summary");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("state idle\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("state idle -> scanning\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nSCANFORGE_PREVIEW 1 0.00\nSCANFORGE_STATUS 21 10.00\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("SOMEONE_ELSE"), std::string::npos) << "only SCANFORGE_* channels";
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("malformed SCANFORGE_PREVIEW message"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sf::testing
