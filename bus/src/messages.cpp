// Checked decoders: walk the wire format (bus/wire_reader.hpp), then lcm-gen's decode, then the
// values. The output is written only when the whole message is good.
#include "bus/messages.hpp"

#include <zlib.h>

#include <cmath>
#include <string>
#include <utility>

#include "base/quote.hpp"
#include "bus/appliance_state.hpp"
#include "bus/command_auth.hpp"
#include "file_name.hpp"
#include "wire_reader.hpp"

namespace sf::bus {
namespace {

constexpr const char* kStatusWhat = "SCANFORGE_STATUS";
constexpr const char* kPreviewWhat = "SCANFORGE_PREVIEW";
constexpr const char* kMeshWhat = "SCANFORGE_MESH chunk";
constexpr const char* kCommandWhat = "SCANFORGE_COMMAND";
constexpr std::size_t kStatusErrorBytes = 200;  // status_t.last_error
constexpr std::size_t kPreviewPixels = 19200;   // preview_t.pixels
constexpr std::int64_t kMacBytes = 32;

std::string out_of_range(const char* field, std::int64_t value, std::int64_t low, std::int64_t high) {
  return std::string(field) + " " + std::to_string(value) + " is not in " + std::to_string(low) + ".." +
         std::to_string(high);
}

bool in_range(std::int64_t value, std::int64_t low, std::int64_t high) { return value >= low && value <= high; }

// lcm-gen's decode, on bytes the walk has already passed; out is written only on success.
template <typename Message>
Status generated_decode(const WireReader& wire, const void* data, std::size_t size, Message& out) {
  Message decoded;
  const int length = static_cast<int>(size);
  if (decoded.decode(data, 0, length) != length) return wire.fail("lcm-gen's decode refused it");
  out = std::move(decoded);
  return Status::ok();
}

Status check_status_values(const WireReader& wire, const scanforge::status_t& m) {
  if (!in_range(m.state, 0, kApplianceStateCount - 1))
    return wire.fail(out_of_range("state", m.state, 0, kApplianceStateCount - 1));
  if (!in_range(m.tracking, 0, 2)) return wire.fail(out_of_range("tracking", m.tracking, 0, 2));
  if (!in_range(m.deadline_level, 0, 3)) return wire.fail(out_of_range("deadline_level", m.deadline_level, 0, 3));
  if (!in_range(m.export_pending, 0, 1)) return wire.fail(out_of_range("export_pending", m.export_pending, 0, 1));
  if (!in_range(m.last_error_length, 0, kStatusErrorBytes)) {
    return wire.fail(out_of_range("last_error_length", m.last_error_length, 0, kStatusErrorBytes));
  }
  const std::pair<const char*, float> numbers[] = {
      {"fps", m.fps},
      {"frame_ms", m.frame_ms},
      {"preprocess_ms", m.preprocess_ms},
      {"track_ms", m.track_ms},
      {"integrate_ms", m.integrate_ms},
      {"raycast_ms", m.raycast_ms},
      {"tracking_rms_m", m.tracking_rms_m},
      {"inlier_ratio", m.inlier_ratio},
      {"volume_use", m.volume_use},
  };
  for (const auto& [field, value] : numbers) {
    if (!std::isfinite(value)) return wire.fail(std::string(field) + " is not a finite number");
  }
  return Status::ok();
}

}  // namespace

std::uint32_t crc32_of(const void* data, std::size_t size) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  const auto* bytes = static_cast<const Bytef*>(data);
  // zlib takes uInt lengths: feed a huge buffer in pieces.
  while (size > 0) {
    const uInt piece = size > (1u << 30) ? (1u << 30) : static_cast<uInt>(size);
    crc = ::crc32(crc, bytes, piece);
    bytes += piece;
    size -= piece;
  }
  return static_cast<std::uint32_t>(crc);
}

Status decode_status(const void* data, std::size_t size, scanforge::status_t& out) {
  WireReader wire(data, size, kStatusWhat);
  wire.fingerprint(scanforge::status_t::getHash(), "status_t");
  // utime, seq, state, tracking, 8 floats, 4 counters, volume_use, deadline_level, degraded_frames,
  // scans_exported, export_pending, last_error_length, last_error: fixed size.
  wire.skip(8 + 8 + 1 + 1 + 8 * 4 + 4 * 8 + 4 + 1 + 8 + 4 + 1 + 2 + kStatusErrorBytes, "the status fields");
  if (Status s = wire.finish("last_error"); !s) return s;
  scanforge::status_t decoded;
  if (Status s = generated_decode(wire, data, size, decoded); !s) return s;
  if (Status s = check_status_values(wire, decoded); !s) return s;
  out = decoded;
  return Status::ok();
}

