#pragma once
// Marching cubes over the TSDF: the mesh that is written on STOP.
#include "pipeline/mesh.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

// Extracts the zero level set of the TSDF into `out`, which is cleared first.
// - Cubes join 8 neighbouring voxel centres; any cube with an unobserved corner (weight 0) is
//   skipped, so the mesh has an open border where observation stops.
// - Vertices are in the volume frame, in metres, interpolated linearly along cube edges. Each
//   edge yields one vertex shared by every cube around it, so where the surface is closed the
//   mesh is a closed, consistently oriented manifold.
// - Triangles are counter-clockwise seen from outside (positive TSDF). Normals are the TSDF
//   gradient (central differences at the edge ends, interpolated), unit length, pointing out.
// Allocates as the mesh grows: run it on STOP, never per frame. Besides the mesh it keeps
// five slices of edge indices (20 bytes a voxel of one z slice), never a whole-volume map.
void extract_mesh(const TsdfVolume& volume, Mesh& out);

}  // namespace sf::pipe
