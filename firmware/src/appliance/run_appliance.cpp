#include "firmware/appliance/run_appliance.hpp"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <utility>

#include "base/quote.hpp"
#include "bus/command_auth.hpp"
#include "firmware/appliance/appliance.hpp"
#include "firmware/appliance/open_later_sensor.hpp"
#include "firmware/backends.hpp"
#include "firmware/fail.hpp"
#include "firmware/sources.hpp"
#include "hal/sim/buttons_sim.hpp"
#include "hal/sim/leds_sim.hpp"

namespace sf::fw::app {
namespace {

// The kiosk waits for an unplugged camera as long as it takes, showing the wait in status.
constexpr hal::ReconnectPolicy kApplianceReconnectPolicy{100, 2000, 0};

std::atomic<Appliance*> g_appliance{nullptr};
static_assert(std::atomic<Appliance*>::is_always_lock_free);

void on_signal(int) {
  if (Appliance* appliance = g_appliance.load()) appliance->request_terminate();
}

Status open_buttons(const ButtonsSettings& b, std::unique_ptr<hal::Buttons>& out) {
  if (b.backend == ButtonsBackend::gpiod) return backends::open_gpiod_buttons(b, out);
  auto buttons = std::make_unique<hal::sim::ButtonsSim>(b.timing);
  if (Status s = buttons->open(b.backend == ButtonsBackend::stdin_lines ? "-" : b.script); !s) return s;
  out = std::move(buttons);
  return Status::ok();
}

Status open_leds(const LedsSettings& l, std::unique_ptr<hal::Leds>& out) {
  if (l.backend == LedsBackend::gpiod) return backends::open_gpiod_leds(l, out);
  auto leds = std::make_unique<hal::sim::LedsSim>();
  if (!l.log.empty()) {
    if (Status s = leds->open_log(l.log); !s) return s;
  }
  out = std::move(leds);
  return Status::ok();
}

}  // namespace

int run_appliance(const RunOptions& options) {
  ApplianceConfig config;
  std::string error;
  if (!load_appliance_config(options.config_path, config, error)) return fail(error);

  // Opened by the Appliance at boot: a sensor missing then is an ERROR it waits out, not an exit.
  SourceOptions source_options;
  source_options.raw_per_metre = config.sensor.depth_scale;
  OpenLaterSensor sensor(source_options, kApplianceReconnectPolicy);
  const bool live = is_live_source(config.sensor.uri);

  std::unique_ptr<hal::Buttons> buttons;
  if (Status s = open_buttons(config.buttons, buttons); !s) return fail("buttons: " + s.message());
  std::unique_ptr<hal::Leds> leds;
  if (Status s = open_leds(config.leds, leds); !s) return fail("leds: " + s.message());

  ApplianceRunOptions run;
  run.exit_when_idle = options.exit_when_idle;
  if (config.commands.enabled) {
    if (Status s = bus::load_command_key(config.commands.key_file, run.command_key); !s)
      return fail(escape_text(options.config_path) + ": commands.key_file: " + s.message());
  }

  Appliance appliance(config, {sensor, *buttons, *leds, hal::SteadyClock::instance(), live, true}, std::move(run));
  g_appliance = &appliance;
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);  // a closed stdout or LED log must not kill a scan
  const int code = appliance.run();
  g_appliance = nullptr;
  return code;
}

}  // namespace sf::fw::app
