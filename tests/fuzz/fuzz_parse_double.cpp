// Fuzzes sf::hal::replay::parse_double, the number parser of every replay text file.
// Invariant: a token it accepts is one that strtod reads whole, to the same value.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "fuzz_common.hpp"
#include "hal/replay/replay_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view token(reinterpret_cast<const char*>(data), size);
  double value = 0;
  if (!sf::hal::replay::parse_double(token, value)) return 0;

  sf::fuzz::check(!token.empty(), "parse_double accepted an empty token");
  sf::fuzz::check(token.find('\0') == std::string_view::npos, "parse_double accepted a NUL byte", token);
  sf::fuzz::check(token.find_first_of(" \t\r\n\v\f") == std::string_view::npos, "parse_double accepted whitespace",
                  token);
  const std::string text(token);
  char* end = nullptr;
  const double reference = std::strtod(text.c_str(), &end);
  sf::fuzz::check(end == text.c_str() + text.size(), "parse_double accepted a token strtod does not read whole", token);
  const bool same = (std::isnan(value) && std::isnan(reference)) || value == reference;
  sf::fuzz::check(same, "parse_double and strtod disagree", token);
  return 0;
}
