#pragma once
// Shared by the fuzz_lcm_* targets (the checked LCM decoders of bus/messages.hpp).
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.hpp"
#include "fuzz_common.hpp"

namespace sf::fuzz {

// A rejection is corrupt_data, one line, starting with the type's name.
inline void check_rejection(const Status& s, std::string_view type) {
  check(s.code() == StatusCode::corrupt_data, "decoder error is not corrupt_data", s.message());
  check_one_line(s.message(), "decoder error is not one line");
  check(s.message().starts_with(std::string(type) + ": "), "decoder error does not name the type", s.message());
}

template <typename Message>
std::vector<std::uint8_t> encoded(const Message& message) {
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(message.getEncodedSize()));
  const int length = static_cast<int>(bytes.size());
  check(message.encode(bytes.data(), 0, length) == length, "message does not encode");
  return bytes;
}

// An accepted message encodes back to exactly the bytes it came from: the decoder neither
// dropped nor invented anything.
template <typename Message>
void check_reencodes(const Message& message, const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> again = encoded(message);
  check(again.size() == size && std::memcmp(again.data(), data, size) == 0, "accepted message encodes differently");
}

// Decodes data with decode into out. A rejection must be check_rejection's kind and leave out as
// it was; an acceptance must re-encode to data. Returns whether data was accepted.
template <typename Message, typename Decode>
bool decode_checked(Decode decode, const std::uint8_t* data, std::size_t size, Message& out, std::string_view type) {
  const std::vector<std::uint8_t> before = encoded(out);
  const Status s = decode(data, size, out);
  if (!s) {
    check_rejection(s, type);
    check(encoded(out) == before, "failed decode changed its output");
    return false;
  }
  check_reencodes(out, data, size);
  return true;
}

// The multi-message targets read their input as frames: a 4-byte big-endian length, then that
// many bytes. Where a length does not fit in what is left, the rest is one frame: so a bare
// LCM message (whose fingerprint reads as a huge length) is a one-frame input.
template <typename Visit>
void for_each_frame(const std::uint8_t* data, std::size_t size, Visit visit) {
  while (size > 0) {
    std::size_t frame = size;
    std::size_t header = 0;
    if (size >= 4) {
      const std::uint32_t length = (std::uint32_t{data[0]} << 24) | (std::uint32_t{data[1]} << 16) |
                                   (std::uint32_t{data[2]} << 8) | std::uint32_t{data[3]};
      if (length <= size - 4) {
        header = 4;
        frame = length;
      }
    }
    visit(data + header, frame);
    data += header + frame;
    size -= header + frame;
  }
}

}  // namespace sf::fuzz
