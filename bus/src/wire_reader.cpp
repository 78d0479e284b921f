#include "wire_reader.hpp"

#include <cinttypes>
#include <cstdio>
#include <cstring>

namespace sf::bus {

WireReader::WireReader(const void* data, std::size_t size, const char* what)
    : data_(static_cast<const std::uint8_t*>(data)), size_(data == nullptr ? 0 : size), what_(what) {}

void WireReader::set_error(const std::string& problem) {
  if (error_.empty()) error_ = problem;
}

Status WireReader::fail(const std::string& problem) const {
  return {StatusCode::corrupt_data, std::string(what_) + ": " + problem};
}

bool WireReader::take(std::size_t bytes, const char* field) {
  if (!ok()) return false;
  const std::size_t left = size_ - pos_;
  if (bytes > left) {
    set_error("truncated at " + std::string(field) + " (needs " + std::to_string(bytes) + " bytes, " +
              std::to_string(left) + " left)");
    return false;
  }
  pos_ += bytes;
  return true;
}

void WireReader::fingerprint(std::int64_t expected, const char* type_name) {
  const std::size_t at = pos_;
  if (!take(8, "the fingerprint")) return;
  std::uint64_t got = 0;
  for (int i = 0; i < 8; ++i) got = (got << 8) | data_[at + static_cast<std::size_t>(i)];
  if (got != static_cast<std::uint64_t>(expected)) {
    char line[96];
    std::snprintf(line, sizeof line, "fingerprint 0x%016" PRIx64 " is not %s's 0x%016" PRIx64, got, type_name,
                  static_cast<std::uint64_t>(expected));
    set_error(line);
  }
}

void WireReader::skip(std::size_t bytes, const char* field) { take(bytes, field); }

std::int64_t WireReader::integer(int bytes, const char* field) {
  const std::size_t at = pos_;
  if (!take(static_cast<std::size_t>(bytes), field)) return 0;
  std::uint64_t bits = 0;
  for (int i = 0; i < bytes; ++i) bits = (bits << 8) | data_[at + static_cast<std::size_t>(i)];
  const int unused = 64 - 8 * bytes;
  // Sign-extend from the field's width (two's complement on the wire).
  return unused == 0 ? static_cast<std::int64_t>(bits) : static_cast<std::int64_t>(bits << unused) >> unused;
}

void WireReader::string(const char* field, std::size_t max_chars) {
  const std::int64_t length = integer(4, field);
  if (!ok()) return;
  const std::string name(field);
  if (length < 1 || static_cast<std::uint64_t>(length) > max_chars + 1) {
    set_error(name + " length " + std::to_string(length) + " is not in 1.." + std::to_string(max_chars + 1) +
              " (it counts the NUL)");
    return;
  }
  const std::size_t at = pos_;
  if (!take(static_cast<std::size_t>(length), field)) return;
  const std::size_t chars = static_cast<std::size_t>(length) - 1;
  if (data_[at + chars] != 0) {
    set_error(name + " does not end in a NUL");
  } else if (std::memchr(data_ + at, 0, chars) != nullptr) {
    set_error(name + " has a NUL inside it");
  }
}

void WireReader::byte_array(std::int64_t count, std::int64_t max_count, const char* size_field, const char* field) {
  if (!ok()) return;
  if (count < 0 || count > max_count) {
    set_error(std::string(size_field) + " " + std::to_string(count) + " is not in 0.." + std::to_string(max_count));
    return;
  }
  take(static_cast<std::size_t>(count), field);
}

Status WireReader::finish(const char* last_field) {
  if (ok() && pos_ != size_) {
    const std::size_t extra = size_ - pos_;
    set_error(std::to_string(extra) + (extra == 1 ? " trailing byte after " : " trailing bytes after ") + last_field);
  }
  if (!ok()) return fail(error_);
  return Status::ok();
}

}  // namespace sf::bus
