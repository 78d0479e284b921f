#include <unistd.h>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/appliance/export_naming.hpp"

namespace sf::fw::app {
namespace {

namespace fs = std::filesystem;

class ExportNaming : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("scanforge-naming-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void touch(const std::string& name) { std::ofstream(dir_ / name) << "x"; }
  fs::path dir_;
};

TEST_F(ExportNaming, BaseNameIsLocalTimeToTheSecond) {
  const char* old_tz = std::getenv("TZ");
  const std::string saved = old_tz ? old_tz : "";
  setenv("TZ", "UTC", 1);
  tzset();
  EXPECT_EQ(scan_base_name(static_cast<std::time_t>(1797447901)), "scan-20261216-190501");
  setenv("TZ", "CET-1", 1);  // one hour east of UTC
  tzset();
  EXPECT_EQ(scan_base_name(static_cast<std::time_t>(1797447901)), "scan-20261216-200501");
  if (old_tz) setenv("TZ", saved.c_str(), 1);
  else unsetenv("TZ");
  tzset();
  EXPECT_TRUE(std::regex_match(scan_base_name(std::time(nullptr)), std::regex("scan-[0-9]{8}-[0-9]{6}")));
}

TEST_F(ExportNaming, AFreeNameIsKept) {
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::ply, MeshFormat::stl}), "scan-1");
}

TEST_F(ExportNaming, AClashWithAnyFormatTakesTheNextSuffix) {
  touch("scan-1.stl");  // only the STL of an earlier scan: its PLY name is taken too
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::ply, MeshFormat::stl}), "scan-1-2");
  touch("scan-1-2.ply");
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::ply, MeshFormat::stl}), "scan-1-3");
  // A format not exported does not clash.
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::obj}), "scan-1");
}

TEST_F(ExportNaming, NoNameWhenEverySuffixIsTaken) {
  // base and base-2 .. base-9998 held, base-9999 on disk: nothing is free, and the answer must
  // not be a taken name (the atomic rename would replace that earlier scan).
  std::vector<std::string> reserved{"scan-1"};
  for (int n = 2; n <= 9998; ++n) reserved.push_back("scan-1-" + std::to_string(n));
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::ply}, reserved), "scan-1-9999");
  touch("scan-1-9999.ply");
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::ply}, reserved), "");
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::stl}, reserved), "scan-1-9999");
}

TEST_F(ExportNaming, NamesHeldByUnwrittenScansAreTaken) {
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::ply}, {"scan-1", "scan-1-2"}), "scan-1-3");
}

TEST_F(ExportNaming, ADanglingSymlinkIsANameInUse) {
  fs::create_symlink(dir_ / "nowhere", dir_ / "scan-1.ply");
  EXPECT_EQ(free_export_base(dir_.string(), "scan-1", {MeshFormat::ply}), "scan-1-2");
}

TEST_F(ExportNaming, Extensions) {
  EXPECT_STREQ(extension_of(MeshFormat::ply), "ply");
  EXPECT_STREQ(extension_of(MeshFormat::stl), "stl");
  EXPECT_STREQ(extension_of(MeshFormat::obj), "obj");
}

}  // namespace
}  // namespace sf::fw::app
