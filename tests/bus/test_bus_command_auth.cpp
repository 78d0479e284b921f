// Signed remote commands: the key file, the MAC over the canonical bytes, and the verifier's
// verdicts (accepted, unsigned, bad MAC, stale, replayed) with per-sender nonces and eviction.
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "base/allocation_counter.hpp"
#include "bus/bus_samples.hpp"
#include "bus/command_auth.hpp"
#include "bus/messages.hpp"

namespace sf::bus {
namespace {

namespace fs = std::filesystem;
using scanforge::command_t;

constexpr std::int64_t kNow = 1'765'000'000'000'000;
constexpr std::int64_t kMaxAge = 5'000'000;

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "sf-bus-auth-XXXXXX").string();
    if (::mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& text, mode_t mode) const {
    const std::string path = file(name);
    std::ofstream(path, std::ios::binary) << text;
    ::chmod(path.c_str(), mode);
    return path;
  }

 private:
  fs::path path_;
};

CommandKey key_of(std::uint8_t fill) {
  CommandKey key;
  key.bytes.fill(fill);
  return key;
}

command_t signed_command(const CommandKey& key, std::int64_t nonce, const std::string& sender = "scanmon@laptop",
                         std::int64_t utime = kNow) {
  command_t c = test::sample_command(command_t::START);
  c.sender = sender;
  c.nonce = nonce;
  c.utime = utime;
  sign_command(c, key);
  return c;
}

// "s<i>", built by appending: GCC 12 warns falsely (-Wrestrict) on sender_name(i).
std::string sender_name(int i) {
  std::string name = "s";
  name += std::to_string(i);
  return name;
}

// --- key file -------------------------------------------------------------------------------
TEST(BusCommandAuth, MadeKeyLoadsAndIsPrivate) {
  TempDir dir;
  const std::string path = dir.file("command.key");
  ASSERT_TRUE(make_command_key(path).is_ok());
  struct stat info {};
  ASSERT_EQ(::stat(path.c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600u);
  EXPECT_EQ(info.st_size, 65) << "64 hex digits and a newline";
  CommandKey a, b;
  ASSERT_TRUE(load_command_key(path, a).is_ok());
  EXPECT_NE(a.bytes, CommandKey{}.bytes);
  const Status again = make_command_key(path);
  EXPECT_EQ(again.code(), StatusCode::invalid_argument);
  EXPECT_NE(again.message().find(path), std::string::npos) << again.message();
  ASSERT_TRUE(load_command_key(path, b).is_ok());
  EXPECT_EQ(a.bytes, b.bytes) << "an existing key is never overwritten";
  const std::string other = dir.file("other.key");
  ASSERT_TRUE(make_command_key(other).is_ok());
  ASSERT_TRUE(load_command_key(other, b).is_ok());
  EXPECT_NE(a.bytes, b.bytes) << "two keys are random, not the same";
}

TEST(BusCommandAuth, KeyFileDigitsAreTheKey) {
  TempDir dir;
  const std::string hex = "000102030405060708090a0b0c0d0e0f101112131415161718191A1B1C1D1E1F";
  for (const std::string& text : {hex, hex + "\n"}) {
    const std::string path = dir.write("k" + std::to_string(text.size()), text, 0600);
    CommandKey key;
    ASSERT_TRUE(load_command_key(path, key).is_ok()) << load_command_key(path, key).message();
    for (std::size_t i = 0; i < key.bytes.size(); ++i) EXPECT_EQ(key.bytes[i], i);
  }
}

TEST(BusCommandAuth, BadKeyFilesAreOneLineErrorsNamingTheFile) {
  TempDir dir;
  const std::string hex(64, 'a');
  struct Case {
    std::string name, text;
    mode_t mode;
    StatusCode code;
    std::string needle;
  };
  const Case cases[] = {
      {"group.key", hex + "\n", 0640, StatusCode::invalid_argument, "open to group or others (mode 0640)"},
      {"world.key", hex + "\n", 0604, StatusCode::invalid_argument, "chmod 600"},
      {"short.key", std::string(63, 'a'), 0600, StatusCode::invalid_argument, "64 hex digits"},
      {"long.key", hex + "a", 0600, StatusCode::invalid_argument, "64 hex digits"},
      {"nothex.key", std::string(63, 'a') + "g", 0600, StatusCode::invalid_argument, "64 hex digits"},
      {"twolines.key", hex + "\n\n", 0600, StatusCode::invalid_argument, "one line"},
      {"spaces.key", " " + hex, 0600, StatusCode::invalid_argument, "64 hex digits"},
      {"empty.key", "", 0600, StatusCode::invalid_argument, "64 hex digits"},
  };
  for (const Case& c : cases) {
    const std::string path = dir.write(c.name, c.text, c.mode);
    CommandKey key = key_of(7);
    const Status s = load_command_key(path, key);
    EXPECT_EQ(s.code(), c.code) << c.name << ": " << s.message();
    EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(c.needle), std::string::npos) << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
    EXPECT_EQ(key.bytes, key_of(7).bytes) << c.name << ": a failed load changed the key";
  }
  CommandKey key;
  const Status missing = load_command_key(dir.file("missing.key"), key);
  EXPECT_EQ(missing.code(), StatusCode::not_found);
  EXPECT_NE(missing.message().find("missing.key"), std::string::npos);
  const std::string directory = dir.file("a-directory");
  fs::create_directory(directory);
  ::chmod(directory.c_str(), 0700);
  EXPECT_EQ(load_command_key(directory, key).code(), StatusCode::invalid_argument);
  EXPECT_EQ(make_command_key(dir.file("no/such/dir.key")).code(), StatusCode::not_found);
}

