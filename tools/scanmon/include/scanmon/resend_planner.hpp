#pragma once
// When to ask for missing mesh chunks again. A mesh's gaps are asked for as soon as a later
// chunk shows them; the chunks after the last one seen only once the mesh has been quiet for
// idle_us or another mesh has started (the sender has moved on). A mesh asked for and still
// incomplete is asked again after a back-off that doubles up to max_backoff_us, and starts
// over whenever a new chunk of it arrives.
#include <cstdint>
#include <map>
#include <vector>

#include "bus/mesh_chunks.hpp"

namespace sf::scanmon {

struct ResendTiming {
  std::int64_t idle_us = 300'000;
  std::int64_t first_backoff_us = 300'000;
  std::int64_t max_backoff_us = 2'000'000;
};

class ResendPlanner {
 public:
  explicit ResendPlanner(ResendTiming timing = {}) : timing_(timing) {}

  // Every chunk that was stored (new_chunk), at now_us.
  void chunk_stored(std::int64_t mesh_id, std::int32_t index, std::int64_t now_us);
  // The mesh is complete (or given up): forget it.
  void forget(std::int64_t mesh_id);
  // Follows the reassembler's eviction of incomplete meshes: forgets those that have waited
  // longest for a chunk until at most `meshes` are left.
  void keep_at_most(std::size_t meshes);

  // missing: MeshReassembler::missing(). Returns the runs to ask for now, and starts their
  // back-off.
  std::vector<bus::MeshReassembler::Missing> due(const std::vector<bus::MeshReassembler::Missing>& missing,
                                                 std::int64_t now_us);

 private:
  struct Progress {
    std::int32_t highest_index = -1;
    std::int64_t last_chunk_us = 0;
    std::int64_t next_request_us = 0;  // 0: may ask at once
    int requests = 0;                  // since the last new chunk
    bool superseded = false;           // a chunk of another mesh came after this mesh's last
  };
  ResendTiming timing_;
  std::map<std::int64_t, Progress> meshes_;
};

}  // namespace sf::scanmon
