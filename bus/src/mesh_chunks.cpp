// make_mesh_chunks: the exported file (zstd-compressed when asked) cut into SCANFORGE_MESH chunks.
#include "bus/mesh_chunks.hpp"

#include <zstd.h>

#include <algorithm>

#include "base/quote.hpp"
#include "bus/messages.hpp"
#include "file_name.hpp"

namespace sf::bus {
namespace {

Status invalid(const std::string& what) { return {StatusCode::invalid_argument, "mesh chunks: " + what}; }

Status compress(const std::vector<std::uint8_t>& file, int level, std::vector<std::uint8_t>& out) {
  if (level < ZSTD_minCLevel() || level > ZSTD_maxCLevel()) {
    return invalid("zstd level " + std::to_string(level) + " is not in " + std::to_string(ZSTD_minCLevel()) + ".." +
                   std::to_string(ZSTD_maxCLevel()));
  }
  out.resize(ZSTD_compressBound(file.size()));
  const std::size_t written = ZSTD_compress(out.data(), out.size(), file.data(), file.size(), level);
  if (ZSTD_isError(written)) return invalid(std::string("zstd failed: ") + ZSTD_getErrorName(written));
  out.resize(written);
  return Status::ok();
}

}  // namespace

Status make_mesh_chunks(const std::vector<std::uint8_t>& file, std::int64_t mesh_id, const std::string& file_name,
                        std::int64_t utime, const ChunkingOptions& options, std::vector<scanforge::mesh_chunk_t>& out) {
  using scanforge::mesh_chunk_t;
  if (const char* problem = file_name_problem(file_name)) {
    return invalid("file name '" + escape_text(file_name) + "' " + problem);
  }
  if (options.max_data < 1 || options.max_data > mesh_chunk_t::MAX_DATA) {
    return invalid("max_data " + std::to_string(options.max_data) + " is not in 1.." +
                   std::to_string(mesh_chunk_t::MAX_DATA));
  }
  if (file.size() > static_cast<std::size_t>(kMaxMeshBytes)) {
    return invalid(escape_text(file_name) + " has " + std::to_string(file.size()) + " bytes, more than " +
                   std::to_string(kMaxMeshBytes));
  }
  std::vector<std::uint8_t> compressed;
  if (options.zstd) {
    if (Status s = compress(file, options.zstd_level, compressed); !s) return s;
  }
  const std::vector<std::uint8_t>& payload = options.zstd ? compressed : file;
  const std::size_t per_chunk = static_cast<std::size_t>(options.max_data);
  const std::size_t count = std::max<std::size_t>(1, (payload.size() + per_chunk - 1) / per_chunk);
  if (count > static_cast<std::size_t>(kMaxMeshChunks)) {
    return invalid(escape_text(file_name) + " would take " + std::to_string(count) + " chunks, more than " +
                   std::to_string(kMaxMeshChunks) + " (raise max_data)");
  }

  const auto file_crc = static_cast<std::int32_t>(crc32_of(file.data(), file.size()));
  out.clear();
  out.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    mesh_chunk_t& chunk = out[i];
    const std::size_t begin = i * per_chunk;
    const std::size_t end = std::min(payload.size(), begin + per_chunk);
    chunk.utime = utime;
    chunk.mesh_id = mesh_id;
    chunk.file_name = file_name;
    chunk.index = static_cast<std::int32_t>(i);
    chunk.count = static_cast<std::int32_t>(count);
    chunk.total_bytes = static_cast<std::int64_t>(file.size());
    chunk.file_crc32 = file_crc;
    // Copies, not the constants themselves: lcm-gen declares them without a definition to bind to.
    chunk.compression = options.zstd ? std::int8_t{mesh_chunk_t::ZSTD} : std::int8_t{mesh_chunk_t::NONE};
    chunk.data.assign(payload.begin() + static_cast<std::ptrdiff_t>(begin),
                      payload.begin() + static_cast<std::ptrdiff_t>(end));
    chunk.size = static_cast<std::int32_t>(chunk.data.size());
    chunk.crc32 = static_cast<std::int32_t>(crc32_of(chunk.data.data(), chunk.data.size()));
  }
  return Status::ok();
}

}  // namespace sf::bus
