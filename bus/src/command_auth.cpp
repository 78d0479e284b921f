// Remote command MACs (libsodium crypto_auth), the key file, and replay/staleness checks.
#include "bus/command_auth.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace sf::bus {
namespace {

constexpr std::size_t kHexDigits = 2 * sizeof(CommandKey::bytes);
// utime, sender length, sender, nonce, command, mesh_id, first_chunk, last_chunk.
constexpr std::size_t kMaxCanonicalBytes = 8 + 4 + kMaxSenderBytes + 8 + 1 + 8 + 4 + 4;
using Canonical = std::array<std::uint8_t, kMaxCanonicalBytes>;

// sodium_init may run any number of times, but it must have run before randombytes.
bool sodium_ready() {
  static const bool ready = sodium_init() >= 0;
  return ready;
}

class LittleEndian {
 public:
  explicit LittleEndian(Canonical& out) : out_(out) {}
  void put(std::uint64_t value, int bytes) {
    for (int i = 0; i < bytes; ++i) out_[size_++] = static_cast<std::uint8_t>(value >> (8 * i));
  }
  void put_bytes(const std::string& bytes) {
    std::memcpy(out_.data() + size_, bytes.data(), bytes.size());
    size_ += bytes.size();
  }
  std::size_t size() const { return size_; }

 private:
  Canonical& out_;
  std::size_t size_ = 0;
};

// 0 when the sender is too long to sign.
std::size_t canonical_bytes(const scanforge::command_t& c, Canonical& out) {
  if (c.sender.size() > kMaxSenderBytes) return 0;
  LittleEndian le(out);
  le.put(static_cast<std::uint64_t>(c.utime), 8);
  le.put(c.sender.size(), 4);
  le.put_bytes(c.sender);
  le.put(static_cast<std::uint64_t>(c.nonce), 8);
  le.put(static_cast<std::uint8_t>(c.command), 1);
  le.put(static_cast<std::uint64_t>(c.mesh_id), 8);
  le.put(static_cast<std::uint32_t>(c.first_chunk), 4);
  le.put(static_cast<std::uint32_t>(c.last_chunk), 4);
  return le.size();
}

Status key_error(StatusCode code, const std::string& path, const std::string& what) {
  return {code, "command key file " + path + ": " + what};
}

Status errno_error(const std::string& path, const char* doing) {
  const int error = errno;
  return key_error(error == ENOENT ? StatusCode::not_found : StatusCode::io_error, path,
                   std::string(doing) + ": " + std::strerror(error));
}

// Closes the descriptor on every path out.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

std::uint64_t distance(std::int64_t a, std::int64_t b) {
  // Exact for any two int64s: the difference always fits in 64 unsigned bits.
  return a >= b ? static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b)
                : static_cast<std::uint64_t>(b) - static_cast<std::uint64_t>(a);
}

}  // namespace

Status load_command_key(const std::string& path, CommandKey& out) {
  // O_NONBLOCK: a FIFO put in the key's place must not hang start-up (fstat then refuses it).
  const Fd file{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK)};
  if (file.fd < 0) return errno_error(path, "cannot open it");
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) return errno_error(path, "cannot stat it");
  if (!S_ISREG(info.st_mode)) return key_error(StatusCode::invalid_argument, path, "is not a regular file");
  if ((info.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(info.st_mode & 07777));
    return key_error(StatusCode::invalid_argument, path,
                     std::string("is open to group or others (mode ") + mode + "); chmod 600 it");
  }
  char text[kHexDigits + 2];  // one more than a good file holds, to notice a longer one
  std::size_t size = 0;
  while (size < sizeof text) {
    const ssize_t got = ::read(file.fd, text + size, sizeof text - size);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) return errno_error(path, "cannot read it");
    if (got == 0) break;
    size += static_cast<std::size_t>(got);
  }
  const bool one_line = size == kHexDigits || (size == kHexDigits + 1 && text[kHexDigits] == '\n');
  CommandKey key;
  std::size_t key_size = 0;
  const char* hex_end = nullptr;
  const bool hex = one_line && sodium_hex2bin(key.bytes.data(), key.bytes.size(), text, kHexDigits, nullptr, &key_size,
                                              &hex_end) == 0;
  sodium_memzero(text, sizeof text);
  if (!hex || key_size != key.bytes.size() || hex_end != text + kHexDigits) {
    sodium_memzero(key.bytes.data(), key.bytes.size());
    return key_error(StatusCode::invalid_argument, path, "does not hold 64 hex digits on one line");
  }
  out = key;
  sodium_memzero(key.bytes.data(), key.bytes.size());
  return Status::ok();
}

