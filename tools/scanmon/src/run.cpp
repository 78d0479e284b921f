#include "scanmon/run.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <iostream>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <optional>
#include <utility>

#include "base/atomic_file.hpp"
#include "bus/command_auth.hpp"
#include "bus/lcm_bus.hpp"
#include "scanmon/command_sender.hpp"
#include "scanmon/monitor.hpp"

namespace sf::scanmon {
namespace {

constexpr const char* kChannels = "SCANFORGE_.*";
constexpr const char* kChannelPrefix = "SCANFORGE_";

volatile std::sig_atomic_t g_stop_requested = 0;
void request_stop(int) { g_stop_requested = 1; }

void stop_on_signals() {
  struct sigaction action {};
  action.sa_handler = request_stop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

MonitorOptions monitor_options(const Options& options) {
  MonitorOptions m;
  m.mesh_dir = options.mesh_dir;
  m.preview_dir = options.preview_dir;
  return m;
}

std::string sender_name(const Options& options) {
  return options.sender.empty() ? default_sender_name() : options.sender;
}

// The end of a run: the incomplete meshes, the summary, and whether --until-meshes was met.
int finish(const Options& options, Monitor& monitor, Console& console, std::ostream& out,
           const std::string& why_short) {
  console.finish();
  monitor.report_incomplete();
  if (options.summary)
    for (const std::string& line : monitor.channels().summary_lines()) out << line << '\n';
  out << std::flush;
  if (options.until_meshes > 0 && monitor.meshes_written() < options.until_meshes) {
    console.error("scanmon: " + why_short + " after " + std::to_string(monitor.meshes_written()) + " of " +
                  std::to_string(options.until_meshes) + " meshes");
    return 1;
  }
  return 0;
}

int make_key(const Options& options, Console& console) {
  if (Status made = bus::make_command_key(options.make_key); !made) {
    console.error("scanmon: " + made.message());
    return 1;
  }
  console.line("wrote command key " + options.make_key);
  return 0;
}

int send_one(const Options& options, Console& console) {
  bus::CommandKey key;
  if (Status loaded = bus::load_command_key(options.key_file, key); !loaded) {
    console.error("scanmon: " + loaded.message());
    return 1;
  }
  std::int8_t command = 0;
  if (!parse_command_name(options.send, command)) {
    console.error("scanmon: --send: unknown command '" + options.send + "' (start, stop or export)");
    return 1;
  }
  bus::LcmBus bus;
  if (Status opened = bus.open(options.lcm_url); !opened) {
    console.error("scanmon: " + opened.message());
    return 1;
  }
  CommandSender sender(bus, key, sender_name(options));
  if (Status sent = sender.send(command); !sent) {
    console.error("scanmon: " + sent.message());
    return 1;
  }
  console.line(std::string("sent ") + options.send + " as " + sender_name(options));
  return 0;
}

int run_live(const Options& options, Console& console, std::ostream& out) {
  std::optional<bus::CommandKey> key;
  if (!options.key_file.empty()) {
    key.emplace();
    if (Status loaded = bus::load_command_key(options.key_file, *key); !loaded) {
      console.error("scanmon: " + loaded.message());
      return 1;
    }
  }
  bus::LcmBus bus;
  if (Status opened = bus.open(options.lcm_url); !opened) {
    console.error("scanmon: " + opened.message());
    return 1;
  }
  std::unique_ptr<CommandSender> sender;
  if (key) sender = std::make_unique<CommandSender>(bus, *key, sender_name(options));
  Monitor monitor(monitor_options(options), console, sender.get());
  const Status subscribed =
      bus.subscribe(kChannels, [&](const std::string& channel, const void* data, std::size_t size,
                                   std::int64_t recv_utime) { monitor.on_message(channel, data, size, recv_utime); });
  if (!subscribed) {
    console.error("scanmon: " + subscribed.message());
    return 1;
  }
  stop_on_signals();
  const std::int64_t started_us = bus::wall_utime();
  const std::int64_t timeout_us = static_cast<std::int64_t>(options.timeout_s * 1e6);
  while (g_stop_requested == 0) {
    const Status handled = bus.handle(50);
    if (handled.code() == StatusCode::io_error && g_stop_requested == 0) {
      console.error("scanmon: " + handled.message());
      return 1;
    }
    const std::int64_t now_us = bus::wall_utime();
    monitor.poll(now_us);
    if (options.until_meshes > 0 && monitor.meshes_written() >= options.until_meshes) break;
    if (timeout_us > 0 && now_us - started_us >= timeout_us) break;
  }
  char timed_out[64];
  std::snprintf(timed_out, sizeof(timed_out), "timed out (--timeout %g s)", options.timeout_s);
  return finish(options, monitor, console, out, g_stop_requested != 0 ? "stopped by a signal" : timed_out);
}

int run_log(const Options& options, Console& console, std::ostream& out) {
  lcm::LogFile log(options.log_file, "r");
  if (!log.good()) {
    console.error("scanmon: cannot read LCM log " + options.log_file);
    return 1;
  }
  Monitor monitor(monitor_options(options), console);
  while (const lcm::LogEvent* event = log.readNextEvent()) {
    if (event->channel.rfind(kChannelPrefix, 0) != 0) continue;
    monitor.on_message(event->channel, event->data, static_cast<std::size_t>(event->datalen), event->timestamp);
    if (options.until_meshes > 0 && monitor.meshes_written() >= options.until_meshes) break;
  }
  return finish(options, monitor, console, out, "log " + options.log_file + " ended");
}

}  // namespace

int run(const Options& options, std::ostream& out, std::ostream& err) {
  const bool terminal = &out == &std::cout && ::isatty(STDOUT_FILENO) == 1;
  Console console(out, err, terminal && options.log_file.empty());
  if (!options.make_key.empty()) return make_key(options, console);
  if (!options.send.empty()) return send_one(options, console);
  // As the appliance does with export.dir: the output directories are made when missing.
  for (const auto& [dir, option] :
       {std::pair{options.mesh_dir, "--mesh-dir"}, {options.preview_dir, "--save-previews"}}) {
    if (dir.empty()) continue;
    if (Status made = create_output_directory(dir, option); !made) {
      console.error("scanmon: " + made.message());
      return 1;
    }
  }
  return options.log_file.empty() ? run_live(options, console, out) : run_log(options, console, out);
}

}  // namespace sf::scanmon
