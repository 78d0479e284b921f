#pragma once
// Sample messages and wire-byte helpers for the bus tests.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <scanforge/command_t.hpp>
#include <scanforge/mesh_chunk_t.hpp>
#include <scanforge/preview_t.hpp>
#include <scanforge/status_t.hpp>

#include "bus/messages.hpp"

namespace sf::bus::test {

using Bytes = std::vector<std::uint8_t>;

template <typename Message>
Bytes encode(const Message& message) {
  Bytes bytes(static_cast<std::size_t>(message.getEncodedSize()));
  const int size = static_cast<int>(bytes.size());
  if (message.encode(bytes.data(), 0, size) != size) bytes.clear();
  return bytes;
}

// Overwrites bytes [offset, offset + width) with value, big-endian as LCM writes it.
inline void put_be(Bytes& bytes, std::size_t offset, std::int64_t value, int width) {
  for (int i = 0; i < width; ++i) {
    bytes.at(offset + static_cast<std::size_t>(i)) =
        static_cast<std::uint8_t>(static_cast<std::uint64_t>(value) >> (8 * (width - 1 - i)));
  }
}

inline scanforge::status_t sample_status() {
  scanforge::status_t m{};
  m.utime = 1'765'000'000'000'000;
  m.seq = 42;
  m.state = 2;
  m.tracking = 0;
  m.fps = 29.5f;
  m.frame_ms = 21.0f;
  m.preprocess_ms = 2.0f;
  m.track_ms = 9.0f;
  m.integrate_ms = 6.0f;
  m.raycast_ms = 4.0f;
  m.tracking_rms_m = 0.004f;
  m.inlier_ratio = 0.8f;
  m.frames = 120;
  m.frames_tracked = 118;
  m.frames_lost = 2;
  m.frames_dropped = 1;
  m.volume_use = 0.25f;
  m.deadline_level = 1;
  m.degraded_frames = 7;
  m.scans_exported = 1;
  m.export_pending = 0;
  const std::string error = "export: disk full";
  m.last_error_length = static_cast<std::int16_t>(error.size());
  std::memcpy(m.last_error, error.data(), error.size());
  return m;
}

inline scanforge::preview_t sample_preview() {
  scanforge::preview_t m{};
  m.utime = 1'765'000'000'000'000;
  m.frame = 99;
  m.width = scanforge::preview_t::WIDTH;
  m.height = scanforge::preview_t::HEIGHT;
  for (std::size_t i = 0; i < sizeof m.pixels; ++i) m.pixels[i] = static_cast<std::uint8_t>(i * 7);
  return m;
}

inline scanforge::mesh_chunk_t sample_chunk(const std::string& file_name = "scan.ply") {
  scanforge::mesh_chunk_t m;
  m.utime = 1'765'000'000'000'000;
  m.mesh_id = 1765000000;
  m.file_name = file_name;
  m.index = 1;
  m.count = 3;
  m.total_bytes = 100;
  m.file_crc32 = 12345;
  m.compression = scanforge::mesh_chunk_t::NONE;
  m.data = {1, 2, 3, 4, 5};
  m.size = static_cast<std::int32_t>(m.data.size());
  m.crc32 = static_cast<std::int32_t>(crc32_of(m.data.data(), m.data.size()));
  return m;
}

inline scanforge::command_t sample_command(std::int8_t command = scanforge::command_t::RESEND) {
  scanforge::command_t m;
  m.utime = 1'765'000'000'000'000;
  m.sender = "scanmon@laptop";
  m.nonce = 7;
  m.command = command;
  m.mesh_id = 1765000000;
  m.first_chunk = 2;
  m.last_chunk = 5;
  m.mac_size = 0;
  return m;
}

}  // namespace sf::bus::test
