#pragma once
// build_pyramid_u16: the fixed engine's depth pyramid, on uint16 in the unit of its level 0.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/types/image.hpp"

namespace sf::pipe {

struct DepthPyramidU16 {
  static constexpr int kLevels = 3;
  std::array<Image<std::uint16_t>, kLevels> levels;

  // Allocates every level; w x h is level 0. False, with a one-line reason in *error, when the
  // coarsest level would be empty.
  bool init(int w, int h, std::string* error = nullptr);
  std::size_t memory_bytes() const;
};

// @brief Copies level0 into out.levels[0] and builds each coarser level by the reference's KinFu
//        pyrDown rule (pyr_down_at) on integers, per element pyr_down_u16_at
//        (preprocess_u16_shared.hpp): levels halve width and height, dropping an odd last row or
//        column, as DepthPyramid does.
// @param level0         depth, quarter millimetres (PreprocessorU16::filtered()), 0 = none.
// @param sigma_depth_m  samples farther than 3 * sigma_depth_m (whole quarter millimetres) from a
//                       block's centre sample are left out of its mean.
// @param out            init()ed at level0's size.
// @param path           scalar, sse41 (runs scalar), avx2 or neon.
// @return false, writing nothing, when level0 is not the size out was initialised with.
// Scaling and overflow: four offsets of at most 65535 summed in int32; the rounded mean lies
// between the kept samples, so it fits uint16 and nothing saturates. Every path gives the same
// integers. Never allocates.
bool build_pyramid_u16(ImageView<const std::uint16_t> level0, float sigma_depth_m, DepthPyramidU16& out, SimdPath path);

// The max_diff build_pyramid_u16 uses for sigma_depth_m, in quarter millimetres.
std::int32_t pyramid_u16_max_diff(float sigma_depth_m);

// One level from the next finer one (coarse = fine halved, rounding down). Sizes unchecked.
void pyr_down_u16(ImageView<const std::uint16_t> fine, std::int32_t max_diff, ImageView<std::uint16_t> coarse,
                  SimdPath path);

namespace detail {
void pyr_down_u16_scalar(ImageView<const std::uint16_t> fine, std::int32_t max_diff, ImageView<std::uint16_t> coarse);
void pyr_down_u16_avx2(ImageView<const std::uint16_t> fine, std::int32_t max_diff, ImageView<std::uint16_t> coarse);
void pyr_down_u16_neon(ImageView<const std::uint16_t> fine, std::int32_t max_diff, ImageView<std::uint16_t> coarse);
}  // namespace detail

}  // namespace sf::pipe
