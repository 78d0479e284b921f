#include "firmware/fail.hpp"

#include <cstdio>

namespace sf::fw {

int fail(const std::string& message) {
  std::fprintf(stderr, "scanforge: %s\n", message.c_str());
  return 1;
}

}  // namespace sf::fw
