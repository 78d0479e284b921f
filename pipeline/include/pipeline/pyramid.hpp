#pragma once
// The depth pyramid: level 0 is the filtered compute-resolution depth; each coarser level halves
// width and height (odd sizes drop their last row/column) by KinFu's pyrDown on 2x2 blocks
// (see pyr_down_at in pipeline/kernels/preprocess_shared.hpp). Metres, 0 = invalid.
#include <array>
#include <cstddef>
#include <string>

#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"

namespace sf::pipe {

struct DepthPyramid {
  static constexpr int kLevels = 3;
  std::array<Image<float>, kLevels> levels;

  // Allocates every level; width x height is level 0. False, with a one-line reason in *error,
  // when the coarsest level would be empty (width or height below 2^(kLevels-1)).
  bool init(int width, int height, std::string* error = nullptr);
  std::size_t memory_bytes() const;
};

// Pixels per axis of a level: level0_size halved `level` times, rounding down.
inline int pyramid_level_size(int level0_size, int level) { return level0_size >> level; }

// Copies level0 into out.levels[0] and builds the coarser levels; samples farther than
// 3 * sigma_depth_m from a block's centre sample are left out of its mean. Never allocates.
// False, writing nothing, when level0 is not the size out was initialised with.
bool build_pyramid(ImageView<const float> level0, float sigma_depth_m, DepthPyramid& out);

// Intrinsics of a pyramid level: level0.scaled(0.5^level), which keeps pixel centres aligned
// with the 2x2 blocks, with width/height set to the level's image size (scaled() rounds odd sizes
// up, pyrDown drops the last odd row/column).
Intrinsics level_intrinsics(const Intrinsics& level0, int level);

}  // namespace sf::pipe
