#pragma once
// Signed remote commands. A command's MAC is libsodium's crypto_auth (HMAC-SHA-512-256) under a
// 32-byte key, over the command's canonical bytes: every field but mac_size/mac, little-endian,
// in declaration order, the sender as its length (4 bytes) then its bytes. The key file holds the key as 64 hex digits
// (one line; `scanmon --make-key FILE` or `head -c32 /dev/urandom | xxd -p -c64` makes one) and must not be readable by
// group or others.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include <scanforge/command_t.hpp>

#include "base/status.hpp"

namespace sf::bus {

struct CommandKey {
  std::array<std::uint8_t, 32> bytes{};
};

// not_found / io_error / invalid_argument, one line naming the file and what is wrong (missing,
// readable by others, not 64 hex digits).
Status load_command_key(const std::string& path, CommandKey& out);
// Writes a new random key, mode 0600 (fails if path exists).
Status make_command_key(const std::string& path);

inline constexpr std::size_t kMaxSenderBytes = 64;  // decode_command's limit too

// Fills mac_size and mac. A sender over kMaxSenderBytes cannot be signed: the command is left
// unsigned (mac_size 0), and so is rejected.
void sign_command(scanforge::command_t& command, const CommandKey& key);

enum class CommandVerdict {
  accepted,
  unsigned_command,  // mac_size 0
  bad_mac,           // signed, but not with our key, or altered
  stale,             // utime more than max_age_us away from now (either way)
  replayed,          // nonce not above the last accepted nonce of this sender
};
const char* to_string(CommandVerdict verdict);

// Checks commands in arrival order and remembers, per sender, the last accepted nonce (up to
// kMaxSenders senders; the least recently seen is forgotten first, and its next command must
// still be fresh). Allocates nothing after construction.
class CommandVerifier {
 public:
  static constexpr int kMaxSenders = 16;
  CommandVerifier(const CommandKey& key, std::int64_t max_age_us);
  CommandVerdict check(const scanforge::command_t& command, std::int64_t now_utime);

 private:
  struct Sender {
    std::array<char, kMaxSenderBytes> name{};
    std::size_t name_size = 0;
    std::int64_t last_nonce = 0;
    std::uint64_t last_seen = 0;  // 0: the slot is free
  };
  CommandKey key_;
  std::int64_t max_age_us_;
  std::array<Sender, kMaxSenders> senders_{};
  std::uint64_t accepted_ = 0;
};

}  // namespace sf::bus
