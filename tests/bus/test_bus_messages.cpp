// The checked LCM decoders: round trips, and every kind of malformed message rejected with one
// line naming the type and the field, the output left as it was.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "bus/bus_samples.hpp"
#include "bus/messages.hpp"

namespace sf::bus {
namespace {

using test::Bytes;
using test::encode;
using test::put_be;

template <typename Message>
using Decoder = Status (*)(const void*, std::size_t, Message&);

// Expects corrupt_data, one line, starting with the type's name and containing needle.
template <typename Message>
void expect_rejected(Decoder<Message> decode, const Bytes& bytes, const std::string& name, const std::string& needle) {
  Message out{};
  const Status s = decode(bytes.data(), bytes.size(), out);
  ASSERT_FALSE(s.is_ok()) << "accepted; expected an error with '" << needle << "'";
  EXPECT_EQ(s.code(), StatusCode::corrupt_data) << s.message();
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  EXPECT_EQ(s.message().rfind(name + ": ", 0), 0u) << s.message();
  EXPECT_NE(s.message().find(needle), std::string::npos) << s.message();
}

// Every strict prefix, the message with one byte more, and a wrong fingerprint are rejected.
template <typename Message>
void expect_framing_checked(Decoder<Message> decode, const Message& good, const std::string& name) {
  const Bytes bytes = encode(good);
  ASSERT_FALSE(bytes.empty());
  for (std::size_t size = 0; size < bytes.size(); ++size) {
    Message out{};
    const Status s = decode(bytes.data(), size, out);
    ASSERT_EQ(s.code(), StatusCode::corrupt_data) << "prefix of " << size << " bytes";
    ASSERT_EQ(s.message().rfind(name + ": ", 0), 0u) << s.message();
  }
  Bytes longer = bytes;
  longer.push_back(0);
  expect_rejected(decode, longer, name, "1 trailing byte after");
  Bytes other = bytes;
  other[3] ^= 0x10;
  expect_rejected(decode, other, name, "fingerprint");
  Message out{};
  EXPECT_EQ(decode(nullptr, 0, out).code(), StatusCode::corrupt_data);
}

// --- status ---------------------------------------------------------------------------------
constexpr std::size_t kStatusState = 24, kStatusTracking = 25, kStatusFps = 26, kStatusErrorLength = 108;

TEST(BusMessages, StatusRoundTrips) {
  const scanforge::status_t sent = test::sample_status();
  const Bytes bytes = encode(sent);
  scanforge::status_t got{};
  ASSERT_TRUE(decode_status(bytes.data(), bytes.size(), got).is_ok());
  EXPECT_EQ(got.seq, 42);
  EXPECT_EQ(got.state, 2);
  EXPECT_FLOAT_EQ(got.fps, 29.5f);
  EXPECT_EQ(got.frames_dropped, 1);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(got.last_error), static_cast<std::size_t>(got.last_error_length)),
            "export: disk full");
  EXPECT_EQ(encode(got), bytes);
}

TEST(BusMessages, StatusFramingIsChecked) {
  expect_framing_checked<scanforge::status_t>(decode_status, test::sample_status(), "SCANFORGE_STATUS");
}

TEST(BusMessages, StatusOutOfRangeValuesAreRejected) {
  const Bytes good = encode(test::sample_status());
  auto with = [&](std::size_t offset, std::int64_t value, int width) {
    Bytes b = good;
    put_be(b, offset, value, width);
    return b;
  };
  expect_rejected(decode_status, with(kStatusState, 8, 1), "SCANFORGE_STATUS", "state 8 is not in 0..7");
  expect_rejected(decode_status, with(kStatusState, -1, 1), "SCANFORGE_STATUS", "state -1");
  expect_rejected(decode_status, with(kStatusTracking, 3, 1), "SCANFORGE_STATUS", "tracking 3 is not in 0..2");
  expect_rejected(decode_status, with(kStatusErrorLength, 201, 2), "SCANFORGE_STATUS", "last_error_length 201");
  expect_rejected(decode_status, with(kStatusErrorLength, -1, 2), "SCANFORGE_STATUS", "last_error_length -1");
  const Bytes longest = with(kStatusErrorLength, 200, 2);
  scanforge::status_t out{};
  EXPECT_TRUE(decode_status(longest.data(), longest.size(), out).is_ok())
      << "200 bytes of error is the most, not too many";
}

