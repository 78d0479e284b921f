#pragma once
// BrickGrid: a coarse grid over a TsdfVolume, one entry per 8x8x8 block of voxels ("brick"),
// that lets the fixed engine's raycast stride through space that cannot hold a surface.
//
// Per brick it keeps whether any voxel is observed (weight > 0), the smallest SDF among the
// observed ones (raw int16), and which parts of the brick hold an observed voxel with SDF <= 0:
// the whole brick, its low x / y / z faces, the three low edges and the low corner voxel.
// tsdf_integrate_q15 recomputes all of it, exactly, for every brick it visits (a visited brick's
// voxels are in cache), then refreshes the skip flags around them. A volume filled some other
// way (the float integrate, a test) calls rebuild().
//
// skippable(b): no cell whose lowest-corner voxel lies in brick b can hold a + to - zero crossing
// that the raycast would report. Such a cell's corners are b's voxels and the low faces, edges
// and corner of b's +x, +y, +z neighbours; a hit needs all eight observed and one <= 0, so b is
// skippable when none of those voxels is observed and <= 0. A second level, one entry per 4x4x4
// bricks (32^3 voxels, a "super-brick"), is skippable when all of its bricks are, so that the
// raycast crosses large empty regions in few steps.
//
// saturated_free(b): every voxel of brick b holds +1 (kMaxRaw) at the volume's max_weight. A
// further measurement that puts the whole brick a truncation or more in front of the surface
// leaves such a brick exactly as it is (tsdf_integrate_q15 then does not visit it).
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pipeline/volume.hpp"

namespace sf::pipe {

class BrickGrid {
 public:
  static constexpr int kShift = 3;
  static constexpr int kSize = 1 << kShift;  // voxels per brick edge
  static constexpr int kSuperShift = 2;      // bricks per super-brick edge: 1 << kSuperShift

  // Bits of negative(): which part of the brick holds an observed voxel with SDF <= 0.
  enum Part : std::uint8_t {
    kWhole = 1,
    kFaceX = 2,
    kFaceY = 4,
    kFaceZ = 8,
    kEdgeXY = 16,
    kEdgeXZ = 32,
    kEdgeYZ = 64,
    kCorner = 128
  };
  struct BrickState {
    bool observed = false;
    std::int16_t min_sdf_raw = Voxel::kMaxRaw;  // over observed voxels; kMaxRaw when none
    std::uint8_t negative = 0;                  // Part bits
    bool saturated_free = false;                // all voxels kMaxRaw at max_weight
  };

  // Allocates for the volume's resolution (bricks at the far border may be partial).
  void init(const TsdfVolume& volume);
  // Every brick unobserved (and so skippable), as after TsdfVolume::reset(). No allocation.
  void reset();
  // Recomputes every brick from the volume's voxels. No allocation.
  void rebuild(const TsdfVolume& volume);

  const Eigen::Vector3i& dims() const { return dims_; }
  const Eigen::Vector3i& super_dims() const { return super_dims_; }
  std::size_t brick_count() const { return min_sdf_.size(); }
  std::size_t memory_bytes() const { return min_sdf_.size() * (sizeof(std::int16_t) + 4) + super_skip_.size(); }
  bool contains(int bx, int by, int bz) const {
    return bx >= 0 && by >= 0 && bz >= 0 && bx < dims_.x() && by < dims_.y() && bz < dims_.z();
  }
  std::size_t index(int bx, int by, int bz) const {
    return (static_cast<std::size_t>(bz) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(by)) *
               static_cast<std::size_t>(dims_.x()) +
           static_cast<std::size_t>(bx);
  }

  bool observed(std::size_t brick) const { return observed_[brick] != 0; }
  std::int16_t min_sdf_raw(std::size_t brick) const { return min_sdf_[brick]; }
  std::uint8_t negative(std::size_t brick) const { return negative_[brick]; }
  bool saturated_free(std::size_t brick) const { return saturated_[brick] != 0; }
  bool skippable(std::size_t brick) const { return skip_[brick] != 0; }
  // Skip flags as one byte per brick (1 = skippable), indexed like index().
  const std::uint8_t* skip_data() const { return skip_.data(); }
  // Super-brick skip flags (1 = all of its bricks skippable), x fastest over super_dims().
  const std::uint8_t* super_skip_data() const { return super_skip_.data(); }

  // For tsdf_integrate_q15: stores brick (bx, by, bz)'s state, computed from its voxels by
  // scan_brick(). Call refresh_skip() over the touched region afterwards.
  void set_brick(int bx, int by, int bz, const BrickState& state) {
    const std::size_t i = index(bx, by, bz);
    observed_[i] = state.observed ? 1 : 0;
    min_sdf_[i] = state.min_sdf_raw;
    negative_[i] = state.negative;
    saturated_[i] = state.saturated_free ? 1 : 0;
  }
  // Recomputes the skip flags of bricks lo..hi (inclusive, clamped to the grid) and of the
  // super-bricks over them; a brick's flag depends on itself and its +1 neighbours, so pass lo one
  // below the lowest changed brick.
  void refresh_skip(Eigen::Vector3i lo, Eigen::Vector3i hi);

  // One brick's state, recomputed from the volume: a whole brick row (8 int16 SDF, 8 uint8
  // weights) a step with SSE2 on x86-64 or NEON on aarch64, rows cut by the volume's border (and
  // targets without either) by the scalar loop; the same state either way.
  static BrickState scan_brick(const TsdfVolume& volume, int bx, int by, int bz);

 private:
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  std::vector<std::int16_t> min_sdf_;
  std::vector<std::uint8_t> observed_;
  std::vector<std::uint8_t> negative_;
  std::vector<std::uint8_t> saturated_;
  std::vector<std::uint8_t> skip_;
  Eigen::Vector3i super_dims_ = Eigen::Vector3i::Zero();
  std::vector<std::uint8_t> super_skip_;
};

}  // namespace sf::pipe
