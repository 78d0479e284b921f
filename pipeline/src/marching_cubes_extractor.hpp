#pragma once
// The one marching-cubes traversal behind extract_mesh (float TSDF samples) and
// extract_mesh_q15 (raw int16 samples, with the brick skip): same cubes, tables, order and
// vertex sharing, so the two differ only in how a sample is read and rounded.
// Internal to pipeline/src. Allocates: runs once, on STOP.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "marching_cubes_tables.hpp"
#include "pipeline/mesh.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe::mc {

// Corner offsets (x, y, z) and edge ends, in the tables' numbering.
constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
constexpr int kEdgeEnds[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                  {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};

// The tables are data typed in by hand: check them against the geometry at compile time.
constexpr bool edge_table_matches_corners() {
  for (int c = 0; c < 256; ++c)
    for (int e = 0; e < 12; ++e) {
      const bool crosses = ((c >> kEdgeEnds[e][0]) & 1) != ((c >> kEdgeEnds[e][1]) & 1);
      if (crosses != (((kEdgeTable[c] >> e) & 1) != 0)) return false;
    }
  return true;
}
constexpr bool triangle_table_uses_crossing_edges() {
  for (int c = 0; c < 256; ++c) {
    int used = 0;
    int n = 0;
    while (n < 16 && kTriangleTable[c][n] >= 0) {
      if (kTriangleTable[c][n] >= 12) return false;
      used |= 1 << kTriangleTable[c][n];
      ++n;
    }
    if (n % 3 != 0 || n == 16 || used != kEdgeTable[c]) return false;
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
constexpr EdgeSlot kEdgeSlot[12] = {{kXLow, 0, 0, 0, 0},  {kYLow, 1, 0, 0, 1},  {kXLow, 0, 1, 0, 0},
                                    {kYLow, 0, 0, 0, 1},  {kXHigh, 0, 0, 1, 0}, {kYHigh, 1, 0, 1, 1},
                                    {kXHigh, 0, 1, 1, 0}, {kYHigh, 0, 0, 1, 1}, {kZMid, 0, 0, 0, 2},
                                    {kZMid, 1, 0, 0, 2},  {kZMid, 1, 1, 0, 2},  {kZMid, 0, 1, 0, 2}};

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

// Samples in TSDF units (the reference).
struct TsdfSamples {
  using Value = float;
  static Value at(const TsdfVolume& volume, int x, int y, int z) { return volume.tsdf(x, y, z); }
  static float difference(Value a, Value b) { return a - b; }
  // a / (a - b): where the edge a..b crosses zero. The signs differ, so a != b.
  static float crossing(Value a, Value b) { return a / (a - b); }
};

// Raw int16 samples: differences (|a - b| <= 65534) are formed in int, so nothing overflows.
struct RawSamples {
  using Value = int;
  static Value at(const TsdfVolume& volume, int x, int y, int z) { return volume.sdf_data()[volume.index(x, y, z)]; }
  static float difference(Value a, Value b) { return static_cast<float>(a - b); }
  static float crossing(Value a, Value b) { return static_cast<float>(a) / static_cast<float>(a - b); }
};

enum class BrickSkip { off, on };

template <class Samples, BrickSkip kSkip>
class Extractor {
  using Value = typename Samples::Value;
  // The brick skip's own 8^3 bricks (the size of BrickGrid's, not tied to it).
  static constexpr int kBrickShift = 3;
  static constexpr int kBrickSize = 1 << kBrickShift;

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
    if constexpr (kSkip == BrickSkip::on) mark_bricks();
    for (auto& slice : slices_) slice.assign(stride_z_, kNoVertex);
    dirty_.fill(false);
    const std::array<std::size_t, 8> corner_offset = {
        0, 1, 1 + stride_y_, stride_y_, stride_z_, stride_z_ + 1, stride_z_ + 1 + stride_y_, stride_z_ + stride_y_};
    constexpr int kB = kBrickSize;
    for (int z = 0; z + 1 < nz_; ++z) {
      if (z > 0) {
        std::swap(slices_[kXLow], slices_[kXHigh]);
        std::swap(slices_[kYLow], slices_[kYHigh]);
        std::swap(dirty_[kXLow], dirty_[kXHigh]);
        std::swap(dirty_[kYLow], dirty_[kYHigh]);
        for (SliceArray a : {kXHigh, kYHigh, kZMid})
          if (dirty_[a]) {
            std::fill(slices_[a].begin(), slices_[a].end(), kNoVertex);
            dirty_[a] = false;
          }
      }
      const int bz = z >> kBrickShift;
      for (int y = 0; y + 1 < ny_; ++y) {
        const int by = y >> kBrickShift;
        const std::size_t row = volume_.index(0, y, z);
        for (int x = 0; x + 1 < nx_;) {
          if (kSkip == BrickSkip::on && !live_[brick_index(x >> kBrickShift, by, bz)]) {
            x = (x / kB + 1) * kB;  // the rest of this brick's row segment
            continue;
          }
          const std::size_t base = row + static_cast<std::size_t>(x);
          unsigned cube = 0;
          for (unsigned c = 0; c < 8; ++c) cube |= static_cast<unsigned>(sdf_[base + corner_offset[c]] < 0) << c;
          if (cube != 0 && cube != 255) {
            bool observed = true;
            for (unsigned c = 0; c < 8; ++c) observed = observed && weight_[base + corner_offset[c]] != 0;
            if (observed) emit_cube(x, y, z, cube);
          }
          ++x;
        }
      }
    }
  }

 private:
  std::size_t brick_index(int bx, int by, int bz) const {
    return (static_cast<std::size_t>(bz) * static_cast<std::size_t>(bdims_.y()) + static_cast<std::size_t>(by)) *
               static_cast<std::size_t>(bdims_.x()) +
           static_cast<std::size_t>(bx);
  }

  // live_[b]: some cube based in brick b may emit triangles.
  void mark_bricks() {
    constexpr int kB = kBrickSize;
    bdims_ = (volume_.resolution().array() + (kB - 1)) / kB;
    const std::size_t count = static_cast<std::size_t>(bdims_.prod());
    std::vector<std::uint8_t> has_inside(count, 0), has_outside(count, 0);
    for (int z = 0; z < nz_; ++z)
      for (int y = 0; y < ny_; ++y) {
        const std::size_t row = volume_.index(0, y, z);
        for (int bx = 0; bx < bdims_.x(); ++bx) {
          const int x1 = std::min(nx_, (bx + 1) * kB);
          int inside = 0, outside = 0;
          for (int x = bx * kB; x < x1; ++x) {
            const std::size_t i = row + static_cast<std::size_t>(x);
            const int seen = weight_[i] != 0 ? 1 : 0;
            inside |= seen & (sdf_[i] < 0 ? 1 : 0);
            outside |= seen & (sdf_[i] >= 0 ? 1 : 0);
          }
          const std::size_t b = brick_index(bx, y / kB, z / kB);
          has_inside[b] |= static_cast<std::uint8_t>(inside);
          has_outside[b] |= static_cast<std::uint8_t>(outside);
        }
      }
    live_.assign(count, 0);
    for (int bz = 0; bz < bdims_.z(); ++bz)
      for (int by = 0; by < bdims_.y(); ++by)
        for (int bx = 0; bx < bdims_.x(); ++bx) {
          int inside = 0, outside = 0;
          for (int dz = 0; dz < 2; ++dz)
            for (int dy = 0; dy < 2; ++dy)
              for (int dx = 0; dx < 2; ++dx) {
                if (bx + dx >= bdims_.x() || by + dy >= bdims_.y() || bz + dz >= bdims_.z()) continue;
                const std::size_t j = brick_index(bx + dx, by + dy, bz + dz);
                inside |= has_inside[j];
                outside |= has_outside[j];
              }
          live_[brick_index(bx, by, bz)] = static_cast<std::uint8_t>(inside & outside);
        }
  }

  void emit_cube(int x, int y, int z, unsigned cube) {
    const std::int8_t* row = mc::kTriangleTable[cube];
    for (int n = 0; row[n] >= 0; n += 3)
      out_.triangles.push_back(
          {edge_vertex(x, y, z, row[n]), edge_vertex(x, y, z, row[n + 1]), edge_vertex(x, y, z, row[n + 2])});
  }

  std::uint32_t edge_vertex(int x, int y, int z, int edge) {
    const EdgeSlot& s = kEdgeSlot[edge];
    dirty_[s.array] = true;
    std::uint32_t& slot =
        slices_[s.array][static_cast<std::size_t>(y + s.dy) * stride_y_ + static_cast<std::size_t>(x + s.dx)];
    if (slot == kNoVertex) slot = make_vertex(x + s.dx, y + s.dy, z + s.dz, s.axis);
    return slot;
  }

  Value sample(int x, int y, int z) const { return Samples::at(volume_, x, y, z); }

  std::uint32_t make_vertex(int ax, int ay, int az, int axis) {
    const int bx = ax + (axis == 0 ? 1 : 0);
    const int by = ay + (axis == 1 ? 1 : 0);
    const int bz = az + (axis == 2 ? 1 : 0);
    const Value a = sample(ax, ay, az);
    const Value b = sample(bx, by, bz);
    const float t = Samples::crossing(a, b);
    Eigen::Vector3f p(static_cast<float>(ax) + 0.5f, static_cast<float>(ay) + 0.5f, static_cast<float>(az) + 0.5f);
    p[axis] += t;
    const Eigen::Vector3f ga = gradient(ax, ay, az);
    const Eigen::Vector3f gb = gradient(bx, by, bz);
    Eigen::Vector3f n = ga + t * (gb - ga);
    const float norm = n.norm();
    if (norm > 1e-12f) {
      n /= norm;
    } else {
      n = Eigen::Vector3f::Zero();
      n[axis] = b > a ? 1.0f : -1.0f;  // a flat TSDF around the edge: the edge points outward
    }
    out_.vertices.push_back(p.cwiseProduct(voxel_size_));
    out_.normals.push_back(n);
    return static_cast<std::uint32_t>(out_.vertices.size() - 1);
  }

  bool observed(int x, int y, int z) const { return volume_.contains(x, y, z) && weight_[volume_.index(x, y, z)] != 0; }

  // Central differences, one-sided next to the border or an unobserved voxel (whose default
  // TSDF of +1 would bend the normal). Sample units per metre; only the direction matters.
  Eigen::Vector3f gradient(int x, int y, int z) const {
    Eigen::Vector3f g;
    const Value here = sample(x, y, z);
    for (int axis = 0; axis < 3; ++axis) {
      const int dx = axis == 0 ? 1 : 0, dy = axis == 1 ? 1 : 0, dz = axis == 2 ? 1 : 0;
      const bool has_next = observed(x + dx, y + dy, z + dz);
      const bool has_prev = observed(x - dx, y - dy, z - dz);
      const Value next = has_next ? sample(x + dx, y + dy, z + dz) : here;
      const Value prev = has_prev ? sample(x - dx, y - dy, z - dz) : here;
      const int span = (has_next ? 1 : 0) + (has_prev ? 1 : 0);
      g[axis] = span == 0 ? 0.0f : Samples::difference(next, prev) / (static_cast<float>(span) * voxel_size_[axis]);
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
  Eigen::Vector3i bdims_ = Eigen::Vector3i::Zero();
  std::vector<std::uint8_t> live_;
  std::array<std::vector<std::uint32_t>, kSliceArrays> slices_;
  std::array<bool, kSliceArrays> dirty_{};
};

}  // namespace sf::pipe::mc
