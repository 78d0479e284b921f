#include "firmware/config.hpp"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>

#include <toml++/toml.h>

#include "base/quote.hpp"
#include "config_toml.hpp"

namespace sf::fw {
namespace {

// The first byte the pre-scan refuses, or line 0 when there is none.
struct RefusedByte {
  int line = 0;  // 1-based
  char byte = 0;
};

// Refused before toml++ sees the text:
// - control characters but tab (and CR before LF): TOML allows none in any context, and a NUL
//   inside a string once made this scan and toml++ disagree on where the string ends;
// - non-ASCII outside comments: Debian's toml++ 3.3.0 reaches __builtin_unreachable (undefined
//   behaviour) on some non-ASCII code points wherever it classifies characters: bare keys,
//   table headers, escapes, the first character after a line-ending backslash (upstream issues
//   #190, #295; fuzz_config found the last two). Our string values are words, URIs and paths,
//   which must be ASCII (docs/appliance.md says so), so non-ASCII text is only legitimate in comments.
// Strings are tracked, so that a '#' inside one does not start a comment.
RefusedByte first_refused_byte(std::string_view text) {
  enum class State { normal, comment, basic, literal, multi_basic, multi_literal } state = State::normal;
  bool escaped = false;  // the previous byte was a backslash in a basic string
  int line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const auto rest = text.substr(i);
    if (c == '\n') {
      ++line;
      escaped = false;
      if (state == State::comment || state == State::basic || state == State::literal) state = State::normal;
      continue;
    }
    const bool crlf = c == '\r' && i + 1 < text.size() && text[i + 1] == '\n';
    if (is_control_byte(c) && c != '\t' && !crlf) return {line, c};
    if (state != State::comment && static_cast<unsigned char>(c) >= 0x80) return {line, c};
    if (escaped) {  // an escaped character cannot end the string
      escaped = false;
      continue;
    }
    switch (state) {
      case State::normal:
        if (c == '#') state = State::comment;
        else if (rest.starts_with("\"\"\"")) {
          state = State::multi_basic;
          i += 2;
        } else if (rest.starts_with("'''")) {
          state = State::multi_literal;
          i += 2;
        } else if (c == '"') state = State::basic;
        else if (c == '\'') state = State::literal;
        break;
      case State::comment: break;
      case State::basic:
        if (c == '\\') escaped = true;
        else if (c == '"') state = State::normal;
        break;
      case State::literal:
        if (c == '\'') state = State::normal;
        break;
      case State::multi_basic:
        if (c == '\\') escaped = true;
        else if (rest.starts_with("\"\"\"")) {
          state = State::normal;
          i += 2;
        }
        break;
      case State::multi_literal:
        if (rest.starts_with("'''")) {
          state = State::normal;
          i += 2;
        }
        break;
    }
  }
  return {};
}

const char* const kSections[] = {"pipeline", "compute", "preprocess", "icp", "volume", "raycast"};

constexpr std::pair<const char*, pipe::KernelEngine> kEngines[] = {{"fixed", pipe::KernelEngine::fixed},
                                                                   {"float-ref", pipe::KernelEngine::float_ref}};

void read_all(const toml::table& root, const std::string& source, pipe::PipelineConfig& c, std::string& error) {
  {
    TableReader r(root["pipeline"].as_table(), "pipeline", source, error);
    r.choice("kernels", c.kernels, kEngines);
    r.real("deadline_ms", c.deadline.budget_ms, 1.0, 10000.0);
    r.reject_unknown_keys();
  }
  {
    TableReader r(root["compute"].as_table(), "compute", source, error);
    r.integer("width", c.compute_width, 16, 4096);
    r.integer("height", c.compute_height, 16, 4096);
    r.reject_unknown_keys();
  }
  {
    auto& p = c.preprocess;
    TableReader r(root["preprocess"].as_table(), "preprocess", source, error);
    r.real("min_depth_m", p.min_depth_m, 0.0, 20.0);
    r.real("max_depth_m", p.max_depth_m, 0.01, 20.0);
    r.integer("roi_left", p.roi_left, 0, 4096);
    r.integer("roi_top", p.roi_top, 0, 4096);
    r.integer("roi_right", p.roi_right, 0, 4096);
    r.integer("roi_bottom", p.roi_bottom, 0, 4096);
    r.integer("morph_close_radius", p.morph_close_radius, 0, 8);
    r.integer("erode_radius", p.erode_radius, 0, 8);
    r.integer("bilateral_radius", p.bilateral_radius, 0, 10);
    r.real("bilateral_sigma_space_px", p.bilateral_sigma_space_px, 0.1, 50.0);
    r.real("bilateral_sigma_depth_m", p.bilateral_sigma_depth_m, 0.0001, 1.0);
    r.boolean("undistort", p.undistort);
    r.reject_unknown_keys();
  }
  {
    auto& i = c.icp;
    TableReader r(root["icp"].as_table(), "icp", source, error);
    r.int_array("iterations", i.iterations_coarse_to_fine, 0, 100);
    r.real("distance_threshold_m", i.distance_threshold_m, 0.001, 1.0);
    r.real("angle_threshold_deg", i.angle_threshold_deg, 1.0, 90.0);
    r.real("max_residual_m", i.max_residual_m, 0.0001, 1.0);
    r.real("min_inlier_fraction", i.min_inlier_fraction, 0.0, 1.0);
    r.boolean("weight_by_depth_noise", i.weight_by_depth_noise);
    r.real("max_translation_per_frame_m", i.max_translation_per_frame_m, 0.001, 10.0);
    r.real("max_rotation_per_frame_deg", i.max_rotation_per_frame_deg, 0.1, 180.0);
    r.reject_unknown_keys();
  }
  {
    auto& v = c.volume;
    TableReader r(root["volume"].as_table(), "volume", source, error);
    r.vector3("resolution", v.resolution, 8, 1024, true);
    r.vector3("size_m", v.size_m, 0.05, 20.0, false);
    r.real("truncation_m", v.truncation_m, 0.0001, 1.0);
    r.integer("max_weight", v.max_weight, 1, 255);
    r.vector3("first_camera_at", v.first_camera_at, -10.0, 10.0, false);
    r.reject_unknown_keys();
  }
  {
    TableReader r(root["raycast"].as_table(), "raycast", source, error);
    r.real("step_fraction_of_truncation", c.raycast.step_fraction_of_truncation, 0.05, 1.0);
    r.reject_unknown_keys();
  }
}

// The volume must fit a Raspberry-Pi-class board's memory with room to spare.
constexpr double kMaxVolumeMiB = 1024.0;

// Rules between keys, checked after each key is known to be in its own range.
bool check_consistency(const pipe::PipelineConfig& c, const std::string& source, std::string& error) {
  if (c.preprocess.min_depth_m >= c.preprocess.max_depth_m) {
    error = source + ": preprocess.min_depth_m must be less than preprocess.max_depth_m";
    return false;
  }
  const double volume_mib = c.volume.resolution.cast<double>().prod() * 3.0 / (1024.0 * 1024.0);
  if (volume_mib > kMaxVolumeMiB) {
    std::ostringstream text;
    text << source << ": volume.resolution " << c.volume.resolution.x() << "x" << c.volume.resolution.y() << "x"
         << c.volume.resolution.z() << " needs " << volume_mib << " MiB, over the " << kMaxVolumeMiB << " MiB limit";
    error = text.str();
    return false;
  }
  if (c.icp.iterations_coarse_to_fine.back() < 1) {
    error = source + ": icp.iterations: the last (finest) level needs at least 1 iteration";
    return false;
  }
  const float voxel = (c.volume.size_m.cwiseQuotient(c.volume.resolution.cast<float>())).maxCoeff();
  if (c.volume.truncation_m < voxel) {
    std::ostringstream text;
    text << source << ": volume.truncation_m = " << c.volume.truncation_m << " is smaller than one voxel (" << voxel
         << " m)";
    error = text.str();
    return false;
  }
  return true;
}

}  // namespace

