#include "base/env.hpp"

#include <cstdlib>
#include <string_view>

namespace sf {

bool env_flag(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' && std::string_view(value) != "0";
}

std::int64_t env_integer(const char* name, std::int64_t fallback) {
  const char* value = std::getenv(name);
  if (value == nullptr || *value == '\0') return fallback;
  char* end = nullptr;
  const long long parsed = std::strtoll(value, &end, 10);
  return end != nullptr && *end == '\0' && parsed >= 0 ? parsed : fallback;
}

}  // namespace sf
