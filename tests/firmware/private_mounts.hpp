#pragma once
// For the appliance's fault tests: a fresh directory per test, and for faults that need a mount
// of their own (a full tmpfs, a read-only bind mount) a forked child in a private mount
// namespace, as `unshare -rm` makes one, that reports what it found wrong as text.
#include <sched.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include <gtest/gtest.h>

namespace sf::testing {

// An empty PREFIX<test name>-<pid>/scans under the temp directory (removed first); its path.
inline std::filesystem::path fresh_test_dir(const std::string& prefix) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      (prefix + ::testing::UnitTest::GetInstance()->current_test_info()->name() + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "scans");
  return dir;
}

// What a scenario in a child process found wrong, one line each ("" = nothing).
struct Checks {
  std::string failures;
  bool check(bool ok, const std::string& what) {
    if (!ok) failures += what + "\n";
    return ok;
  }
};

inline bool write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  return static_cast<bool>(out);
}

// Runs body in a forked child inside a private mount namespace (root: CLONE_NEWNS; otherwise a
// user namespace too, as `unshare -rm`). Returns the child's failures, or "SKIP: why".
inline std::string in_private_mounts(const std::function<std::string()>& body) {
  int fds[2];
  if (::pipe(fds) != 0) return "pipe failed";
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    std::string result;
    const uid_t uid = geteuid();
    const gid_t gid = getegid();
    int flags = CLONE_NEWNS | (uid == 0 ? 0 : CLONE_NEWUSER);
    if (unshare(flags) != 0) {
      result = std::string("SKIP: unshare(") + (uid == 0 ? "CLONE_NEWNS" : "CLONE_NEWUSER|CLONE_NEWNS") +
               ") is not permitted here: " + std::strerror(errno);
    } else {
      if (uid != 0) {
        write_file("/proc/self/setgroups", "deny");
        write_file("/proc/self/uid_map", "0 " + std::to_string(uid) + " 1");
        write_file("/proc/self/gid_map", "0 " + std::to_string(gid) + " 1");
      }
      if (mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0)
        result = std::string("SKIP: cannot make / private in the new namespace: ") + std::strerror(errno);
      else result = body();
    }
    (void)!write(fds[1], result.data(), result.size());
    close(fds[1]);
    _exit(0);
  }
  close(fds[1]);
  std::string out;
  char buffer[4096];
  ssize_t n;
  while ((n = read(fds[0], buffer, sizeof buffer)) > 0) out.append(buffer, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status)) return "the child died (signal " + std::to_string(WTERMSIG(status)) + ")\n" + out;
  return out;
}

inline void expect_clean(const std::string& result) {
  if (result.rfind("SKIP: ", 0) == 0) GTEST_SKIP() << result.substr(6);
  EXPECT_EQ(result, "");
}

}  // namespace sf::testing
