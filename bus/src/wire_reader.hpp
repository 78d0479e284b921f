#pragma once
// Walks an LCM message's wire format before lcm-gen's decode may touch it: every length is
// checked against what is left, and the first problem is kept as one line. Internal to the bus.
#include <cstddef>
#include <cstdint>
#include <string>

#include "base/status.hpp"

namespace sf::bus {

class WireReader {
 public:
  // what: the message as the user knows it, e.g. "SCANFORGE_MESH chunk".
  WireReader(const void* data, std::size_t size, const char* what);

  // The 8-byte fingerprint lcm-gen puts first: type_name's getHash().
  void fingerprint(std::int64_t expected, const char* type_name);
  // Fixed-size fields that need no look (integers, floats, fixed arrays).
  void skip(std::size_t bytes, const char* field);
  // A big-endian signed integer of 1, 2, 4 or 8 bytes; 0 once something failed.
  std::int64_t integer(int bytes, const char* field);
  // An LCM string: int32 length counting the NUL, the bytes, the NUL; at most max_chars before it.
  void string(const char* field, std::size_t max_chars);
  // A variable byte array whose size field (size_field) held count.
  void byte_array(std::int64_t count, std::int64_t max_count, const char* size_field, const char* field);

  bool ok() const { return error_.empty(); }
  // ok when every byte was walked and nothing failed; otherwise corrupt_data with the first problem.
  Status finish(const char* last_field);
  // For value checks after the walk: corrupt_data "<what>: <problem>".
  Status fail(const std::string& problem) const;

 private:
  bool take(std::size_t bytes, const char* field);
  void set_error(const std::string& problem);

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  const char* what_;
  std::string error_;
};

}  // namespace sf::bus
