#pragma once
// `scanforge run --config FILE`: the appliance's TOML (config/appliance.toml documents every key;
// docs/appliance.md, "Configuration", too). The pipeline's sections are those of `scan --config`.
// Unknown sections or keys and bad values are one-line errors naming the file and the key.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/mesh_export.hpp"
#include "hal/buttons.hpp"
#include "hal/leds.hpp"
#include "pipeline/config.hpp"

namespace sf::fw::app {

struct SensorSettings {
  std::string uri;              // [sensor] uri, as `scan --source` takes it (required)
  bool has_intrinsics = false;  // [sensor] intrinsics = [fx, fy, cx, cy]
  std::array<float, 4> intrinsics{};
  double depth_scale = 0.0;  // raw units per metre for image-file sources; 0: the source's
  // true: a file source is paced at 30 Hz and frames the pipeline cannot take are dropped, as
  // a live sensor's are. false: lossless, and a file source waits while no scan runs.
  bool realtime = true;
};

enum class ButtonsBackend { gpiod, script, fifo, stdin_lines };
struct ButtonsSettings {
  ButtonsBackend backend = ButtonsBackend::script;
  std::string chip = "gpiochip0";
  std::array<int, hal::kButtonCount> lines{-1, -1, -1};  // index hal::Button; -1: not wired
  bool active_low = true;
  bool pull_up = true;
  hal::ButtonTiming timing;
  std::string script;  // script: the file; fifo: the FIFO's path
};

enum class LedsBackend { gpiod, sim };
struct LedsSettings {
  LedsBackend backend = LedsBackend::sim;
  std::string chip = "gpiochip0";
  std::array<int, hal::kLedCount> lines{-1, -1, -1};  // index hal::Led
  bool active_low = false;
  std::string log;  // sim: where each change is written ("-": stdout; empty: nowhere)
};

struct ExportSettings {
  std::string dir;  // required
  std::vector<MeshFormat> formats{MeshFormat::ply, MeshFormat::stl};
};

struct LcmSettings {
  std::string url;  // empty: LCM's default (LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
  double status_hz = 10.0;
  double preview_hz = 5.0;  // 0: no previews
  bool mesh_zstd = false;
};

struct CommandSettings {
  bool enabled = false;
  std::string key_file;  // required when enabled
  double max_age_s = 30.0;
};

struct ApplianceConfig {
  SensorSettings sensor;
  pipe::PipelineConfig pipeline;
  ButtonsSettings buttons;
  LedsSettings leds;
  ExportSettings export_files;
  LcmSettings lcm;
  CommandSettings commands;
};

// On failure false, config untouched, error one line: "FILE: section.key ...".
bool parse_appliance_config(const std::string& toml_text, const std::string& file_name, ApplianceConfig& config,
                            std::string& error);
bool load_appliance_config(const std::string& path, ApplianceConfig& config, std::string& error);

const char* to_string(ButtonsBackend backend);
const char* to_string(LedsBackend backend);

}  // namespace sf::fw::app
