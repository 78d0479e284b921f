#pragma once
// Checked decoding of the LCM message types (bus/messages/*.lcm). lcm-gen's own decode
// trusts the lengths it reads (a string length of 0 or a negative array size makes it allocate
// without bound or read out of range), so every decoder here first walks the wire format
// itself, then decodes, then checks the values. A malformed message is rejected with
// corrupt_data and one line naming the type and the field; nothing throws, nothing crashes.
#include <cstddef>
#include <cstdint>

#include <scanforge/command_t.hpp>
#include <scanforge/mesh_chunk_t.hpp>
#include <scanforge/preview_t.hpp>
#include <scanforge/status_t.hpp>

#include "base/status.hpp"

namespace sf::bus {

// data/size: an LCM message body as a subscriber gets it (fingerprint included).
// status: state and tracking in range, last_error_length in 0..200, finite numbers.
Status decode_status(const void* data, std::size_t size, scanforge::status_t& out);
// preview: width/height equal WIDTH/HEIGHT.
Status decode_preview(const void* data, std::size_t size, scanforge::preview_t& out);
// mesh chunk: size in 0..MAX_DATA, 0 <= index < count, total_bytes >= 0, compression known,
// file_name a plain base name (no '/' or control character, not "." or "..", at most 255
// bytes), crc32 matches data.
Status decode_mesh_chunk(const void* data, std::size_t size, scanforge::mesh_chunk_t& out);
// command: a known command, mac_size 0 or 32, sender at most 64 bytes and no control
// character, RESEND with
// 0 <= first_chunk <= last_chunk. Says nothing of the MAC: see command_auth.hpp.
Status decode_command(const void* data, std::size_t size, scanforge::command_t& out);

// CRC-32 as zlib computes it (the mesh chunks' crc32 and file_crc32).
std::uint32_t crc32_of(const void* data, std::size_t size);

}  // namespace sf::bus
