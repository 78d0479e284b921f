#include "scanmon/resend_planner.hpp"

#include <algorithm>

namespace sf::scanmon {

using Missing = bus::MeshReassembler::Missing;

void ResendPlanner::chunk_stored(std::int64_t mesh_id, std::int32_t index, std::int64_t now_us) {
  for (auto& [id, other] : meshes_)
    if (id != mesh_id) other.superseded = true;
  Progress& p = meshes_[mesh_id];
  p.highest_index = std::max(p.highest_index, index);
  p.last_chunk_us = now_us;
  p.requests = 0;
}

void ResendPlanner::forget(std::int64_t mesh_id) { meshes_.erase(mesh_id); }

void ResendPlanner::keep_at_most(std::size_t meshes) {
  while (meshes_.size() > meshes) {
    auto longest_waiting = std::min_element(meshes_.begin(), meshes_.end(), [](const auto& a, const auto& b) {
      return a.second.last_chunk_us < b.second.last_chunk_us;
    });
    meshes_.erase(longest_waiting);
  }
}

std::vector<Missing> ResendPlanner::due(const std::vector<Missing>& missing, std::int64_t now_us) {
  std::vector<Missing> out;
  for (auto& [id, p] : meshes_) {
    if (p.next_request_us != 0 && now_us < p.next_request_us) continue;
    const bool ask_all = p.superseded || now_us - p.last_chunk_us >= timing_.idle_us;
    const std::size_t before = out.size();
    for (const Missing& run : missing)
      if (run.mesh_id == id && (ask_all || run.last_chunk < p.highest_index)) out.push_back(run);
    if (out.size() == before) continue;
    const int doublings = std::min(p.requests, 16);
    p.next_request_us = now_us + std::min(timing_.first_backoff_us << doublings, timing_.max_backoff_us);
    ++p.requests;
  }
  return out;
}

}  // namespace sf::scanmon
