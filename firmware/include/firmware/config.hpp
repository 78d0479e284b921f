#pragma once
// Loads the pipeline configuration from TOML (documented in config/default.toml).
#include <string>

#include "pipeline/config.hpp"

namespace sf::fw {

// Fills config from the file; keys it leaves out keep their defaults. On failure returns false
// and sets error to one line naming the file and the key or value at fault.
bool load_config(const std::string& path, pipe::PipelineConfig& config, std::string& error);
// The same, from TOML text; source_name stands for the file in messages.
bool parse_config(const std::string& toml_text, const std::string& source_name, pipe::PipelineConfig& config,
                  std::string& error);

}  // namespace sf::fw
