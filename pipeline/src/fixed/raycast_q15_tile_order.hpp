#pragma once
// The order in which raycast_q15 hands pixels to its rays (private to the kernel): 8x8 tiles, x
// fastest within a tile, then tiles x fastest, a tile row's pixels kLanes at a time. Neighbouring
// rays read the same voxels, which then stay in cache (the volume is x-fastest, so a ray's z
// neighbours are a slice apart).
#include <algorithm>

#include "raycast_q15_volume.hpp"

namespace sf::pipe::raycast_q15_detail {

class TileOrder {
 public:
  static constexpr int kTile = 8;
  static constexpr int kGroup = kLanes;  // pixels of a tile row at a time
  TileOrder(int width, int height) : width_(width), height_(height) {}
  // The next pixels (u0 + i, v), i < count.
  bool next(int& u0, int& v, int& count) {
    if (width_ <= 0 || tv_ >= height_) return false;
    const int row_end = std::min(tu_ + kTile, width_);
    u0 = tu_ + du_;
    v = tv_ + dv_;
    count = std::min(kGroup, row_end - u0);
    du_ += count;
    if (tu_ + du_ < row_end) return true;
    du_ = 0;
    if (++dv_ < std::min(kTile, height_ - tv_)) return true;
    dv_ = 0;
    tu_ += kTile;
    if (tu_ >= width_) {
      tu_ = 0;
      tv_ += kTile;
    }
    return true;
  }

 private:
  int width_, height_;
  int tu_ = 0, tv_ = 0, du_ = 0, dv_ = 0;
};

}  // namespace sf::pipe::raycast_q15_detail
