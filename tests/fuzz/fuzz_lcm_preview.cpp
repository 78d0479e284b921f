// Fuzzes sf::bus::decode_preview (SCANFORGE_PREVIEW as a subscriber receives it).
// Invariants: a rejection is corrupt_data, one line naming the type, and leaves the output as it
// was; an accepted preview is WIDTH x HEIGHT and encodes back to the same bytes.
#include "bus/messages.hpp"
#include "fuzz_lcm.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static scanforge::preview_t out{};  // 19 KB: not on libFuzzer's stack
  out.frame = -7;
  if (!sf::fuzz::decode_checked(sf::bus::decode_preview, data, size, out, "SCANFORGE_PREVIEW")) return 0;
  sf::fuzz::check(out.width == scanforge::preview_t::WIDTH && out.height == scanforge::preview_t::HEIGHT,
                  "accepted preview has another size");
  return 0;
}