Status decode_preview(const void* data, std::size_t size, scanforge::preview_t& out) {
  WireReader wire(data, size, kPreviewWhat);
  wire.fingerprint(scanforge::preview_t::getHash(), "preview_t");
  wire.skip(8 + 8, "utime/frame");
  const std::int64_t width = wire.integer(2, "width");
  const std::int64_t height = wire.integer(2, "height");
  wire.skip(kPreviewPixels, "pixels");
  if (Status s = wire.finish("pixels"); !s) return s;
  if (width != scanforge::preview_t::WIDTH || height != scanforge::preview_t::HEIGHT) {
    return wire.fail("size " + std::to_string(width) + "x" + std::to_string(height) + " is not " +
                     std::to_string(scanforge::preview_t::WIDTH) + "x" + std::to_string(scanforge::preview_t::HEIGHT));
  }
  return generated_decode(wire, data, size, out);
}

Status decode_mesh_chunk(const void* data, std::size_t size, scanforge::mesh_chunk_t& out) {
  using scanforge::mesh_chunk_t;
  WireReader wire(data, size, kMeshWhat);
  wire.fingerprint(mesh_chunk_t::getHash(), "mesh_chunk_t");
  wire.skip(8 + 8, "utime/mesh_id");
  wire.string("file_name", kMaxFileNameBytes);
  wire.skip(4 + 4 + 8 + 4 + 1 + 4, "index..crc32");
  const std::int64_t data_size = wire.integer(4, "size");
  wire.byte_array(data_size, mesh_chunk_t::MAX_DATA, "size", "data");
  if (Status s = wire.finish("data"); !s) return s;

  mesh_chunk_t chunk;
  if (Status s = generated_decode(wire, data, size, chunk); !s) return s;
  if (const char* problem = file_name_problem(chunk.file_name)) return wire.fail("file_name " + std::string(problem));
  if (chunk.count < 1) return wire.fail("count " + std::to_string(chunk.count) + " is not at least 1");
  if (!in_range(chunk.index, 0, chunk.count - 1))
    return wire.fail(out_of_range("index", chunk.index, 0, chunk.count - 1));
  if (chunk.total_bytes < 0) return wire.fail("total_bytes " + std::to_string(chunk.total_bytes) + " is negative");
  if (chunk.compression != mesh_chunk_t::NONE && chunk.compression != mesh_chunk_t::ZSTD) {
    return wire.fail("compression " + std::to_string(chunk.compression) + " is neither NONE (0) nor ZSTD (1)");
  }
  const std::uint32_t crc = crc32_of(chunk.data.data(), chunk.data.size());
  if (crc != static_cast<std::uint32_t>(chunk.crc32)) {
    return wire.fail("crc32 " + std::to_string(static_cast<std::uint32_t>(chunk.crc32)) + " of chunk " +
                     std::to_string(chunk.index) + " does not match its data (" + std::to_string(crc) + ")");
  }
  out = std::move(chunk);
  return Status::ok();
}

Status decode_command(const void* data, std::size_t size, scanforge::command_t& out) {
  using scanforge::command_t;
  WireReader wire(data, size, kCommandWhat);
  wire.fingerprint(command_t::getHash(), "command_t");
  wire.skip(8, "utime");
  wire.string("sender", kMaxSenderBytes);
  wire.skip(8 + 1 + 8 + 4 + 4, "nonce..last_chunk");
  const std::int64_t mac_size = wire.integer(2, "mac_size");
  wire.byte_array(mac_size, kMacBytes, "mac_size", "mac");
  if (Status s = wire.finish("mac"); !s) return s;
  if (mac_size != 0 && mac_size != kMacBytes) {
    return wire.fail("mac_size " + std::to_string(mac_size) + " is neither 0 nor " + std::to_string(kMacBytes));
  }

  command_t command;
  if (Status s = generated_decode(wire, data, size, command); !s) return s;
  for (const char c : command.sender) {
    if (is_control_byte(c)) return wire.fail("sender has a control character");
  }
  if (!in_range(command.command, command_t::START, command_t::RESEND)) {
    return wire.fail("command " + std::to_string(command.command) +
                     " is not START (1), STOP (2), EXPORT (3) or RESEND (4)");
  }
  if (command.command == command_t::RESEND) {
    if (command.first_chunk < 0)
      return wire.fail("RESEND first_chunk " + std::to_string(command.first_chunk) + " is negative");
    if (command.last_chunk < command.first_chunk) {
      return wire.fail("RESEND last_chunk " + std::to_string(command.last_chunk) + " is before first_chunk " +
                       std::to_string(command.first_chunk));
    }
  }
  out = std::move(command);
  return Status::ok();
}

}  // namespace sf::bus
