#pragma once
// A mesh file as SCANFORGE_MESH chunks, and back. Runs on the I/O thread (appliance) and in
// scanmon: it allocates.
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <scanforge/mesh_chunk_t.hpp>

#include "base/status.hpp"

namespace sf::bus {

// What one mesh may claim: make_mesh_chunks refuses more, and MeshReassembler rejects a chunk
// that claims more, so that a hostile chunk cannot make it allocate without bound.
inline constexpr std::int64_t kMaxMeshBytes = std::int64_t{512} << 20;  // the file, 512 MiB
inline constexpr std::int32_t kMaxMeshChunks = 1 << 16;                 // 4 GiB at MAX_DATA

struct ChunkingOptions {
  bool zstd = false;  // compress the file as one zstd frame first (compression = ZSTD)
  int zstd_level = 3;
  int max_data = scanforge::mesh_chunk_t::MAX_DATA;  // bytes of data per chunk, 1..MAX_DATA
};

// Splits file (the exported file's bytes) into chunks 0..count-1, each with its CRC, the file's
// size and CRC, and utime. An empty file gives one chunk of size 0. invalid_argument for a bad
// file name or option, a file over kMaxMeshBytes, or more than kMaxMeshChunks chunks.
Status make_mesh_chunks(const std::vector<std::uint8_t>& file, std::int64_t mesh_id, const std::string& file_name,
                        std::int64_t utime, const ChunkingOptions& options, std::vector<scanforge::mesh_chunk_t>& out);

// Collects chunks of any number of meshes, in any order, with duplicates and losses. Holds at
// most kMaxIncomplete meshes at once (a new one evicts the one that has waited longest for a
// chunk) and remembers the last kRememberedComplete completed ones.
class MeshReassembler {
 public:
  static constexpr std::size_t kMaxIncomplete = 4;
  static constexpr std::size_t kRememberedComplete = 64;
  // max_mesh_bytes: the largest file a mesh may claim (total_bytes), at most kMaxMeshBytes.
  explicit MeshReassembler(std::int64_t max_mesh_bytes = kMaxMeshBytes);

  enum class Added {
    new_chunk,  // stored; the mesh is not complete yet
    duplicate,  // already had it (same mesh, index and crc): ignored
    completed,  // this chunk completed the mesh: take() it
    rejected,   // inconsistent with the mesh's earlier chunks (count, size, name, crc, ...)
                // or the completed file fails its size/CRC/decompression: *error says why
  };
  // chunk as decode_mesh_chunk() returned it (its own CRC already checked).
  Added add(const scanforge::mesh_chunk_t& chunk, std::string* error);

  // A run of missing chunks of an incomplete mesh, inclusive.
  struct Missing {
    std::int64_t mesh_id;
    std::int32_t first_chunk;
    std::int32_t last_chunk;
  };
  // Every incomplete mesh's gaps, counting as missing also the chunks after the highest index
  // seen. At most max_runs runs in all.
  std::vector<Missing> missing(std::size_t max_runs = 64) const;

  struct File {
    std::int64_t mesh_id = 0;
    std::string file_name;
    std::vector<std::uint8_t> bytes;  // decompressed: the exported file exactly
  };
  // Moves out a completed mesh; false when none is waiting. A completed mesh id stays known,
  // so that late duplicates of it are reported as duplicate, not started afresh.
  bool take(File& out);
  // Meshes begun and not complete.
  std::size_t incomplete() const;

 private:
  // What every chunk of one mesh must agree on.
  struct Identity {
    std::int64_t mesh_id = 0;
    std::string file_name;
    std::int32_t count = 0;
    std::int64_t total_bytes = 0;
    std::int32_t file_crc32 = 0;
    std::int8_t compression = 0;
  };
  struct Partial {
    Identity identity;
    std::int64_t max_payload = 0;                 // bytes the chunks' data may add up to
    std::vector<std::vector<std::uint8_t>> data;  // by index
    std::vector<std::int32_t> crc32;              // by index, of the chunks received
    std::vector<bool> received;
    std::int32_t received_count = 0;
    std::int64_t received_bytes = 0;
    std::uint64_t last_added = 0;
  };
  Added start(const scanforge::mesh_chunk_t& chunk, std::string* error);
  Added complete(std::size_t partial_index, std::string* error);

  std::int64_t max_mesh_bytes_;
  std::vector<Partial> partial_;
  std::deque<Identity> completed_;
  std::deque<File> ready_;
  std::uint64_t added_ = 0;
};

}  // namespace sf::bus
