#pragma once
// raycast_q15's depth bound per tile of pixels, from the bricks that can hold a hit (private to
// the kernel; see raycast_q15.hpp). A hit, and the positive sample paired with it, lie in cells
// whose lowest corner is in a brick that BrickGrid does not mark skippable; such a cell's
// sample points fill the brick's box shifted by half a voxel (grid units b0 .. b0 + 8). Each
// such box is projected into the image: the tiles under it take its camera-depth range. A ray
// then marches only the depths its tile holds, and a ray whose tile holds none misses at once.
// Fixed capacity (no allocation): tiles grow (8, 16, ... px) until the image fits.
// TileHintRanges: likewise per tile, the range of the depth hint's non-zero values, the window
// of a pixel without depth of its own.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "pipeline/fixed/brick_grid.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe::raycast_q15_detail {

// Tiles of 2^shift pixels across `pixels`.
inline int tiles_for(int pixels, int shift) { return (pixels + (1 << shift) - 1) >> shift; }

class TileDepthRanges {
 public:
  static constexpr int kMaxTiles = 2048;

  // R, origin: camera-to-volume rotation and the camera's position in the volume frame.
  void build(const TsdfVolume& volume, const BrickGrid& bricks, const Intrinsics& K, const Eigen::Matrix3f& R,
             const Eigen::Vector3f& origin, float near_m, float far_m) {
    shift_ = 3;
    while (tiles_for(K.width, shift_) * tiles_for(K.height, shift_) > kMaxTiles) ++shift_;
    tw_ = tiles_for(K.width, shift_);
    th_ = tiles_for(K.height, shift_);
    std::fill(lo_.begin(), lo_.begin() + tw_ * th_, kEmptyLo);
    std::fill(hi_.begin(), hi_.begin() + tw_ * th_, kEmptyHi);
    const Eigen::Matrix3f Rt = R.transpose();  // volume to camera
    const Eigen::Vector3f& h = volume.voxel_size();
    constexpr int kB = BrickGrid::kSize;
    const Eigen::Vector3f edge[3] = {Rt.col(0) * (h.x() * kB), Rt.col(1) * (h.y() * kB), Rt.col(2) * (h.z() * kB)};
    const Eigen::Vector3i& dims = bricks.dims();
    const Eigen::Vector3i& sdims = bricks.super_dims();
    const std::uint8_t* super_skip = bricks.super_skip_data();
    constexpr int kS = 1 << BrickGrid::kSuperShift;
    for (int sz = 0; sz < sdims.z(); ++sz)
      for (int sy = 0; sy < sdims.y(); ++sy)
        for (int sx = 0; sx < sdims.x(); ++sx) {
          if (super_skip[(static_cast<std::size_t>(sz) * static_cast<std::size_t>(sdims.y()) +
                          static_cast<std::size_t>(sy)) *
                             static_cast<std::size_t>(sdims.x()) +
                         static_cast<std::size_t>(sx)] != 0)
            continue;
          for (int bz = sz * kS; bz < std::min((sz + 1) * kS, dims.z()); ++bz)
            for (int by = sy * kS; by < std::min((sy + 1) * kS, dims.y()); ++by)
              for (int bx = sx * kS; bx < std::min((sx + 1) * kS, dims.x()); ++bx) {
                if (bricks.skippable(bricks.index(bx, by, bz))) continue;
                // The box of sample points whose cell is based in this brick, in metres.
                const Eigen::Vector3f low = (Eigen::Vector3f(static_cast<float>(bx * kB), static_cast<float>(by * kB),
                                                             static_cast<float>(bz * kB)) +
                                             Eigen::Vector3f::Constant(0.5f))
                                                .cwiseProduct(h);
                add_box(Rt * (low - origin), edge, K, near_m, far_m);
              }
        }
  }

  // Camera depths [lo, hi] where pixel (u, v)'s ray can hit; false when it cannot hit at all.
  bool range(int u, int v, float& lo, float& hi) const {
    const std::size_t i = static_cast<std::size_t>((v >> shift_) * tw_ + (u >> shift_));
    lo = lo_[i];
    hi = hi_[i];
    return lo <= hi;
  }

 private:
  static constexpr float kEmptyLo = 1e30f, kEmptyHi = -1e30f;