// --- MACs and verdicts ----------------------------------------------------------------------
TEST(BusCommandAuth, TheMacIsCryptoAuthOverTheCanonicalBytes) {
  const CommandKey key = key_of(0x5a);
  command_t c = test::sample_command(command_t::RESEND);
  c.utime = 0x0102030405060708;
  c.sender = "ab";
  c.nonce = -2;
  c.mesh_id = 0x1122334455667788;
  c.first_chunk = 3;
  c.last_chunk = 0x01020304;
  sign_command(c, key);
  // The bytes of command_auth.hpp, written out by hand: little-endian, the sender's length first.
  const std::uint8_t canonical[] = {
      0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,  // utime
      0x02, 0x00, 0x00, 0x00, 'a',  'b',               // sender
      0xfe, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,  // nonce -2
      0x04,                                            // RESEND
      0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11,  // mesh_id
      0x03, 0x00, 0x00, 0x00, 0x04, 0x03, 0x02, 0x01,  // first_chunk, last_chunk
  };
  std::uint8_t mac[crypto_auth_BYTES];
  crypto_auth(mac, canonical, sizeof canonical, key.bytes.data());
  ASSERT_EQ(c.mac_size, 32);
  ASSERT_EQ(c.mac.size(), 32u);
  EXPECT_EQ(std::vector<std::uint8_t>(mac, mac + sizeof mac), c.mac);
}

TEST(BusCommandAuth, SignedCommandIsAcceptedAfterTheWire) {
  const CommandKey key = key_of(1);
  CommandVerifier verifier(key, kMaxAge);
  const test::Bytes bytes = test::encode(signed_command(key, 1));
  command_t got;
  ASSERT_TRUE(decode_command(bytes.data(), bytes.size(), got).is_ok());
  EXPECT_EQ(verifier.check(got, kNow), CommandVerdict::accepted);
}

TEST(BusCommandAuth, UnsignedAndWronglySignedCommandsAreRejected) {
  const CommandKey key = key_of(1);
  CommandVerifier verifier(key, kMaxAge);
  command_t plain = test::sample_command(command_t::STOP);
  plain.utime = kNow;
  EXPECT_EQ(verifier.check(plain, kNow), CommandVerdict::unsigned_command);
  EXPECT_EQ(verifier.check(signed_command(key_of(2), 1), kNow), CommandVerdict::bad_mac) << "another key";
  command_t truncated = signed_command(key, 1);
  truncated.mac.resize(31);
  truncated.mac_size = 31;
  EXPECT_EQ(verifier.check(truncated, kNow), CommandVerdict::bad_mac);
  command_t lying_size = signed_command(key, 1);
  lying_size.mac_size = 0;
  EXPECT_EQ(verifier.check(lying_size, kNow), CommandVerdict::bad_mac) << "mac_size 0 with a mac is not unsigned";

  // Any field changed after signing breaks the MAC.
  const command_t good = signed_command(key, 1);
  auto altered = [&](auto change) {
    command_t c = good;
    change(c);
    return verifier.check(c, kNow);
  };
  EXPECT_EQ(altered([](command_t& c) { c.utime += 1; }), CommandVerdict::bad_mac);
  EXPECT_EQ(altered([](command_t& c) { c.sender += "x"; }), CommandVerdict::bad_mac);
  EXPECT_EQ(altered([](command_t& c) { c.nonce += 1; }), CommandVerdict::bad_mac);
  EXPECT_EQ(altered([](command_t& c) { c.command = command_t::EXPORT; }), CommandVerdict::bad_mac);
  EXPECT_EQ(altered([](command_t& c) { c.mesh_id += 1; }), CommandVerdict::bad_mac);
  EXPECT_EQ(altered([](command_t& c) { c.first_chunk += 1; }), CommandVerdict::bad_mac);
  EXPECT_EQ(altered([](command_t& c) { c.last_chunk += 1; }), CommandVerdict::bad_mac);
  EXPECT_EQ(altered([](command_t& c) { c.mac[7] ^= 1; }), CommandVerdict::bad_mac);
  EXPECT_EQ(verifier.check(good, kNow), CommandVerdict::accepted) << "the rejections above left no trace";
}