Status make_command_key(const std::string& path) {
  if (!sodium_ready()) return key_error(StatusCode::io_error, path, "libsodium failed to start");
  const Fd file{::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600)};
  if (file.fd < 0 && errno == EEXIST) {
    return key_error(StatusCode::invalid_argument, path, "exists already (a key is never overwritten)");
  }
  if (file.fd < 0) return errno_error(path, "cannot create it");
  CommandKey key;
  randombytes_buf(key.bytes.data(), key.bytes.size());
  char text[kHexDigits + 2];
  sodium_bin2hex(text, kHexDigits + 1, key.bytes.data(), key.bytes.size());
  sodium_memzero(key.bytes.data(), key.bytes.size());
  text[kHexDigits] = '\n';
  const ssize_t wrote = ::write(file.fd, text, kHexDigits + 1);
  sodium_memzero(text, sizeof text);
  if (wrote != static_cast<ssize_t>(kHexDigits + 1)) return errno_error(path, "cannot write it");
  if (::fchmod(file.fd, 0600) != 0 || ::fsync(file.fd) != 0) return errno_error(path, "cannot write it");
  return Status::ok();
}

void sign_command(scanforge::command_t& command, const CommandKey& key) {
  Canonical bytes{};
  const std::size_t size = canonical_bytes(command, bytes);
  if (size == 0) {
    command.mac_size = 0;
    command.mac.clear();
    return;
  }
  command.mac.resize(crypto_auth_BYTES);
  crypto_auth(command.mac.data(), bytes.data(), size, key.bytes.data());
  command.mac_size = static_cast<std::int16_t>(crypto_auth_BYTES);
}

const char* to_string(CommandVerdict verdict) {
  switch (verdict) {
    case CommandVerdict::accepted: return "accepted";
    case CommandVerdict::unsigned_command: return "unsigned";
    case CommandVerdict::bad_mac: return "bad MAC";
    case CommandVerdict::stale: return "stale";
    case CommandVerdict::replayed: return "replayed";
  }
  return "?";
}

CommandVerifier::CommandVerifier(const CommandKey& key, std::int64_t max_age_us)
    : key_(key), max_age_us_(std::max<std::int64_t>(0, max_age_us)) {
  static_assert(sizeof(CommandKey::bytes) == crypto_auth_KEYBYTES);
}

CommandVerdict CommandVerifier::check(const scanforge::command_t& command, std::int64_t now_utime) {
  if (command.mac_size == 0 && command.mac.empty()) return CommandVerdict::unsigned_command;
  if (command.mac_size != crypto_auth_BYTES || command.mac.size() != crypto_auth_BYTES) return CommandVerdict::bad_mac;
  Canonical bytes{};
  const std::size_t size = canonical_bytes(command, bytes);
  if (size == 0 || crypto_auth_verify(command.mac.data(), bytes.data(), size, key_.bytes.data()) != 0) {
    return CommandVerdict::bad_mac;
  }
  if (distance(command.utime, now_utime) > static_cast<std::uint64_t>(max_age_us_)) return CommandVerdict::stale;

  const std::string& name = command.sender;
  auto same_sender = [&](const Sender& s) {
    return s.last_seen != 0 && s.name_size == name.size() && std::memcmp(s.name.data(), name.data(), name.size()) == 0;
  };
  auto slot = std::find_if(senders_.begin(), senders_.end(), same_sender);
  if (slot != senders_.end() && command.nonce <= slot->last_nonce) return CommandVerdict::replayed;
  if (slot == senders_.end()) {
    // A free slot has last_seen 0, so it is the least recently seen of all.
    slot = std::min_element(senders_.begin(), senders_.end(),
                            [](const Sender& a, const Sender& b) { return a.last_seen < b.last_seen; });
    std::memcpy(slot->name.data(), name.data(), name.size());
    slot->name_size = name.size();
  }
  slot->last_nonce = command.nonce;
  slot->last_seen = ++accepted_;
  return CommandVerdict::accepted;
}

}  // namespace sf::bus