bool check_sections(const toml::table& root, const std::string& source, std::span<const char* const> more_sections,
                    std::string& error) {
  for (const auto& [key, node] : root) {
    bool known = is_pipeline_section(key.str());
    for (const char* section : more_sections) known = known || key.str() == section;
    if (!known) {
      error = source + ": unknown key '" + printable(key.str()) + "'";
      return false;
    }
    if (!node.is_table()) {
      error = source + ": '" + printable(key.str()) + "' must be a table ([" + printable(key.str()) + "])";
      return false;
    }
  }
  return true;
}

bool is_pipeline_section(std::string_view name) {
  for (const char* section : kSections)
    if (name == section) return true;
  return false;
}

bool read_pipeline_sections(const toml::table& root, const std::string& source, pipe::PipelineConfig& config,
                            std::string& error) {
  pipe::PipelineConfig loaded = config;
  read_all(root, source, loaded, error);
  if (!error.empty() || !check_consistency(loaded, source, error)) return false;
  config = loaded;
  return true;
}

bool parse_toml(const std::string& toml_text, const std::string& file_name, toml::table& root, std::string& error) {
  error.clear();
  const std::string source_name = printable(file_name);  // every message starts with it
  if (const RefusedByte refused = first_refused_byte(toml_text); refused.line > 0) {
    const auto byte = static_cast<unsigned char>(refused.byte);
    std::string what = "non-ASCII character outside a comment (no key or value here is non-ASCII)";
    if (byte < 0x80) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", byte);
      what = std::string("control character ") + hex + " (TOML allows only tab)";
    }
    error = source_name + ":" + std::to_string(refused.line) + ": " + what;
    return false;
  }
  try {
    root = toml::parse(toml_text, file_name);  // Debian's toml++ is built with exceptions
  } catch (const toml::parse_error& e) {
    error = source_name + ":" + std::to_string(e.source().begin.line) + ":" + std::to_string(e.source().begin.column) +
            ": " + printable(e.description());
    return false;
  }
  return true;
}

bool parse_config(const std::string& toml_text, const std::string& file_name, pipe::PipelineConfig& config,
                  std::string& error) {
  toml::table root;
  if (!parse_toml(toml_text, file_name, root, error)) return false;
  const std::string source_name = printable(file_name);
  if (!check_sections(root, source_name, {}, error)) return false;
  return read_pipeline_sections(root, source_name, config, error);
}

bool read_config_file(const std::string& path, std::string& text, std::string& error) {
  const std::string name = printable(path);
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) {
    error = "cannot read config " + name + ": not a regular file";
    return false;
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    error = "cannot read config " + name + ": " + std::strerror(errno);
    return false;
  }
  std::ostringstream content;
  content << file.rdbuf();
  if (file.bad()) {
    error = "cannot read config " + name + ": read error";
    return false;
  }
  text = content.str();
  return true;
}

bool load_config(const std::string& path, pipe::PipelineConfig& config, std::string& error) {
  std::string text;
  if (!read_config_file(path, text, error)) return false;
  return parse_config(text, path, config, error);
}

}  // namespace sf::fw