TEST(BusMessages, StatusNonFiniteNumbersAreRejected) {
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    scanforge::status_t m = test::sample_status();
    m.fps = bad;
    expect_rejected(decode_status, encode(m), "SCANFORGE_STATUS", "fps is not a finite number");
    m = test::sample_status();
    m.volume_use = -bad;
    expect_rejected(decode_status, encode(m), "SCANFORGE_STATUS", "volume_use is not a finite number");
  }
  const Bytes good = encode(test::sample_status());
  Bytes nan_fps = good;
  put_be(nan_fps, kStatusFps, 0x7fc00000, 4);
  expect_rejected(decode_status, nan_fps, "SCANFORGE_STATUS", "fps");
}

TEST(BusMessages, RejectedMessageLeavesTheOutputAsItWas) {
  scanforge::status_t out = test::sample_status();
  out.seq = 9999;
  Bytes bad = encode(test::sample_status());
  put_be(bad, kStatusState, 100, 1);
  EXPECT_FALSE(decode_status(bad.data(), bad.size(), out).is_ok());
  EXPECT_EQ(out.seq, 9999);

  scanforge::mesh_chunk_t chunk = test::sample_chunk("kept.ply");
  Bytes bad_chunk = encode(test::sample_chunk());
  bad_chunk.pop_back();
  EXPECT_FALSE(decode_mesh_chunk(bad_chunk.data(), bad_chunk.size(), chunk).is_ok());
  EXPECT_EQ(chunk.file_name, "kept.ply");
}

// --- preview --------------------------------------------------------------------------------
TEST(BusMessages, PreviewRoundTrips) {
  const scanforge::preview_t sent = test::sample_preview();
  const Bytes bytes = encode(sent);
  scanforge::preview_t got{};
  ASSERT_TRUE(decode_preview(bytes.data(), bytes.size(), got).is_ok());
  EXPECT_EQ(got.frame, 99);
  EXPECT_EQ(encode(got), bytes);
}

TEST(BusMessages, PreviewFramingAndSizeAreChecked) {
  expect_framing_checked<scanforge::preview_t>(decode_preview, test::sample_preview(), "SCANFORGE_PREVIEW");
  scanforge::preview_t m = test::sample_preview();
  m.width = 161;
  expect_rejected(decode_preview, encode(m), "SCANFORGE_PREVIEW", "size 161x120 is not 160x120");
  m = test::sample_preview();
  m.height = -120;
  expect_rejected(decode_preview, encode(m), "SCANFORGE_PREVIEW", "160x-120");
}

// --- mesh chunk -----------------------------------------------------------------------------
// Offsets in sample_chunk("scan.ply"): fingerprint, utime, mesh_id, then the name's length.
constexpr std::size_t kNameLength = 24, kName = 28;
constexpr std::size_t kAfterName = kName + 9;  // "scan.ply" and its NUL
constexpr std::size_t kIndex = kAfterName, kCount = kIndex + 4, kTotal = kCount + 4, kCompression = kTotal + 8 + 4;
constexpr std::size_t kCrc = kCompression + 1, kSize = kCrc + 4;

