// Fuzzes sf::bus::decode_status (SCANFORGE_STATUS as a subscriber receives it).
// Invariants: a rejection is corrupt_data, one line naming the type, and leaves the output as it
// was; an accepted status has its values in range and encodes back to the same bytes.
#include <cmath>

#include "bus/appliance_state.hpp"
#include "bus/messages.hpp"
#include "fuzz_lcm.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  scanforge::status_t out{};
  out.seq = -12345;
  if (!sf::fuzz::decode_checked(sf::bus::decode_status, data, size, out, "SCANFORGE_STATUS")) return 0;
  sf::fuzz::check(out.state >= 0 && out.state < sf::bus::kApplianceStateCount, "state out of range");
  sf::fuzz::check(out.tracking >= 0 && out.tracking <= 2, "tracking out of range");
  sf::fuzz::check(out.last_error_length >= 0 && out.last_error_length <= 200, "last_error_length out of range");
  sf::fuzz::check(std::isfinite(out.fps) && std::isfinite(out.frame_ms) && std::isfinite(out.volume_use),
                  "a number is not finite");
  return 0;
}
