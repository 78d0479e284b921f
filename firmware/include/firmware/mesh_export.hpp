#pragma once
// Mesh export on STOP: binary PLY, binary STL or OBJ, picked by the file's extension.
//
// Formats (all little-endian where binary):
// - .ply  binary_little_endian 1.0; vertex: float x y z nx ny nz; face: list uchar uint.
// - .stl  80-byte header, uint32 facet count, per facet: float normal (from the triangle's
//         winding), 3 float vertices, uint16 attribute 0. 84 + 50 bytes a facet.
// - .obj  "v x y z", "vn nx ny nz", "f a//a b//b c//c" (1-based), shortest round-trip decimals.
// Runs on the I/O thread: it allocates and blocks.
#include <cstdio>
#include <string>

#include "base/status.hpp"
#include "pipeline/mesh.hpp"

namespace sf::fw {

enum class MeshFormat { ply, stl, obj };

// The format named by the path's extension, case-insensitive (.ply, .stl, .obj). An unknown or
// missing extension is invalid_argument, naming the path and the extension.
Status mesh_format_for_path(const std::string& path, MeshFormat& format_out);

// Checks that the mesh can be written: one normal per vertex, indices in range, finite values,
// counts that fit the formats' 32-bit fields. name is used in the message only.
Status check_mesh(const pipe::Mesh& mesh, const std::string& name);

// Writes the mesh to path atomically: a temporary file beside it is written, flushed, synced
// and renamed over path. On any failure path is untouched (an earlier file survives) and the
// temporary is removed. Errors are one line naming path and the cause, e.g.
// "cannot write mesh out/m.ply: No space left on device".
Status write_mesh(const pipe::Mesh& mesh, const std::string& path);

// Lower level: writes the mesh to an open stream and flushes it (no sync, no close).
// name stands for the stream in messages.
Status write_mesh(const pipe::Mesh& mesh, MeshFormat format, std::FILE* file, const std::string& name);

}  // namespace sf::fw
