#pragma once
// extract_mesh_q15: marching cubes straight on the int16 SDF.
//
// @brief extract_mesh's contract (marching_cubes.hpp), from the same traversal (one template for
//        both, src/marching_cubes_extractor.hpp): the same triangles (indices and winding), and
//        vertices within float rounding of the reference's, in the volume frame (metres).
// @param volume  int16 SDF in units of truncation / 32767 (Voxel), uint8 weights.
// @param out     cleared, then the mesh.
//
// What it adds: a first pass computes, per 8^3 brick, the smallest and largest observed SDF;
// cubes whose lowest corner lies in a brick whose neighbourhood (the brick and its +1 neighbours)
// has no observed voxel < 0 or none >= 0 cannot have a crossing with all corners observed, and
// are skipped a brick-row segment at a time. Edge-index slices are cleared only when used.
// Vertices: t = a / (a - b) on the raw values; normals from raw central differences (one-sided
// next to the border or an unobserved voxel), normalised, as the reference.
//
// Scaling and overflow: raw values are int16; differences (|a - b| <= 65534) and sums of two
// differences are formed in int and converted to float, so nothing can overflow or saturate.
// Vertex indices are uint32, like the reference's.
//
// Paths: scalar only. It runs once, on STOP, and after the brick skip its time is in the cubes that
// emit triangles (table walks and vertex pushes), which do not vectorise; all paths share it.
// Allocates (the mesh, five slices of edge indices, 4 bytes a brick): never call it per frame.
#include "pipeline/mesh.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

void extract_mesh_q15(const TsdfVolume& volume, Mesh& out);

}  // namespace sf::pipe