TEST(BusMessages, MeshChunkRoundTrips) {
  const scanforge::mesh_chunk_t sent = test::sample_chunk();
  const Bytes bytes = encode(sent);
  scanforge::mesh_chunk_t got;
  got.data = {9, 9, 9, 9, 9, 9, 9, 9, 9};  // stale contents must not survive
  ASSERT_TRUE(decode_mesh_chunk(bytes.data(), bytes.size(), got).is_ok());
  EXPECT_EQ(got.file_name, "scan.ply");
  EXPECT_EQ(got.data, sent.data);
  EXPECT_EQ(encode(got), bytes);

  scanforge::mesh_chunk_t empty = test::sample_chunk();
  empty.data.clear();
  empty.size = 0;
  empty.crc32 = static_cast<std::int32_t>(crc32_of(nullptr, 0));
  const Bytes empty_bytes = encode(empty);
  ASSERT_TRUE(decode_mesh_chunk(empty_bytes.data(), empty_bytes.size(), got).is_ok());
  EXPECT_TRUE(got.data.empty()) << "a chunk of size 0 must not keep an earlier chunk's data";
}

TEST(BusMessages, MeshChunkFramingIsChecked) {
  expect_framing_checked<scanforge::mesh_chunk_t>(decode_mesh_chunk, test::sample_chunk(), "SCANFORGE_MESH chunk");
}

TEST(BusMessages, MeshChunkBadStringLengthsAreRejected) {
  const Bytes good = encode(test::sample_chunk());
  const std::string what = "SCANFORGE_MESH chunk";
  Bytes b = good;
  put_be(b, kNameLength, 0, 4);
  expect_rejected(decode_mesh_chunk, b, what, "file_name length 0 is not in 1..256");
  put_be(b, kNameLength, -3, 4);
  expect_rejected(decode_mesh_chunk, b, what, "file_name length -3");
  put_be(b, kNameLength, 100000, 4);
  expect_rejected(decode_mesh_chunk, b, what, "file_name length 100000");
  put_be(b, kNameLength, 200, 4);  // allowed length, but longer than what is left
  expect_rejected(decode_mesh_chunk, b, what, "truncated at file_name");

  b = good;
  b[kName + 8] = 'x';  // the NUL
  expect_rejected(decode_mesh_chunk, b, what, "file_name does not end in a NUL");
  b = good;
  b[kName + 2] = 0;
  expect_rejected(decode_mesh_chunk, b, what, "file_name has a NUL inside it");
  expect_rejected(decode_mesh_chunk, encode(test::sample_chunk(std::string(256, 'a'))), what, "file_name length 257");
  Bytes ok = encode(test::sample_chunk(std::string(255, 'a')));
  scanforge::mesh_chunk_t out;
  EXPECT_TRUE(decode_mesh_chunk(ok.data(), ok.size(), out).is_ok());
}

TEST(BusMessages, MeshChunkBadDataSizesAreRejected) {
  const Bytes good = encode(test::sample_chunk());
  const std::string what = "SCANFORGE_MESH chunk";
  Bytes b = good;
  put_be(b, kSize, -5, 4);
  {
    scanforge::mesh_chunk_t out;
    const Status s = decode_mesh_chunk(b.data(), b.size(), out);
    EXPECT_EQ(s.message(), "SCANFORGE_MESH chunk: size -5 is not in 0..61440");
  }
  put_be(b, kSize, 61441, 4);
  expect_rejected(decode_mesh_chunk, b, what, "size 61441 is not in 0..61440");
  Bytes big = good;
  big.resize(kSize + 4 + 61441);
  put_be(big, kSize, 61441, 4);
  expect_rejected(decode_mesh_chunk, big, what, "size 61441");
  put_be(b, kSize, 6, 4);
  expect_rejected(decode_mesh_chunk, b, what, "truncated at data");
  put_be(b, kSize, 4, 4);
  expect_rejected(decode_mesh_chunk, b, what, "1 trailing byte after data");
}

