#include "scanmon/options.hpp"

#include <CLI/CLI.hpp>
#include <iostream>

namespace sf::scanmon {
namespace {

// The combinations CLI11 cannot express; empty when the options make sense.
std::string conflict(const Options& o) {
  if (!o.make_key.empty()) {
    if (!o.lcm_url.empty() || !o.log_file.empty() || !o.send.empty())
      return "--make-key FILE stands alone (it only writes the key file)";
    return {};
  }
  if (o.lcm_url.empty() == o.log_file.empty()) return "give exactly one of --lcm URL and --log FILE";
  if (!o.send.empty()) {
    if (o.lcm_url.empty()) return "--send needs --lcm URL (commands go to the network, not into a log)";
    if (o.key_file.empty())
      return "--send needs --key FILE: the appliance obeys signed commands only, so an unsigned one is not sent";
  }
  if (!o.log_file.empty() && o.timeout_s > 0) return "--timeout applies to --lcm only (a log ends by itself)";
  return {};
}

}  // namespace

int parse_options(int argc, char** argv, Options& out) {
  CLI::App app{"scanmon: the scanforge appliance's laptop monitor (status, previews, meshes over LCM)", "scanmon"};
  app.add_option("--lcm", out.lcm_url, "listen on this LCM URL, e.g. udpm://239.255.76.67:7667?ttl=0");
  app.add_option("--log", out.log_file, "read an lcm-logger file instead of the network")->check(CLI::ExistingFile);
  app.add_option("--mesh-dir", out.mesh_dir, "reassemble meshes into this directory (made if missing)");
  app.add_option("--save-previews", out.preview_dir, "write previews as DIR/preview-NNNNNN.png (made if missing)");
  app.add_flag("--summary", out.summary, "at the end, one line per channel: CHANNEL MESSAGES RATE_HZ");
  app.add_option("--key", out.key_file, "command key file (64 hex digits): enables signed commands and resends");
  app.add_option("--sender", out.sender, "sender name in commands (default scanmon@HOSTNAME)");
  app.add_option("--send", out.send, "send one signed command and exit")
      ->check(CLI::IsMember({"start", "stop", "export"}));
  app.add_option("--make-key", out.make_key, "write a new random command key file (mode 0600) and exit");
  app.add_option("--until-meshes", out.until_meshes, "exit 0 once N meshes are written")->check(CLI::PositiveNumber);
  app.add_option("--timeout", out.timeout_s, "stop after S seconds (exit 1 if --until-meshes is not met)")
      ->check(CLI::PositiveNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "scanmon: " << e.what() << '\n';
    return 1;
  }
  if (const std::string problem = conflict(out); !problem.empty()) {
    std::cerr << "scanmon: " << problem << '\n';
    return 1;
  }
  return -1;
}

}  // namespace sf::scanmon
