#include "firmware/cli_args.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <system_error>

namespace sf::fw {
namespace {

std::string_view trimmed(std::string_view text) {
  const std::size_t first = text.find_first_not_of(' ');
  if (first == std::string_view::npos) return {};
  return text.substr(first, text.find_last_not_of(' ') - first + 1);
}

// The whole of text as one number of type T; from_chars takes no sign but '-', no spaces,
// no hex without being asked, and reports overflow.
template <typename T>
bool whole_number(std::string_view text, T& out) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return !text.empty() && ec == std::errc{} && ptr == end;
}

}  // namespace

std::string parse_positive_integer(std::string_view text, std::uint64_t& out) {
  std::uint64_t value = 0;
  if (!whole_number(text, value) || value == 0) return "must be a positive whole number";
  out = value;
  return {};
}

std::string parse_positive_number(std::string_view text, double& out) {
  double value = 0;
  if (!whole_number(text, value) || !std::isfinite(value) || value <= 0) return "must be a positive number";
  out = value;
  return {};
}

std::string parse_intrinsics(std::string_view text, IntrinsicsArg& out) {
  constexpr const char* kExpected = "expected fx,fy,cx,cy with fx and fy positive (pixels)";
  std::array<float, 4> values{};
  std::size_t count = 0;
  while (true) {
    const std::size_t comma = text.find(',');
    if (count == values.size() || !whole_number(trimmed(text.substr(0, comma)), values[count]) ||
        !std::isfinite(values[count]))
      return kExpected;
    ++count;
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
  }
  const auto focal = [](float f) { return std::isnormal(f) && f > 0; };  // 1/f must be finite
  if (count != values.size() || !focal(values[0]) || !focal(values[1])) return kExpected;
  out = {values[0], values[1], values[2], values[3]};
  return {};
}

}  // namespace sf::fw
