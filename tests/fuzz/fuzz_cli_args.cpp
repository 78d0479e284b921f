// Fuzzes the command-line value parsers (--frames, --depth-scale, --intrinsics).
// Invariants: an accepted value is what the contract allows (digits only and above 0; finite
// and above 0; four finite floats with normal positive focal lengths), and a refused one leaves
// the output as it was and says what was expected.
#include <cmath>
#include <cstdint>
#include <string_view>

#include "firmware/cli_args.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  using namespace sf::fw;

  std::uint64_t n = 0;
  if (parse_positive_integer(text, n).empty()) {
    sf::fuzz::check(n > 0, "--frames accepted 0", text);
    sf::fuzz::check(text.find_first_not_of("0123456789") == std::string_view::npos, "--frames accepted a non-digit",
                    text);
  } else {
    sf::fuzz::check(n == 0, "a refused --frames changed the output", text);
  }

  double s = 0;
  if (parse_positive_number(text, s).empty()) {
    sf::fuzz::check(std::isfinite(s) && s > 0, "--depth-scale accepted a value that is not finite and positive", text);
  } else {
    sf::fuzz::check(s == 0, "a refused --depth-scale changed the output", text);
  }

  IntrinsicsArg k{1, 2, 3, 4};
  const std::string expected = parse_intrinsics(text, k);
  if (expected.empty()) {
    sf::fuzz::check(std::isnormal(k.fx) && k.fx > 0 && std::isnormal(k.fy) && k.fy > 0,
                    "--intrinsics accepted a focal length whose reciprocal is not finite", text);
    sf::fuzz::check(std::isfinite(k.cx) && std::isfinite(k.cy), "--intrinsics accepted a non-finite centre", text);
  } else {
    sf::fuzz::check(k.fx == 1 && k.fy == 2 && k.cx == 3 && k.cy == 4, "a refused --intrinsics changed the output",
                    text);
    sf::fuzz::check(expected.find('\n') == std::string::npos, "a multi-line --intrinsics message", expected);
  }
  return 0;
}
