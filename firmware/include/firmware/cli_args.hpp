#pragma once
// Values given on the command line: parsed strictly, so that a typo is an error naming the
// value, never a silently different scan. Each returns "" when the text is accepted, else what
// was expected (for the one-line error that CLI11 prints after the option's name).
#include <cstdint>
#include <string>
#include <string_view>

namespace sf::fw {

struct IntrinsicsArg {
  float fx = 0, fy = 0, cx = 0, cy = 0;
};

// "N": a whole number from 1 to 2^64-1, digits only.
std::string parse_positive_integer(std::string_view text, std::uint64_t& out);
// "S": a finite number above 0 (decimal or exponent form).
std::string parse_positive_number(std::string_view text, double& out);
// "fx,fy,cx,cy" in pixels, spaces allowed around each: fx and fy positive normal floats (1/f
// must be finite), cx and cy any finite floats.
std::string parse_intrinsics(std::string_view text, IntrinsicsArg& out);

}  // namespace sf::fw
