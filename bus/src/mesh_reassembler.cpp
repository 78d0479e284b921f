// MeshReassembler: chunks in any order, duplicates and losses; a mesh's claims (size, count) are
// checked before anything is stored, and the stored data never exceeds what it claimed.
#include <zstd.h>

#include <algorithm>
#include <utility>

#include "base/quote.hpp"
#include "bus/mesh_chunks.hpp"
#include "bus/messages.hpp"

namespace sf::bus {
namespace {

using scanforge::mesh_chunk_t;
using Added = MeshReassembler::Added;

Added reject(std::string* error, const std::string& why) {
  if (error != nullptr) *error = why;
  return Added::rejected;
}

std::string mesh_name(std::int64_t mesh_id) { return "mesh " + std::to_string(mesh_id); }

// The most bytes the chunks' data of a mesh with this identity may add up to: the file itself,
// or the largest zstd frame of it.
std::int64_t max_payload_bytes(std::int64_t total_bytes, std::int8_t compression) {
  if (compression == mesh_chunk_t::NONE) return total_bytes;
  return static_cast<std::int64_t>(ZSTD_compressBound(static_cast<std::size_t>(total_bytes)));
}

// Why a first chunk's claims are impossible, or empty.
std::string implausible(const mesh_chunk_t& chunk, std::int64_t max_mesh_bytes) {
  if (chunk.total_bytes < 0 || chunk.total_bytes > max_mesh_bytes) {
    return "claims " + std::to_string(chunk.total_bytes) + " bytes, not in 0.." + std::to_string(max_mesh_bytes);
  }
  if (chunk.compression != mesh_chunk_t::NONE && chunk.compression != mesh_chunk_t::ZSTD) {
    return "compression " + std::to_string(chunk.compression) + " is unknown";
  }
  const std::int64_t payload = max_payload_bytes(chunk.total_bytes, chunk.compression);
  // Every chunk but an empty file's only one holds at least a byte, and at most MAX_DATA.
  const std::int64_t most = std::min<std::int64_t>(kMaxMeshChunks, std::max<std::int64_t>(1, payload));
  const std::int64_t full_chunks = (payload + mesh_chunk_t::MAX_DATA - 1) / mesh_chunk_t::MAX_DATA;
  const std::int64_t least = chunk.compression == mesh_chunk_t::NONE ? std::max<std::int64_t>(1, full_chunks) : 1;
  if (chunk.count < least || chunk.count > most) {
    return "count " + std::to_string(chunk.count) + " is not in " + std::to_string(least) + ".." +
           std::to_string(most) + " for " + std::to_string(chunk.total_bytes) + " bytes";
  }
  return {};
}

}  // namespace

MeshReassembler::MeshReassembler(std::int64_t max_mesh_bytes)
    : max_mesh_bytes_(std::clamp<std::int64_t>(max_mesh_bytes, 0, kMaxMeshBytes)) {}

MeshReassembler::Added MeshReassembler::add(const mesh_chunk_t& chunk, std::string* error) {
  const std::string name = mesh_name(chunk.mesh_id);
  if (chunk.size < 0 || chunk.size > mesh_chunk_t::MAX_DATA ||
      static_cast<std::size_t>(chunk.size) != chunk.data.size()) {
    return reject(error, name + ": chunk size " + std::to_string(chunk.size) + " does not match its data");
  }
  if (chunk.index < 0 || chunk.index >= chunk.count) {
    return reject(
        error, name + ": index " + std::to_string(chunk.index) + " is not below count " + std::to_string(chunk.count));
  }
  ++added_;
  for (const Identity& done : completed_) {
    if (done.mesh_id != chunk.mesh_id) continue;
    if (done.count == chunk.count && done.total_bytes == chunk.total_bytes && done.file_crc32 == chunk.file_crc32 &&
        done.file_name == chunk.file_name && done.compression == chunk.compression) {
      return Added::duplicate;
    }
    return reject(error, name + " was completed already, as another file than this chunk's");
  }
  const auto found = std::find_if(partial_.begin(), partial_.end(),
                                  [&](const Partial& p) { return p.identity.mesh_id == chunk.mesh_id; });
  if (found == partial_.end()) return start(chunk, error);

  Partial& mesh = *found;
  const Identity& id = mesh.identity;
  if (id.count != chunk.count || id.total_bytes != chunk.total_bytes || id.file_crc32 != chunk.file_crc32 ||
      id.compression != chunk.compression || id.file_name != chunk.file_name) {
    return reject(error, name + ": chunk " + std::to_string(chunk.index) +
                             " disagrees with the mesh's earlier chunks (count, size, crc, compression or name)");
  }
  const auto index = static_cast<std::size_t>(chunk.index);
  if (mesh.received[index]) {
    if (mesh.crc32[index] == chunk.crc32) return Added::duplicate;
    return reject(error, name + ": chunk " + std::to_string(chunk.index) + " differs from the one received before");
  }
  if (chunk.size == 0 && mesh.max_payload > 0)
    return reject(error, name + ": chunk " + std::to_string(chunk.index) + " is empty");
  if (mesh.received_bytes + chunk.size > mesh.max_payload) {
    return reject(error, name + ": chunks hold more than the " + std::to_string(mesh.max_payload) + " bytes it may");
  }
  mesh.data[index] = chunk.data;
  mesh.crc32[index] = chunk.crc32;
  mesh.received[index] = true;
  ++mesh.received_count;
  mesh.received_bytes += chunk.size;
  mesh.last_added = added_;
  if (mesh.received_count < id.count) return Added::new_chunk;
  return complete(static_cast<std::size_t>(found - partial_.begin()), error);
}

MeshReassembler::Added MeshReassembler::start(const mesh_chunk_t& chunk, std::string* error) {
  if (const std::string why = implausible(chunk, max_mesh_bytes_); !why.empty()) {
    return reject(error, mesh_name(chunk.mesh_id) + ": " + why);
  }
  if (partial_.size() >= kMaxIncomplete) {
    const auto oldest = std::min_element(partial_.begin(), partial_.end(), [](const Partial& a, const Partial& b) {
      return a.last_added < b.last_added;
    });
    partial_.erase(oldest);
  }
  Partial mesh;
  mesh.identity = {chunk.mesh_id, chunk.file_name, chunk.count, chunk.total_bytes, chunk.file_crc32, chunk.compression};
  mesh.max_payload = max_payload_bytes(chunk.total_bytes, chunk.compression);
  const auto count = static_cast<std::size_t>(chunk.count);
  mesh.data.resize(count);
  mesh.crc32.assign(count, 0);
  mesh.received.assign(count, false);
  partial_.push_back(std::move(mesh));
  // The mesh now exists: the chunk itself is checked and stored like any later one.
  const Added added = add(chunk, error);
  if (added == Added::rejected) {
    const auto it = std::find_if(partial_.begin(), partial_.end(),
                                 [&](const Partial& p) { return p.identity.mesh_id == chunk.mesh_id; });
    if (it != partial_.end() && it->received_count == 0) partial_.erase(it);
  }
  return added;
}

MeshReassembler::Added MeshReassembler::complete(std::size_t partial_index, std::string* error) {
  Partial mesh = std::move(partial_[partial_index]);
  partial_.erase(partial_.begin() + static_cast<std::ptrdiff_t>(partial_index));
  const Identity& id = mesh.identity;
  const std::string name = mesh_name(id.mesh_id) + " (" + escape_text(id.file_name) + ")";

  std::vector<std::uint8_t> payload;
  payload.reserve(static_cast<std::size_t>(mesh.received_bytes));
  for (std::vector<std::uint8_t>& piece : mesh.data) {
    payload.insert(payload.end(), piece.begin(), piece.end());
    std::vector<std::uint8_t>().swap(piece);
  }
  File file{id.mesh_id, id.file_name, {}};
  if (id.compression == mesh_chunk_t::NONE) {
    file.bytes = std::move(payload);
  } else {
    const unsigned long long content = ZSTD_getFrameContentSize(payload.data(), payload.size());
    if (content == ZSTD_CONTENTSIZE_UNKNOWN || content == ZSTD_CONTENTSIZE_ERROR ||
        content != static_cast<unsigned long long>(id.total_bytes)) {
      return reject(error,
                    name + ": the zstd frame does not say it holds " + std::to_string(id.total_bytes) + " bytes");
    }
    const std::size_t frame = ZSTD_findFrameCompressedSize(payload.data(), payload.size());
    if (ZSTD_isError(frame) || frame != payload.size())
      return reject(error, name + ": the chunks are not one zstd frame");
    file.bytes.resize(static_cast<std::size_t>(id.total_bytes));
    const std::size_t got = ZSTD_decompress(file.bytes.data(), file.bytes.size(), payload.data(), payload.size());
    if (ZSTD_isError(got)) return reject(error, name + ": zstd: " + ZSTD_getErrorName(got));
    if (got != file.bytes.size()) return reject(error, name + ": zstd gave " + std::to_string(got) + " bytes");
  }
  if (static_cast<std::int64_t>(file.bytes.size()) != id.total_bytes) {
    return reject(error, name + ": the chunks hold " + std::to_string(file.bytes.size()) + " bytes, not " +
                             std::to_string(id.total_bytes));
  }
  const std::uint32_t crc = crc32_of(file.bytes.data(), file.bytes.size());
  if (crc != static_cast<std::uint32_t>(id.file_crc32)) {
    return reject(error, name + ": file_crc32 " + std::to_string(static_cast<std::uint32_t>(id.file_crc32)) +
                             " does not match the file (" + std::to_string(crc) + ")");
  }
  completed_.push_back(id);
  if (completed_.size() > kRememberedComplete) completed_.pop_front();
  ready_.push_back(std::move(file));
  return Added::completed;
}

std::vector<MeshReassembler::Missing> MeshReassembler::missing(std::size_t max_runs) const {
  std::vector<Missing> runs;
  for (const Partial& mesh : partial_) {
    const std::int32_t count = mesh.identity.count;
    for (std::int32_t i = 0; i < count && runs.size() < max_runs; ++i) {
      if (mesh.received[static_cast<std::size_t>(i)]) continue;
      std::int32_t last = i;
      while (last + 1 < count && !mesh.received[static_cast<std::size_t>(last + 1)]) ++last;
      runs.push_back({mesh.identity.mesh_id, i, last});
      i = last;
    }
  }
  return runs;
}

bool MeshReassembler::take(File& out) {
  if (ready_.empty()) return false;
  out = std::move(ready_.front());
  ready_.pop_front();
  return true;
}

std::size_t MeshReassembler::incomplete() const { return partial_.size(); }

}  // namespace sf::bus
