#pragma once
// Runs the scanforge binary as a user would, capturing exit code, stdout and stderr.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace sf::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// A fresh, empty directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() / (std::string("scanforge-") + info->test_suite_name() + "-" +
                                                      info->name() + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// Runs in dir, so that default outputs (scan.ply) land there, never in the source tree. args
// are appended to the binary's path as they are (quote them yourself); prefix goes before
// everything, for shell set-up such as ulimit.
inline CommandResult run_scanforge(const std::string& args, const TempDir& dir, const std::string& prefix = "") {
  const std::string out = dir / "stdout.txt";
  const std::string err = dir / "stderr.txt";
  const std::string command = prefix + "cd '" + dir.path().string() + "' && " + std::string(SF_SCANFORGE_BIN) + " " +
                              args + " >" + out + " 2>" + err;
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

inline int count_lines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

// ATE RMSE in metres from the TUM benchmark's own tool (../shared/tools/ate.py); -1 if it
// printed none.
inline double ate_from_tool(const std::string& truth, const std::string& estimate, const TempDir& dir) {
  const std::string out = dir / "ate.txt";
  const std::string command =
      "python3 " + std::string(SF_SOURCE_DIR) + "/../shared/tools/ate.py " + truth + " " + estimate + " > " + out;
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(out);
  std::string key;
  double value = -1;
  while (in >> key)
    if (key == "ate_rmse_m") in >> value;
  return value;
}

}  // namespace sf::testing
