// sd_notify as systemd sees it: the real `scanforge run` process with NOTIFY_SOCKET on a unix
// datagram socket this test owns and WATCHDOG_USEC set. READY, STATUS and WATCHDOG arrive; with
// the stall hook (SCANFORGE_TEST_STALL_MS) the pings stop while the pipeline loop is stalled.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace sf::fw::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Notification {
  double at_s;  // since the process started
  std::string text;
};

class ApplianceWatchdog : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("scanforge-watchdog-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "buttons.txt") << "# no presses: the appliance idles until SIGTERM\n";
    std::ofstream(dir_ / "run.toml") << "[sensor]\nuri = \"synthetic:tabletop?frames=100000\"\n"
                                     << "[buttons]\nbackend = \"script\"\nscript = \""
                                     << (dir_ / "buttons.txt").string()
                                     << "\"\n[leds]\nbackend = \"sim\"\n[export]\ndir = \"" << (dir_ / "scans").string()
                                     << "\"\n[lcm]\nurl = \"memq://\"\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs scanforge until done(what it has sent) holds or max_s seconds have passed, then sends
  // SIGTERM, collecting what it sends to NOTIFY_SOCKET.
  std::vector<Notification> run(const std::function<bool(const std::vector<Notification>&)>& done, double max_s,
                                const std::vector<std::string>& extra_env, int& exit_code) {
    const std::string socket_path = (dir_ / "notify.sock").string();
    const int sock = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    EXPECT_GE(sock, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, socket_path.c_str(), sizeof addr.sun_path - 1);
    EXPECT_EQ(bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0) << std::strerror(errno);
    timeval timeout{0, 50000};
    setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);

    std::vector<std::string> env = {"NOTIFY_SOCKET=" + socket_path, "WATCHDOG_USEC=400000"};
    for (char** e = environ; *e; ++e) {
      const std::string entry = *e;
      if (entry.rfind("NOTIFY_SOCKET=", 0) != 0 && entry.rfind("WATCHDOG_", 0) != 0) env.push_back(entry);
    }
    for (const auto& e : extra_env) env.push_back(e);
    std::vector<char*> envp;
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    std::string bin = SF_SCANFORGE_BIN, sub = "run", opt = "--config", cfg = (dir_ / "run.toml").string();
    char* argv[] = {bin.data(), sub.data(), opt.data(), cfg.data(), nullptr};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string log = (dir_ / "out.txt").string();
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    pid_t pid = -1;
    const auto t0 = Clock::now();
    EXPECT_EQ(posix_spawn(&pid, bin.c_str(), &actions, nullptr, argv, envp.data()), 0);
    posix_spawn_file_actions_destroy(&actions);

    std::vector<Notification> got;
    bool terminated = false;
    for (;;) {
      const double t = std::chrono::duration<double>(Clock::now() - t0).count();
      if (!terminated && (t > max_s || done(got))) {
        kill(pid, SIGTERM);
        terminated = true;
      }
      if (t > max_s + 20) {
        kill(pid, SIGKILL);
        break;
      }
      char buffer[512];
      const ssize_t n = recv(sock, buffer, sizeof buffer, 0);
      if (n > 0) {
        std::string text(buffer, static_cast<std::size_t>(n));
        while (!text.empty() && text.back() == '\n') text.pop_back();
        got.push_back({std::chrono::duration<double>(Clock::now() - t0).count(), text});
      }
      int status = 0;
      if (terminated && waitpid(pid, &status, WNOHANG) == pid) {
        exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        pid = -1;
        break;
      }
    }
    if (pid > 0) waitpid(pid, nullptr, 0);
    close(sock);
    return got;
  }

  std::string output() const {
    std::ifstream in(dir_ / "out.txt");
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  fs::path dir_;
};

std::vector<double> pings(const std::vector<Notification>& got) {
  std::vector<double> out;
  for (const auto& n : got)
    if (n.text == "WATCHDOG=1") out.push_back(n.at_s);
  return out;
}

// The longest gap between two pings, and how many pings came after it.
std::pair<double, std::size_t> longest_gap(const std::vector<double>& times) {
  double gap = 0;
  std::size_t end = times.size();
  for (std::size_t i = 1; i < times.size(); ++i) {
    if (times[i] - times[i - 1] > gap) {
      gap = times[i] - times[i - 1];
      end = i;
    }
  }
  return {gap, times.size() - end};
}

TEST_F(ApplianceWatchdog, ReadyStatusAndRegularPings) {
  int exit_code = -1;
  const auto got =
      run([](const std::vector<Notification>& so_far) { return pings(so_far).size() >= 15; }, 20.0, {}, exit_code);
  EXPECT_EQ(exit_code, 0) << output();
  double ready_at = -1;
  bool idle = false;
  for (const auto& n : got) {
    if (n.text == "READY=1" && ready_at < 0) ready_at = n.at_s;
    idle = idle || n.text == "STATUS=idle";
  }
  ASSERT_GE(ready_at, 0.0) << "no READY=1\n" << output();
  EXPECT_TRUE(idle);
  // Every 200 ms (half of WATCHDOG_USEC) once the loop runs, until SIGTERM.
  std::vector<double> times;
  for (double t : pings(got))
    if (t >= ready_at) times.push_back(t);
  ASSERT_GE(times.size(), 5u) << output();
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_LT(times[i] - times[i - 1], 0.4) << "a ping came late";
}

TEST_F(ApplianceWatchdog, AStalledPipelineLoopStopsThePings) {
  int exit_code = -1;
  // Frame 30 of the synthetic camera (about 1 s in, at 30 Hz) stalls the loop for 2.5 s.
  const auto after_the_stall = [](const std::vector<Notification>& so_far) {
    const auto [gap, after] = longest_gap(pings(so_far));
    return gap > 2.0 && after >= 3;
  };
  const auto got =
      run(after_the_stall, 30.0, {"SCANFORGE_TEST_STALL_MS=2500", "SCANFORGE_TEST_STALL_AT_FRAME=30"}, exit_code);
  EXPECT_EQ(exit_code, 0) << output();
  EXPECT_NE(output().find("stalls for 2500 ms"), std::string::npos) << output();
  const auto times = pings(got);
  ASSERT_GE(times.size(), 4u) << output();
  const auto [gap, after] = longest_gap(times);
  // systemd would have restarted it: no ping for far more than WATCHDOG_USEC (0.4 s)...
  EXPECT_GT(gap, 2.0) << "pings went on while the loop was stalled";
  // ...and the pings came back when the loop did, before SIGTERM.
  EXPECT_GE(after, 3u) << "no pings after the stall";
  EXPECT_GE(times.size() - after, 2u) << "no pings before the stall";
}

}  // namespace
}  // namespace sf::fw::app
