#pragma once
// The LCM channels of ARCHITECTURE.md, in one place.
namespace sf::bus {

inline constexpr const char* kStatusChannel = "SCANFORGE_STATUS";    // scanforge::status_t
inline constexpr const char* kPreviewChannel = "SCANFORGE_PREVIEW";  // scanforge::preview_t
inline constexpr const char* kMeshChannel = "SCANFORGE_MESH";        // scanforge::mesh_chunk_t
inline constexpr const char* kCommandChannel = "SCANFORGE_COMMAND";  // scanforge::command_t

}  // namespace sf::bus
