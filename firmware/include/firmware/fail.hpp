#pragma once
// How a subcommand gives up: one line on stderr, "scanforge: MESSAGE", and exit code 1.
#include <string>

namespace sf::fw {

int fail(const std::string& message);

}  // namespace sf::fw
