// scanforge: the board binary. Subcommands follow CONTRACTS.md.
#include <functional>
#include <iostream>
#include <new>
#include <string>
#include <string_view>
#include <utility>

#include <CLI/CLI.hpp>

#include "base/quote.hpp"
#include "firmware/appliance/run_appliance.hpp"
#include "firmware/cli_args.hpp"
#include "firmware/devices.hpp"
#include "firmware/record.hpp"
#include "firmware/scan.hpp"
#include "firmware/sources.hpp"

namespace {

using sf::fw::parse_positive_integer;
using sf::fw::parse_positive_number;

// CLI11's own range checks quote the whole double range; these say what is wanted. The text
// is quoted raw: main() escapes CLI11's whole message once.
template <typename T>
CLI::Validator strict(std::string (*parse)(std::string_view, T&), const char* name) {
  return CLI::Validator(
      [parse](std::string& text) -> std::string {
        T value{};
        const std::string expected = parse(text, value);
        return expected.empty() ? std::string{} : expected + ", got '" + text + "'";
      },
      name);
}

void add_scan_command(CLI::App& app, sf::fw::ScanOptions& scan) {
  CLI::App* cmd = app.add_subcommand("scan", "run the full pipeline on one source and write the results");
  cmd->add_option("--source", scan.source, "the source URI (default: the built-in synthetic scene); schemes below");
  cmd->add_option("--frames", scan.frames, "stop after N frames (default: all)")
      ->check(strict(parse_positive_integer, "N>0"));
  cmd->add_option("--intrinsics", scan.intrinsics, "fx,fy,cx,cy override, pixels at the source resolution");
  cmd->add_option("--depth-scale", scan.depth_scale, "raw units per metre for image-file sources (TUM: 5000)")
      ->check(strict(parse_positive_number, "S>0"));
  cmd->add_option("--config", scan.config_path, "TOML pipeline configuration (see config/default.toml)");
  cmd->add_option("--mesh", scan.mesh_path, "mesh output: .ply, .stl or .obj")->capture_default_str();
  cmd->add_option("--trajectory", scan.trajectory_path, "camera poses, TUM format, one line per frame");
  cmd->add_option("--stats", scan.stats_path, "JSON run report");
  cmd->add_flag("--realtime", scan.realtime,
                "pace a file source at the sensor's 30 Hz and drop frames like a live sensor "
                "(default: lossless, as fast as possible)");
  cmd->add_flag("--skip-bad-frames", scan.skip_bad_frames,
                "a replay drops a corrupt frame and goes on, counting it in the run report, as a live sensor "
                "does (default: a corrupt frame ends the scan, with partial outputs)");
  cmd->add_flag("--quiet", scan.quiet, "no progress line (it shows only when stderr is a terminal)");
  cmd->footer("Source schemes:\n" + sf::fw::source_schemes_help() +
              "\nExit code 0 on a complete scan. A run that fails (a bad frame, no surface, a full disk) exits 1 "
              "with one line per error on stderr, and writes what it has as NAME.partial.EXT beside the "
              "requested paths.");
}

void add_record_command(CLI::App& app, sf::fw::RecordOptions& record) {
  CLI::App* cmd =
      app.add_subcommand("record", "write what a source delivers, to scan it again later with other settings");
  cmd->add_option("--source", record.source, "the source URI, as for scan (openni2, oni:FILE, tum:DIR, ...)")
      ->required();
  cmd->add_option("--out", record.out, "the recording: an .oni file, or a directory for folder and fakenect")
      ->required();
  cmd->add_option("--format", record.format,
                  "oni | fakenect | folder (default: oni for openni2 and oni: sources, folder otherwise)")
      ->check(CLI::IsMember({"oni", "fakenect", "folder"}));
  cmd->add_option("--frames", record.frames, "stop after N frames (default: until the source ends)")
      ->check(strict(parse_positive_integer, "N>0"));
  cmd->add_option("--depth-scale", record.depth_scale, "raw units per metre for image-file sources (TUM: 5000)")
      ->check(strict(parse_positive_number, "S>0"));
  cmd->footer(
      "oni records through OpenNI2's own recorder and needs an OpenNI2 source; for tum:, folder: or synthetic: data "
      "run scanforge under tools/with-openni2-sim with --source openni2. The recording is renamed into place only "
      "when whole; a source that fails part-way leaves NAME.partial.EXT.");
}

void add_run_command(CLI::App& app, sf::fw::app::RunOptions& run) {
  CLI::App* cmd = app.add_subcommand("run", "appliance mode: buttons, LEDs, LCM and export (the systemd service)");
  cmd->add_option("--config", run.config_path, "the appliance's TOML (see config/appliance.toml)")->required();
  cmd->add_flag("--exit-when-idle", run.exit_when_idle,
                "exit 0 once the button script has run out, the appliance is idle and no scan waits for "
                "export (tests)");
  cmd->footer(
      "Runs until SIGTERM or SIGINT, which finish and export a scan in progress first, then exit 0. "
      "Exit code 1 with one line on stderr for a bad config, a device that cannot be opened, or a finished scan "
      "that could not be written before exit.");
}

// CLI11 would answer a subcommand it does not know with "A subcommand is required".
bool check_subcommand_known(const CLI::App& app, int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') return true;
  std::string known;
  bool found = false;
  for (const CLI::App* sub : app.get_subcommands(std::function<bool(const CLI::App*)>{})) {
    found = found || sub->get_name() == argv[1];
    known += (known.empty() ? "" : ", ") + sub->get_name();
  }
  if (!found)
    std::cerr << "scanforge: unknown subcommand " << sf::quote_text(argv[1]) << " (this build has " << known
              << "; see scanforge --help)\n";
  return found;
}

// The exit code for a command line CLI11 does not take, or -1 when it parsed.
int parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "scanforge: " << sf::escape_text(e.what()) << " (see scanforge --help)\n";
    return 2;
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scanforge: a standalone 3-D scanner (KinectFusion on a depth camera)"};
  app.require_subcommand(1);
  sf::fw::ScanOptions scan;
  sf::fw::RecordOptions record;
  sf::fw::app::RunOptions run;
  add_scan_command(app, scan);
  add_record_command(app, record);
  add_run_command(app, run);
  app.add_subcommand("devices", "list the sensors found on every enabled backend");

  if (!check_subcommand_known(app, argc, argv)) return 2;
  if (const int code = parse(app, argc, argv); code >= 0) return code;
  try {
    if (app.got_subcommand("scan")) return sf::fw::run_scan(scan);
    if (app.got_subcommand("record")) return sf::fw::run_record(record);
    if (app.got_subcommand("devices")) return sf::fw::run_devices();
    if (app.got_subcommand("run")) return sf::fw::app::run_appliance(run);
  } catch (const std::bad_alloc&) {
    std::cerr << "scanforge: out of memory (lower volume.resolution in the config)\n";
    return 1;
  }
  return 2;
}