TEST(BusMessages, MeshChunkBadValuesAreRejected) {
  const std::string what = "SCANFORGE_MESH chunk";
  const Bytes good = encode(test::sample_chunk());
  auto with = [&](std::size_t offset, std::int64_t value, int width) {
    Bytes b = good;
    put_be(b, offset, value, width);
    return b;
  };
  expect_rejected(decode_mesh_chunk, with(kIndex, 3, 4), what, "index 3 is not in 0..2");
  expect_rejected(decode_mesh_chunk, with(kIndex, -1, 4), what, "index -1");
  expect_rejected(decode_mesh_chunk, with(kCount, 0, 4), what, "count 0 is not at least 1");
  expect_rejected(decode_mesh_chunk, with(kTotal, -1, 8), what, "total_bytes -1 is negative");
  expect_rejected(decode_mesh_chunk, with(kCompression, 2, 1), what, "compression 2");
  expect_rejected(decode_mesh_chunk, with(kCrc, 1, 4), what, "crc32 1 of chunk 1 does not match");
  Bytes flipped = good;
  flipped.back() ^= 1;
  expect_rejected(decode_mesh_chunk, flipped, what, "does not match its data");
  for (const char* name : {"", ".", "..", "a/b.ply", "/etc/passwd", "../up.ply", "two\nlines.ply", "esc\x1b[2J.ply"}) {
    expect_rejected(decode_mesh_chunk, encode(test::sample_chunk(name)), what, "file_name");
  }
  scanforge::mesh_chunk_t out;
  const Bytes dots = encode(test::sample_chunk("...ply"));
  EXPECT_TRUE(decode_mesh_chunk(dots.data(), dots.size(), out).is_ok());
}

// --- command --------------------------------------------------------------------------------
// Offsets in sample_command(): sender "scanmon@laptop" (14 chars) at 20.
constexpr std::size_t kSenderLength = 16, kSender = 20, kCommand = kSender + 15 + 8;
constexpr std::size_t kFirst = kCommand + 1 + 8, kLast = kFirst + 4, kMacSize = kLast + 4;

TEST(BusMessages, CommandRoundTrips) {
  for (std::int8_t c = 1; c <= 4; ++c) {
    scanforge::command_t sent = test::sample_command(c);
    sent.mac.assign(32, 0xab);
    sent.mac_size = 32;
    const Bytes bytes = encode(sent);
    scanforge::command_t got;
    ASSERT_TRUE(decode_command(bytes.data(), bytes.size(), got).is_ok()) << int(c);
    EXPECT_EQ(got.sender, "scanmon@laptop");
    EXPECT_EQ(got.command, c);
    EXPECT_EQ(got.mac, sent.mac);
    EXPECT_EQ(encode(got), bytes);
  }
}

TEST(BusMessages, CommandFramingIsChecked) {
  scanforge::command_t signed_command = test::sample_command();
  signed_command.mac.assign(32, 1);
  signed_command.mac_size = 32;
  expect_framing_checked<scanforge::command_t>(decode_command, signed_command, "SCANFORGE_COMMAND");
  expect_framing_checked<scanforge::command_t>(decode_command, test::sample_command(), "SCANFORGE_COMMAND");
}

