#pragma once
// tsdf_integrate_q15's depth bounds per tile of pixels (private to the kernel): which bricks a
// frame cannot change.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "pipeline/types/image.hpp"

namespace sf::pipe::fixed_detail {

// The farthest and the nearest valid depth (depth units) of each tile of pixels: a brick whose
// nearest corner is beyond the farthest depth under it plus the truncation, or that covers only
// tiles without depth, cannot change; nor can a saturated free brick whose farthest corner is a
// truncation in front of the nearest depth under it. Fixed capacity (no allocation): tiles grow
// (16, 32, ... px) until the image fits.
class DepthTiles {
 public:
  static constexpr int kMaxTiles = 4096;
  static constexpr std::uint16_t kNone = 0xFFFF;  // near_ of a tile without valid depth
  void build(ImageView<const std::uint16_t> depth_mm, int min_unit, int max_unit) {
    shift_ = 4;
    while (tiles_for(depth_mm.width, shift_) * tiles_for(depth_mm.height, shift_) > kMaxTiles) ++shift_;
    tw_ = tiles_for(depth_mm.width, shift_);
    th_ = tiles_for(depth_mm.height, shift_);
    std::fill(far_.begin(), far_.begin() + tw_ * th_, std::uint16_t{0});
    std::fill(near_.begin(), near_.begin() + tw_ * th_, kNone);
    if (max_unit < min_unit) return;  // no depth is valid
    // d - min_unit wraps past the span for d < min_unit, so one unsigned compare tests both
    // bounds (and min_unit >= 1 keeps out d = 0, no depth); the tile's loop is branch-free and the
    // compiler vectorises it.
    const auto low = static_cast<std::uint16_t>(min_unit);
    const auto span = static_cast<std::uint16_t>(max_unit - min_unit);
    const int tile = 1 << shift_;
    for (int v = 0; v < depth_mm.height; ++v) {
      const std::uint16_t* row = depth_mm.row(v);
      std::uint16_t* far = far_.data() + (v >> shift_) * tw_;
      std::uint16_t* near = near_.data() + (v >> shift_) * tw_;
      for (int t = 0; t < tw_; ++t) {
        const int u0 = t << shift_, count = std::min(tile, depth_mm.width - u0);
        std::uint16_t f = far[t], n = near[t];
        for (int k = 0; k < count; ++k) {
          const std::uint16_t d = row[u0 + k];
          const bool valid = static_cast<std::uint16_t>(d - low) <= span;
          f = std::max(f, valid ? d : std::uint16_t{0});
          n = std::min(n, valid ? d : kNone);
        }
        far[t] = f;
        near[t] = n;
      }
    }
  }
  // Farthest valid depth of the whole frame (0: none).
  int farthest() const { return *std::max_element(far_.begin(), far_.begin() + tw_ * th_); }
  // Farthest (0 if none) and nearest (kNone if none) depth over the tiles that pixels
  // [u0, u1] x [v0, v1] touch (clamped).
  void range(int u0, int v0, int u1, int v1, int& farthest, int& nearest) const {
    const int tu0 = std::max(0, u0) >> shift_, tu1 = std::min((tw_ << shift_) - 1, u1) >> shift_;
    const int tv0 = std::max(0, v0) >> shift_, tv1 = std::min((th_ << shift_) - 1, v1) >> shift_;
    farthest = 0;
    nearest = kNone;
    for (int tv = tv0; tv <= tv1; ++tv)
      for (int tu = tu0; tu <= tu1; ++tu) {
        const std::size_t i = static_cast<std::size_t>(tv * tw_ + tu);
        farthest = std::max<int>(farthest, far_[i]);
        nearest = std::min<int>(nearest, near_[i]);
      }
  }

 private:
  static int tiles_for(int pixels, int shift) { return (pixels + (1 << shift) - 1) >> shift; }
  std::array<std::uint16_t, kMaxTiles> far_{}, near_{};
  int shift_ = 4, tw_ = 0, th_ = 0;
};

}  // namespace sf::pipe::fixed_detail
