#pragma once
// Quoting user input (URIs, paths, file content) inside a Status message, which must stay one
// line: control characters are escaped, so a newline in a URI or a file cannot split it.
// Error paths only (allocates).
#include <cstddef>
#include <string>
#include <string_view>

namespace sf {

// ASCII control characters: 0x00-0x1f and DEL. What escape_text escapes.
inline bool is_control_byte(char c) {
  const auto byte = static_cast<unsigned char>(c);
  return byte < 0x20 || byte == 0x7f;
}

// text with '\\' doubled, \n \r \t written as such, and every other control byte (0x00-0x1f,
// 0x7f) as \xNN. Bytes >= 0x80 are kept, so UTF-8 names print as they are.
inline std::string escape_text(std::string_view text) {
  constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    switch (c) {
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (is_control_byte(c)) {
          out += "\\x";
          out += kHex[byte >> 4];
          out += kHex[byte & 0xf];
        } else {
          out += c;
        }
    }
  }
  return out;
}

// escape_text of at most max_chars input characters, with "..." after a cut: for quoting lines
// of a file, which can be arbitrarily long.
inline std::string escape_text(std::string_view text, std::size_t max_chars) {
  std::string out = escape_text(text.substr(0, max_chars));
  if (text.size() > max_chars) out += "...";
  return out;
}

// 'text', escaped. Not named quoted(): std::quoted would be found by argument-dependent lookup.
inline std::string quote_text(std::string_view text) {
  std::string out;  // appended: GCC 12 warns falsely (-Wrestrict) on "'" + std::string
  out += '\'';
  out += escape_text(text);
  out += '\'';
  return out;
}

}  // namespace sf
