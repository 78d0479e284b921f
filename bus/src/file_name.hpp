#pragma once
// What makes a mesh chunk's file_name safe to write under a directory on the laptop.
#include <string_view>

#include "base/quote.hpp"

namespace sf::bus {

inline constexpr std::size_t kMaxFileNameBytes = 255;

// nullptr when name is a plain base name; otherwise what is wrong with it.
inline const char* file_name_problem(std::string_view name) {
  if (name.empty()) return "is empty";
  if (name.size() > kMaxFileNameBytes) return "is longer than 255 bytes";
  if (name == "." || name == "..") return "is not a file's name";
  for (const char c : name) {
    if (c == '/') return "has a '/' (it must be a base name)";
    // A newline or escape in a name would split or repaint a terminal line and a log line.
    if (sf::is_control_byte(c)) return "has a control character";
  }
  return nullptr;
}

}  // namespace sf::bus
