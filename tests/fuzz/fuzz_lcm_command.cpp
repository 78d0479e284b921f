// Fuzzes sf::bus::decode_command, and CommandVerifier on the commands it accepts. The input
// is a run of messages (fuzz_lcm.hpp: for_each_frame) checked by one verifier, against a model
// of the per-sender nonces (kMaxSenders, least recently seen forgotten first).
// Invariants: a rejection is corrupt_data, one line naming the type, output unchanged; an
// accepted command is in range and encodes back to the same bytes; the verifier accepts a
// command as it arrives only when it is signed with the key (the seeds are: key 32 x 0x42), the
// same command signed by us is accepted or replayed as the model says, and again is replayed,
// and too old is stale.
#include <algorithm>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "bus/command_auth.hpp"
#include "bus/messages.hpp"
#include "fuzz_lcm.hpp"

namespace {

using scanforge::command_t;
using sf::bus::CommandVerdict;
using sf::bus::CommandVerifier;

constexpr std::int64_t kMaxAgeUs = 5'000'000;

sf::bus::CommandKey fuzz_key() {
  sf::bus::CommandKey key;
  key.bytes.fill(0x42);
  return key;
}

// The verifier's memory as a plain list, most recently accepted last.
class NonceModel {
 public:
  bool fresh(const std::string& sender, std::int64_t nonce) const {
    const auto it = find(sender);
    return it == seen_.end() || nonce > it->second;
  }
  void accept(const std::string& sender, std::int64_t nonce) {
    if (const auto it = find(sender); it != seen_.end()) seen_.erase(it);
    seen_.emplace_back(sender, nonce);
    if (seen_.size() > static_cast<std::size_t>(CommandVerifier::kMaxSenders)) seen_.erase(seen_.begin());
  }

 private:
  using Seen = std::vector<std::pair<std::string, std::int64_t>>;
  Seen::const_iterator find(const std::string& sender) const {
    return std::find_if(seen_.begin(), seen_.end(), [&](const auto& s) { return s.first == sender; });
  }
  Seen seen_;
};

std::int64_t too_late(std::int64_t utime) {
  const std::int64_t step = kMaxAgeUs + 1;
  return utime <= std::numeric_limits<std::int64_t>::max() - step ? utime + step : utime - step;
}

void check_verifier(CommandVerifier& verifier, NonceModel& model, const command_t& command) {
  const sf::bus::CommandKey key = fuzz_key();
  command_t ours = command;
  sign_command(ours, key);
  const bool signed_by_key = command.mac == ours.mac && command.mac_size == ours.mac_size;

  const CommandVerdict as_sent = verifier.check(command, command.utime);
  if (command.mac_size == 0) sf::fuzz::check(as_sent == CommandVerdict::unsigned_command, "mac_size 0 is not unsigned");
  sf::fuzz::check(as_sent != CommandVerdict::accepted || signed_by_key, "accepted a command not signed with the key");
  if (signed_by_key) {
    const bool fresh = model.fresh(command.sender, command.nonce);
    sf::fuzz::check(as_sent == (fresh ? CommandVerdict::accepted : CommandVerdict::replayed),
                    "verdict on a signed command differs from the model", sf::bus::to_string(as_sent));
    if (fresh) model.accept(command.sender, command.nonce);
  }

  sf::fuzz::check(verifier.check(ours, too_late(ours.utime)) == CommandVerdict::stale, "an old command is not stale");
  const CommandVerdict signed_now = verifier.check(ours, ours.utime);
  const bool fresh = model.fresh(ours.sender, ours.nonce);
  sf::fuzz::check(signed_now == (fresh ? CommandVerdict::accepted : CommandVerdict::replayed),
                  "verdict on our signed copy differs from the model", sf::bus::to_string(signed_now));
  if (fresh) model.accept(ours.sender, ours.nonce);
  sf::fuzz::check(verifier.check(ours, ours.utime) == CommandVerdict::replayed, "a second copy is not replayed");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  CommandVerifier verifier(fuzz_key(), kMaxAgeUs);
  NonceModel model;
  sf::fuzz::for_each_frame(data, size, [&](const std::uint8_t* frame, std::size_t frame_size) {
    command_t command{};  // lcm-gen leaves the numbers uninitialized otherwise
    command.sender = "sentinel";
    if (!sf::fuzz::decode_checked(sf::bus::decode_command, frame, frame_size, command, "SCANFORGE_COMMAND")) return;
    sf::fuzz::check(command.command >= command_t::START && command.command <= command_t::RESEND, "unknown command");
    sf::fuzz::check(command.mac_size == 0 || command.mac_size == 32, "mac_size neither 0 nor 32");
    sf::fuzz::check(command.sender.size() <= sf::bus::kMaxSenderBytes, "sender too long");
    if (command.command == command_t::RESEND) {
      sf::fuzz::check(command.first_chunk >= 0 && command.first_chunk <= command.last_chunk, "bad RESEND range");
    }
    check_verifier(verifier, model, command);
  });
  return 0;
}
