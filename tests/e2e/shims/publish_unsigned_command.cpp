// A test publisher for the fault test: one SCANFORGE_COMMAND with no MAC, as a careless or
// hostile client would send (scanmon itself refuses to). Usage: URL start|stop|export
#include <sys/time.h>

#include <cstdio>
#include <cstring>
#include <lcm/lcm-cpp.hpp>
#include <scanforge/command_t.hpp>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s LCM_URL start|stop|export\n", argv[0]);
    return 1;
  }
  scanforge::command_t command{};
  if (std::strcmp(argv[2], "start") == 0) command.command = scanforge::command_t::START;
  else if (std::strcmp(argv[2], "stop") == 0) command.command = scanforge::command_t::STOP;
  else if (std::strcmp(argv[2], "export") == 0) command.command = scanforge::command_t::EXPORT;
  else {
    std::fprintf(stderr, "%s: unknown command '%s'\n", argv[0], argv[2]);
    return 1;
  }
  timeval now{};
  gettimeofday(&now, nullptr);
  command.utime = static_cast<int64_t>(now.tv_sec) * 1000000 + now.tv_usec;
  command.sender = "unsigned-test-publisher";
  command.nonce = command.utime;
  command.mac_size = 0;
  lcm::LCM lcm(argv[1]);
  if (!lcm.good() || lcm.publish("SCANFORGE_COMMAND", &command) != 0) {
    std::fprintf(stderr, "%s: cannot publish on %s\n", argv[0], argv[1]);
    return 1;
  }
  return 0;
}