TEST(BusMessages, CommandBadFieldsAreRejected) {
  const std::string what = "SCANFORGE_COMMAND";
  const Bytes good = encode(test::sample_command());
  auto with = [&](std::size_t offset, std::int64_t value, int width) {
    Bytes b = good;
    put_be(b, offset, value, width);
    return b;
  };
  expect_rejected(decode_command, with(kCommand, 0, 1), what, "command 0 is not START");
  expect_rejected(decode_command, with(kCommand, 5, 1), what, "command 5");
  expect_rejected(decode_command, with(kFirst, -1, 4), what, "RESEND first_chunk -1 is negative");
  expect_rejected(decode_command, with(kLast, 1, 4), what, "RESEND last_chunk 1 is before first_chunk 2");
  expect_rejected(decode_command, with(kMacSize, -1, 2), what, "mac_size -1 is not in 0..32");
  expect_rejected(decode_command, with(kMacSize, 33, 2), what, "mac_size 33 is not in 0..32");
  Bytes sixteen = good;
  put_be(sixteen, kMacSize, 16, 2);
  sixteen.resize(sixteen.size() + 16);
  expect_rejected(decode_command, sixteen, what, "mac_size 16 is neither 0 nor 32");
  expect_rejected(decode_command, with(kSenderLength, 0, 4), what, "sender length 0");
  expect_rejected(decode_command, with(kSenderLength, -100, 4), what, "sender length -100");
  Bytes no_nul = good;
  no_nul[kSender + 14] = '!';
  expect_rejected(decode_command, no_nul, what, "sender does not end in a NUL");

  scanforge::command_t newline_sender = test::sample_command();
  newline_sender.sender = "scanmon\nfake log line";
  expect_rejected(decode_command, encode(newline_sender), what, "sender has a control character");

  scanforge::command_t long_sender = test::sample_command();
  long_sender.sender = std::string(65, 's');
  expect_rejected(decode_command, encode(long_sender), what, "sender length 66 is not in 1..65");
  long_sender.sender.pop_back();
  const Bytes ok = encode(long_sender);
  scanforge::command_t out;
  EXPECT_TRUE(decode_command(ok.data(), ok.size(), out).is_ok());

  // Chunk ranges are RESEND's only: a START with any numbers there is fine.
  scanforge::command_t start = test::sample_command(scanforge::command_t::START);
  start.first_chunk = -4;
  start.last_chunk = -9;
  const Bytes start_bytes = encode(start);
  EXPECT_TRUE(decode_command(start_bytes.data(), start_bytes.size(), out).is_ok());
}

TEST(BusMessages, OneTypeIsNotTakenForAnother) {
  const Bytes status = encode(test::sample_status());
  scanforge::preview_t preview;
  scanforge::mesh_chunk_t chunk;
  scanforge::command_t command;
  EXPECT_EQ(decode_preview(status.data(), status.size(), preview).code(), StatusCode::corrupt_data);
  EXPECT_EQ(decode_mesh_chunk(status.data(), status.size(), chunk).code(), StatusCode::corrupt_data);
  EXPECT_EQ(decode_command(status.data(), status.size(), command).code(), StatusCode::corrupt_data);
}

TEST(BusMessages, Crc32IsZlibs) {
  const std::string text = "123456789";
  EXPECT_EQ(crc32_of(text.data(), text.size()), 0xCBF43926u);  // the CRC-32 check value
  EXPECT_EQ(crc32_of(nullptr, 0), 0u);
}

// The fuzz seeds are written by LCM's own Python encoder (tests/fuzz/make_lcm_seeds.py): an
// independent encoder whose good messages must decode here, and whose broken ones must not.
template <typename Message>
void expect_seeds_judged(const char* corpus, Decoder<Message> decode) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(SF_SOURCE_DIR) / "tests/fuzz/corpus" / corpus;
  if (!fs::is_directory(dir)) GTEST_SKIP() << "no seed corpus at " << dir;
  int good = 0, broken = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with("frames_")) continue;  // several messages in one file
    std::ifstream in(entry.path(), std::ios::binary);
    const Bytes bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Message out{};
    const Status s = decode(bytes.data(), bytes.size(), out);
    if (name.starts_with("broken_")) {
      EXPECT_FALSE(s.is_ok()) << name;
      ++broken;
    } else {
      EXPECT_TRUE(s.is_ok()) << name << ": " << s.message();
      ++good;
    }
  }
  EXPECT_GT(good, 0);
  EXPECT_GT(broken, 0);
}

TEST(BusMessages, LcmPythonEncodingsOfTheSeedsAreJudgedRight) {
  expect_seeds_judged<scanforge::status_t>("lcm_status", decode_status);
  expect_seeds_judged<scanforge::preview_t>("lcm_preview", decode_preview);
  expect_seeds_judged<scanforge::mesh_chunk_t>("lcm_mesh_chunk", decode_mesh_chunk);
  expect_seeds_judged<scanforge::command_t>("lcm_command", decode_command);
}

}  // namespace
}  // namespace sf::bus