  // A box with corner c and edges e[0..2] (camera frame): its depth range on the tiles it covers.
  void add_box(const Eigen::Vector3f& c, const Eigen::Vector3f e[3], const Intrinsics& K, float near_m, float far_m) {
    float z_min = 1e30f, z_max = -1e30f, u_min = 1e30f, u_max = -1e30f, v_min = 1e30f, v_max = -1e30f;
    bool behind = false;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f p = c + ((k & 1) ? e[0] : Eigen::Vector3f::Zero()) +
                                ((k & 2) ? e[1] : Eigen::Vector3f::Zero()) + ((k & 4) ? e[2] : Eigen::Vector3f::Zero());
      z_min = std::min(z_min, p.z());
      z_max = std::max(z_max, p.z());
      if (!(p.z() > 1e-3f)) {
        behind = true;
        continue;
      }
      const float u = p.x() * K.fx / p.z() + K.cx, v = p.y() * K.fy / p.z() + K.cy;
      u_min = std::min(u_min, u);
      u_max = std::max(u_max, u);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
    if (z_max < near_m || z_min > far_m) return;  // outside every ray's interval
    int tu0 = 0, tu1 = tw_ - 1, tv0 = 0, tv1 = th_ - 1;
    if (!behind) {  // a box reaching behind the camera can be seen anywhere in the image
      // A pixel's ray passes the pixel's centre: one pixel of margin covers rounding.
      const float limit = 1e6f;
      if (u_max < -1.0f || v_max < -1.0f || u_min > static_cast<float>(K.width) || v_min > static_cast<float>(K.height))
        return;
      tu0 = std::max(0, static_cast<int>(std::floor(std::max(u_min, -limit))) - 1) >> shift_;
      tv0 = std::max(0, static_cast<int>(std::floor(std::max(v_min, -limit))) - 1) >> shift_;
      tu1 = std::min(tw_ - 1, (static_cast<int>(std::ceil(std::min(u_max, limit))) + 1) >> shift_);
      tv1 = std::min(th_ - 1, (static_cast<int>(std::ceil(std::min(v_max, limit))) + 1) >> shift_);
    }
    for (int tv = tv0; tv <= tv1; ++tv)
      for (int tu = tu0; tu <= tu1; ++tu) {
        const std::size_t i = static_cast<std::size_t>(tv * tw_ + tu);
        lo_[i] = std::min(lo_[i], z_min);
        hi_[i] = std::max(hi_[i], z_max);
      }
  }

  std::array<float, kMaxTiles> lo_{}, hi_{};
  int shift_ = 3, tw_ = 0, th_ = 0;
};

class TileHintRanges {
 public:
  static constexpr int kMaxTiles = TileDepthRanges::kMaxTiles;

  void build(const std::uint16_t* depth, std::size_t stride, int width, int height) {
    shift_ = 3;
    while (tiles_for(width, shift_) * tiles_for(height, shift_) > kMaxTiles) ++shift_;
    tw_ = tiles_for(width, shift_);
    // Unsigned wrap-around: d - 1 takes 0 (no depth) to the largest value, so one min skips it.
    std::fill(lo_minus_one_.begin(), lo_minus_one_.begin() + tw_ * tiles_for(height, shift_), std::uint16_t{0xffff});
    std::fill(hi_.begin(), hi_.begin() + tw_ * tiles_for(height, shift_), std::uint16_t{0});
    const int tile = 1 << shift_;
    for (int v = 0; v < height; ++v) {
      const std::uint16_t* row = depth + static_cast<std::size_t>(v) * stride;
      const std::size_t first = static_cast<std::size_t>((v >> shift_) * tw_);
      for (int u0 = 0, t = 0; u0 < width; u0 += tile, ++t) {
        std::uint16_t lo = lo_minus_one_[first + t], hi = hi_[first + t];
        for (int u = u0; u < std::min(u0 + tile, width); ++u) {
          lo = std::min(lo, static_cast<std::uint16_t>(row[u] - 1u));
          hi = std::max(hi, row[u]);
        }
        lo_minus_one_[first + t] = lo;
        hi_[first + t] = hi;
      }
    }
  }

  // The smallest and largest non-zero depth in pixel (u, v)'s tile; false when it has none.
  bool range(int u, int v, std::uint16_t& lo, std::uint16_t& hi) const {
    const std::size_t i = static_cast<std::size_t>((v >> shift_) * tw_ + (u >> shift_));
    hi = hi_[i];
    lo = static_cast<std::uint16_t>(lo_minus_one_[i] + 1u);
    return hi != 0;
  }

 private:
  std::array<std::uint16_t, kMaxTiles> lo_minus_one_{}, hi_{};
  int shift_ = 3, tw_ = 0;
};

}  // namespace sf::pipe::raycast_q15_detail
