#include "appliance_network.hpp"

#include <fstream>
#include <lcm/lcm-cpp.hpp>
#include <regex>
#include <sstream>

namespace sf::testing {

NetworkScene find_network_scene() {
  NetworkScene scene;
  const fs::path shared = fs::path(SF_SHARED_DATA_DIR) / "tum_fr1_rpy";
  if (fs::exists(shared / "depth.txt")) scene.sequence = shared;
  scene.stop_ms = scene.start_ms + 200 * 1000 / 30;
  return scene;
}

std::string press(const char* button, int at_ms) {
  return std::to_string(at_ms) + " " + button + " down\n" + std::to_string(at_ms + 100) + " " + button + " up\n";
}

std::string write_appliance_files(const NetworkScene& scene, const ApplianceSetup& setup, const TempDir& dir) {
  fs::create_directories(dir.path() / "export");
  { std::ofstream(dir / "buttons.txt") << setup.buttons; }
  std::ofstream config(dir / "appliance.toml");
  config << "[sensor]\nuri = \"tum:" << scene.sequence.string() << "\"\nrealtime = true\n\n"
         << "[buttons]\nbackend = \"script\"\nscript = \"" << (dir / "buttons.txt") << "\"\n\n"
         << "[leds]\nbackend = \"sim\"\nlog = \"" << (dir / "leds.log") << "\"\n\n"
         << "[export]\ndir = \"" << (dir / "export") << "\"\nformats = [\"ply\", \"stl\"]\n\n"
         << "[lcm]\nurl = \"" << kNetnsLcmUrl << "\"\nstatus_hz = 10.0\npreview_hz = 5.0\n\n"
         << "[commands]\nenabled = " << (setup.commands ? "true" : "false") << "\nkey_file = \""
         << (dir / "command.key") << "\"\n";
  return dir / "appliance.toml";
}

std::string without_status_lines(const std::string& scanmon_out) {
  std::istringstream lines(scanmon_out);
  std::string kept;
  for (std::string line; std::getline(lines, line);)
    if (line.find(" fps ") == std::string::npos) kept += line + "\n";
  return kept;
}

std::vector<std::string> states_printed(const std::string& scanmon_out) {
  static const std::regex first(R"(^state ([a-z_]+)$)");
  static const std::regex change(R"(^state ([a-z_]+) -> ([a-z_]+)$)");
  std::vector<std::string> states;
  std::istringstream lines(scanmon_out);
  std::smatch m;
  for (std::string line; std::getline(lines, line);) {
    if (std::regex_match(line, m, first)) states.push_back(m[1]);
    else if (std::regex_match(line, m, change)) states.push_back(m[2]);
  }
  return states;
}

std::vector<std::string> without_lost_tracking(const std::vector<std::string>& states) {
  std::vector<std::string> out;
  for (std::string s : states) {
    if (s == "lost_tracking") s = "scanning";
    if (out.empty() || out.back() != s) out.push_back(s);
  }
  return out;
}

std::map<std::string, ChannelSummary> summary_lines(const std::string& scanmon_out,
                                                    std::vector<std::string>& malformed) {
  static const std::regex summary(R"(^(SCANFORGE_[A-Z_]+) ([0-9]+) ([0-9]+\.[0-9]+)$)");
  std::map<std::string, ChannelSummary> out;
  std::istringstream lines(scanmon_out);
  std::smatch m;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("SCANFORGE_", 0) != 0) continue;
    if (!std::regex_match(line, m, summary)) {
      malformed.push_back(line);
      continue;
    }
    out[m[1]] = {std::stol(m[2]), std::stod(m[3])};
  }
  return out;
}

std::map<std::string, LoggedChannel> logged_channels(const std::string& log_path) {
  std::map<std::string, LoggedChannel> out;
  lcm::LogFile log(log_path, "r");
  if (!log.good()) return out;
  while (const lcm::LogEvent* event = log.readNextEvent()) {
    LoggedChannel& c = out[event->channel];
    if (c.messages > 0) c.max_gap_us = std::max(c.max_gap_us, event->timestamp - c.last_utime);
    else c.first_utime = event->timestamp;
    c.last_utime = event->timestamp;
    ++c.messages;
  }
  return out;
}

std::vector<std::string> file_names(const fs::path& dir) {
  std::vector<std::string> names;
  if (!fs::is_directory(dir)) return names;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

bool same_bytes(const fs::path& a, const fs::path& b) {
  return fs::exists(a) && fs::exists(b) && read_text(a) == read_text(b);
}

}  // namespace sf::testing
