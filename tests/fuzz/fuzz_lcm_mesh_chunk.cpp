// Fuzzes sf::bus::decode_mesh_chunk, and MeshReassembler on the chunks it accepts. The input
// is a run of messages (fuzz_lcm.hpp: for_each_frame), so that meshes of several chunks, in any
// order, with duplicates and lies, reach the reassembler.
// Invariants: a rejection is corrupt_data, one line naming the type, output unchanged; an
// accepted chunk is in range, matches its CRC and encodes back to the same bytes; the
// reassembler's rejections say why in one line, it holds at most kMaxIncomplete meshes, its
// gaps lie inside their meshes, and every file it completes has the claimed size and CRC.
#include <string>

#include "bus/mesh_chunks.hpp"
#include "bus/messages.hpp"
#include "fuzz_lcm.hpp"

namespace {

using scanforge::mesh_chunk_t;
using sf::bus::MeshReassembler;

// Small enough for libFuzzer's -malloc_limit_mb=256 even when a mesh completes.
constexpr std::int64_t kFuzzMaxMeshBytes = 16 << 20;

void check_chunk(const mesh_chunk_t& c) {
  sf::fuzz::check(c.size >= 0 && c.size <= mesh_chunk_t::MAX_DATA && static_cast<std::size_t>(c.size) == c.data.size(),
                  "accepted chunk has a bad size");
  sf::fuzz::check(c.index >= 0 && c.index < c.count && c.total_bytes >= 0, "accepted chunk has a bad index or total");
  sf::fuzz::check(c.compression == mesh_chunk_t::NONE || c.compression == mesh_chunk_t::ZSTD, "unknown compression");
  sf::fuzz::check(!c.file_name.empty() && c.file_name.size() <= 255 && c.file_name.find('/') == std::string::npos &&
                      c.file_name != "." && c.file_name != "..",
                  "accepted file name is not a base name", c.file_name);
  sf::fuzz::check(sf::bus::crc32_of(c.data.data(), c.data.size()) == static_cast<std::uint32_t>(c.crc32),
                  "accepted chunk fails its CRC");
}

void check_reassembler(MeshReassembler& r, const mesh_chunk_t& chunk) {
  std::string error;
  const MeshReassembler::Added added = r.add(chunk, &error);
  if (added == MeshReassembler::Added::rejected) sf::fuzz::check_one_line(error, "reassembler error is not one line");
  sf::fuzz::check(r.incomplete() <= MeshReassembler::kMaxIncomplete, "too many incomplete meshes");
  for (const MeshReassembler::Missing& m : r.missing(8)) {
    sf::fuzz::check(m.first_chunk >= 0 && m.first_chunk <= m.last_chunk, "a gap runs backwards");
  }
  MeshReassembler::File file;
  while (r.take(file)) {
    sf::fuzz::check(added == MeshReassembler::Added::completed, "a file came out of a chunk that did not complete it");
    sf::fuzz::check(static_cast<std::int64_t>(file.bytes.size()) <= kFuzzMaxMeshBytes, "file over the cap");
    if (file.mesh_id == chunk.mesh_id) {
      sf::fuzz::check(static_cast<std::int64_t>(file.bytes.size()) == chunk.total_bytes, "file of another size");
      sf::fuzz::check(
          sf::bus::crc32_of(file.bytes.data(), file.bytes.size()) == static_cast<std::uint32_t>(chunk.file_crc32),
          "file fails its CRC");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  MeshReassembler reassembler(kFuzzMaxMeshBytes);
  sf::fuzz::for_each_frame(data, size, [&](const std::uint8_t* frame, std::size_t frame_size) {
    mesh_chunk_t chunk{};  // lcm-gen leaves the numbers uninitialized otherwise
    chunk.file_name = "sentinel";
    if (!sf::fuzz::decode_checked(sf::bus::decode_mesh_chunk, frame, frame_size, chunk, "SCANFORGE_MESH chunk")) {
      return;
    }
    check_chunk(chunk);
    check_reassembler(reassembler, chunk);
  });
  return 0;
}
