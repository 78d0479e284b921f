#include "pipeline/marching_cubes.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "marching_cubes_tables.hpp"

namespace sf::pipe {
namespace {

// Corner offsets (x, y, z) and edge ends, in the tables' numbering.
constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                               {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
constexpr int kEdgeEnds[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                  {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

// The tables are data typed in by hand: check them against the geometry at compile time.
constexpr bool edge_table_matches_corners() {
  for (int c = 0; c < 256; ++c)
    for (int e = 0; e < 12; ++e) {
      const bool crosses = ((c >> kEdgeEnds[e][0]) & 1) != ((c >> kEdgeEnds[e][1]) & 1);
      if (crosses != (((mc::kEdgeTable[c] >> e) & 1) != 0)) return false;
    }
  return true;
}
constexpr bool triangle_table_uses_crossing_edges() {
  for (int c = 0; c < 256; ++c) {
    int used = 0;
    int n = 0;
    while (n < 16 && mc::kTriangleTable[c][n] >= 0) {
      if (mc::kTriangleTable[c][n] >= 12) return false;
      used |= 1 << mc::kTriangleTable[c][n];
      ++n;
    }
    if (n % 3 != 0 || n == 16 || used != mc::kEdgeTable[c]) return false;
  }
  return true;
}
static_assert(edge_table_matches_corners(), "kEdgeTable disagrees with the cube's corners");
static_assert(triangle_table_uses_crossing_edges(),
              "kTriangleTable must use exactly the crossing edges, in whole triangles");

constexpr std::uint32_t kNoVertex = 0xffffffffu;

// Where each edge's vertex index is kept: which slice array, at which (dx, dy) from the cube,
// and the edge's canonical form (lower-end corner and axis), so that every cube sharing the
// edge computes the same vertex.
enum SliceArray { kXLow, kYLow, kXHigh, kYHigh, kZMid, kSliceArrays };
struct EdgeSlot {
  SliceArray array;
  int dx, dy, dz;  // lower end of the edge, from the cube's corner 0
  int axis;        // 0 x, 1 y, 2 z
};
constexpr EdgeSlot kEdgeSlot[12] = {
    {kXLow, 0, 0, 0, 0},  {kYLow, 1, 0, 0, 1},  {kXLow, 0, 1, 0, 0},  {kYLow, 0, 0, 0, 1},
    {kXHigh, 0, 0, 1, 0}, {kYHigh, 1, 0, 1, 1}, {kXHigh, 0, 1, 1, 0}, {kYHigh, 0, 0, 1, 1},
    {kZMid, 0, 0, 0, 2},  {kZMid, 1, 0, 0, 2},  {kZMid, 1, 1, 0, 2},  {kZMid, 0, 1, 0, 2}};

constexpr bool edge_slots_match_edges() {
  for (int e = 0; e < 12; ++e) {
    const int* a = kCorner[kEdgeEnds[e][0]];
    const int* b = kCorner[kEdgeEnds[e][1]];
    const int* lo = (a[0] + a[1] + a[2] < b[0] + b[1] + b[2]) ? a : b;
    const EdgeSlot& s = kEdgeSlot[e];
    if (lo[0] != s.dx || lo[1] != s.dy || lo[2] != s.dz) return false;
    for (int k = 0; k < 3; ++k)
      if ((a[k] != b[k]) != (k == s.axis)) return false;
  }
  return true;
}
static_assert(edge_slots_match_edges(), "kEdgeSlot disagrees with kEdgeEnds");

class Extractor {
 public:
  Extractor(const TsdfVolume& volume, Mesh& out)
      : volume_(volume),
        out_(out),
        nx_(volume.resolution().x()),
        ny_(volume.resolution().y()),
        nz_(volume.resolution().z()),
        stride_y_(static_cast<std::size_t>(nx_)),
        stride_z_(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_)),
        sdf_(volume.sdf_data()),
        weight_(volume.weight_data()),
        voxel_size_(volume.voxel_size()) {}

  void run() {
    out_.clear();
    if (nx_ < 2 || ny_ < 2 || nz_ < 2) return;
    for (auto& slice : slices_) slice.assign(stride_z_, kNoVertex);
    const std::array<std::size_t, 8> corner_offset = {
        0, 1, 1 + stride_y_, stride_y_, stride_z_, stride_z_ + 1, stride_z_ + 1 + stride_y_,
        stride_z_ + stride_y_};
    for (int z = 0; z + 1 < nz_; ++z) {
      if (z > 0) {
        // The old upper slice is the new lower one; its vertices are reused.
        std::swap(slices_[kXLow], slices_[kXHigh]);
        std::swap(slices_[kYLow], slices_[kYHigh]);
        std::fill(slices_[kXHigh].begin(), slices_[kXHigh].end(), kNoVertex);
        std::fill(slices_[kYHigh].begin(), slices_[kYHigh].end(), kNoVertex);
        std::fill(slices_[kZMid].begin(), slices_[kZMid].end(), kNoVertex);
      }
      for (int y = 0; y + 1 < ny_; ++y) {
        const std::size_t row = volume_.index(0, y, z);
        for (int x = 0; x + 1 < nx_; ++x) {
          const std::size_t base = row + static_cast<std::size_t>(x);
          // Sign first: most cubes are all outside or all inside and need no weight look-up.
          unsigned cube = 0;
          for (unsigned c = 0; c < 8; ++c)
            cube |= static_cast<unsigned>(sdf_[base + corner_offset[c]] < 0) << c;
          if (cube == 0 || cube == 255) continue;
          bool observed = true;
          for (unsigned c = 0; c < 8; ++c) observed = observed && weight_[base + corner_offset[c]] != 0;
          if (!observed) continue;
          emit_cube(x, y, z, cube);
        }
      }
    }
  }

 private:
  void emit_cube(int x, int y, int z, unsigned cube) {
    const std::int8_t* row = mc::kTriangleTable[cube];
    for (int n = 0; row[n] >= 0; n += 3) {
      out_.triangles.push_back({edge_vertex(x, y, z, row[n]), edge_vertex(x, y, z, row[n + 1]),
                                edge_vertex(x, y, z, row[n + 2])});
    }
  }

  std::uint32_t edge_vertex(int x, int y, int z, int edge) {
    const EdgeSlot& s = kEdgeSlot[edge];
    std::uint32_t& slot =
        slices_[s.array][static_cast<std::size_t>(y + s.dy) * stride_y_ + static_cast<std::size_t>(x + s.dx)];
    if (slot == kNoVertex) slot = make_vertex(x + s.dx, y + s.dy, z + s.dz, s.axis);
    return slot;
  }

  // The vertex on the edge from voxel a to a + axis, where the TSDF changes sign.
  std::uint32_t make_vertex(int ax, int ay, int az, int axis) {
    const int bx = ax + (axis == 0 ? 1 : 0);
    const int by = ay + (axis == 1 ? 1 : 0);
    const int bz = az + (axis == 2 ? 1 : 0);
    const float fa = volume_.tsdf(ax, ay, az);
    const float fb = volume_.tsdf(bx, by, bz);
    // The signs differ, so fa != fb; t is in [0, 1].
    const float t = fa / (fa - fb);
    Eigen::Vector3f p(static_cast<float>(ax) + 0.5f, static_cast<float>(ay) + 0.5f,
                      static_cast<float>(az) + 0.5f);
    p[axis] += t;
    const Eigen::Vector3f ga = gradient(ax, ay, az);
    const Eigen::Vector3f gb = gradient(bx, by, bz);
    Eigen::Vector3f n = ga + t * (gb - ga);
    const float norm = n.norm();
    if (norm > 1e-12f) {
      n /= norm;
    } else {
      // Flat TSDF around the edge (saturated or noisy): the edge itself points outward.
      n = Eigen::Vector3f::Zero();
      n[axis] = fb > fa ? 1.0f : -1.0f;
    }
    out_.vertices.push_back(p.cwiseProduct(voxel_size_));
    out_.normals.push_back(n);
    return static_cast<std::uint32_t>(out_.vertices.size() - 1);
  }

  bool observed(int x, int y, int z) const {
    return volume_.contains(x, y, z) && weight_[volume_.index(x, y, z)] != 0;
  }

  // Central differences, one-sided next to the border or an unobserved voxel, whose default
  // TSDF of +1 would bend the normal. In TSDF units per metre; only the direction matters.
  Eigen::Vector3f gradient(int x, int y, int z) const {
    Eigen::Vector3f g;
    const float here = volume_.tsdf(x, y, z);
    for (int axis = 0; axis < 3; ++axis) {
      const int dx = axis == 0 ? 1 : 0;
      const int dy = axis == 1 ? 1 : 0;
      const int dz = axis == 2 ? 1 : 0;
      const bool has_next = observed(x + dx, y + dy, z + dz);
      const bool has_prev = observed(x - dx, y - dy, z - dz);
      const float next = has_next ? volume_.tsdf(x + dx, y + dy, z + dz) : here;
      const float prev = has_prev ? volume_.tsdf(x - dx, y - dy, z - dz) : here;
      const int span = (has_next ? 1 : 0) + (has_prev ? 1 : 0);
      g[axis] = span == 0 ? 0.0f : (next - prev) / (static_cast<float>(span) * voxel_size_[axis]);
    }
    return g;
  }

  const TsdfVolume& volume_;
  Mesh& out_;
  const int nx_, ny_, nz_;
  const std::size_t stride_y_, stride_z_;
  const std::int16_t* sdf_;
  const std::uint8_t* weight_;
  const Eigen::Vector3f voxel_size_;
  // Vertex index per edge, by the edge's lower-end voxel (x, y) in the slice.
  std::array<std::vector<std::uint32_t>, kSliceArrays> slices_;
};

}  // namespace

void extract_mesh(const TsdfVolume& volume, Mesh& out) { Extractor(volume, out).run(); }

}  // namespace sf::pipe