TEST(BusCommandAuth, StaleCommandsAreRejectedEitherWay) {
  const CommandKey key = key_of(1);
  CommandVerifier verifier(key, kMaxAge);
  EXPECT_EQ(verifier.check(signed_command(key, 1, "a", kNow - kMaxAge - 1), kNow), CommandVerdict::stale);
  EXPECT_EQ(verifier.check(signed_command(key, 2, "a", kNow + kMaxAge + 1), kNow), CommandVerdict::stale);
  EXPECT_EQ(verifier.check(signed_command(key, 3, "a", kNow - kMaxAge), kNow), CommandVerdict::accepted);
  EXPECT_EQ(verifier.check(signed_command(key, 4, "a", kNow + kMaxAge), kNow), CommandVerdict::accepted);
  const std::int64_t extreme = std::numeric_limits<std::int64_t>::min();
  EXPECT_EQ(verifier.check(signed_command(key, 5, "a", extreme), std::numeric_limits<std::int64_t>::max()),
            CommandVerdict::stale);
}

TEST(BusCommandAuth, ReplaysAreRejectedPerSender) {
  const CommandKey key = key_of(1);
  CommandVerifier verifier(key, kMaxAge);
  const command_t first = signed_command(key, 10, "laptop-a");
  EXPECT_EQ(verifier.check(first, kNow), CommandVerdict::accepted);
  EXPECT_EQ(verifier.check(first, kNow + 1), CommandVerdict::replayed);
  EXPECT_EQ(verifier.check(signed_command(key, 9, "laptop-a"), kNow), CommandVerdict::replayed);
  EXPECT_EQ(verifier.check(signed_command(key, 1, "laptop-b"), kNow), CommandVerdict::accepted)
      << "nonces count per sender";
  EXPECT_EQ(verifier.check(signed_command(key, 11, "laptop-a"), kNow), CommandVerdict::accepted);
  EXPECT_EQ(verifier.check(signed_command(key, 2, "laptop-b"), kNow), CommandVerdict::accepted);
  EXPECT_EQ(verifier.check(signed_command(key, 2, "laptop-b"), kNow), CommandVerdict::replayed);
  EXPECT_EQ(verifier.check(signed_command(key, 1, "laptop-"), kNow), CommandVerdict::accepted)
      << "a sender whose name is another's prefix is another sender";
}

TEST(BusCommandAuth, TheLeastRecentlySeenSenderIsForgottenFirst) {
  const CommandKey key = key_of(1);
  CommandVerifier verifier(key, kMaxAge);
  const int n = CommandVerifier::kMaxSenders;
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(verifier.check(signed_command(key, 100, sender_name(i)), kNow), CommandVerdict::accepted);
  }
  // s0 is seen again, so s1 is now the least recently seen.
  ASSERT_EQ(verifier.check(signed_command(key, 101, "s0"), kNow), CommandVerdict::accepted);
  ASSERT_EQ(verifier.check(signed_command(key, 1, "newcomer"), kNow), CommandVerdict::accepted);
  EXPECT_EQ(verifier.check(signed_command(key, 100, "s1"), kNow), CommandVerdict::accepted)
      << "s1 was forgotten: only freshness protects it now";
  EXPECT_EQ(verifier.check(signed_command(key, 101, "s0"), kNow), CommandVerdict::replayed);
  for (int i = 3; i < n; ++i) {
    EXPECT_EQ(verifier.check(signed_command(key, 100, sender_name(i)), kNow), CommandVerdict::replayed) << i;
  }
}

TEST(BusCommandAuth, CheckingAllocatesNothing) {
  const CommandKey key = key_of(1);
  CommandVerifier verifier(key, kMaxAge);
  std::vector<command_t> commands;
  for (int i = 0; i < 40; ++i) commands.push_back(signed_command(key, 1 + i / 20, sender_name(i % 20)));
  commands.push_back(signed_command(key_of(3), 1));
  std::uint64_t allocations = 0;
  {
    AllocationScope scope;
    for (const command_t& c : commands) (void)verifier.check(c, kNow);
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0u);
}

TEST(BusCommandAuth, ASenderTooLongToSignStaysUnsigned) {
  const CommandKey key = key_of(1);
  const command_t c = signed_command(key, 1, std::string(kMaxSenderBytes + 1, 'x'));
  EXPECT_EQ(c.mac_size, 0);
  EXPECT_TRUE(c.mac.empty());
  CommandVerifier verifier(key, kMaxAge);
  EXPECT_EQ(verifier.check(c, kNow), CommandVerdict::unsigned_command);
  EXPECT_EQ(verifier.check(signed_command(key, 1, std::string(kMaxSenderBytes, 'x')), kNow), CommandVerdict::accepted);
}

TEST(BusCommandAuth, VerdictsHaveNames) {
  EXPECT_STREQ(to_string(CommandVerdict::accepted), "accepted");
  EXPECT_STREQ(to_string(CommandVerdict::unsigned_command), "unsigned");
  EXPECT_STREQ(to_string(CommandVerdict::bad_mac), "bad MAC");
  EXPECT_STREQ(to_string(CommandVerdict::stale), "stale");
  EXPECT_STREQ(to_string(CommandVerdict::replayed), "replayed");
}

}  // namespace
}  // namespace sf::bus
