#include "pipeline/pyramid.hpp"

#include <cmath>
#include <utility>

#include "pipeline/kernels/preprocess_shared.hpp"

namespace sf::pipe {

namespace {
constexpr float kPyramidSigmas = 3.0f;  // KinFu's pyrDown threshold: 3 sigma of the depth noise
}  // namespace

bool DepthPyramid::init(int width, int height, std::string* error) {
  const int min_size = 1 << (kLevels - 1);
  if (width < min_size || height < min_size) {
    if (error != nullptr)
      *error = "pyramid: level 0 size " + std::to_string(width) + "x" + std::to_string(height) + " is too small for " +
               std::to_string(kLevels) + " levels (need at least " + std::to_string(min_size) + "x" +
               std::to_string(min_size) + ")";
    for (auto& level : levels) level.allocate(0, 0);
    return false;
  }
  for (int l = 0; l < kLevels; ++l)
    levels[l].allocate(pyramid_level_size(width, l), pyramid_level_size(height, l), 0.0f);
  return true;
}

std::size_t DepthPyramid::memory_bytes() const {
  std::size_t bytes = 0;
  for (const auto& level : levels) bytes += level.size() * sizeof(float);
  return bytes;
}

bool build_pyramid(ImageView<const float> level0, float sigma_depth_m, DepthPyramid& out) {
  Image<float>& base = out.levels[0];
  if (level0.data == nullptr || level0.stride < level0.width || level0.width != base.width() ||
      level0.height != base.height() || base.size() == 0 || level0.data == base.data())
    return false;
  for (int y = 0; y < base.height(); ++y)
    for (int x = 0; x < base.width(); ++x) base.at(x, y) = level0.at(x, y);

  const float max_diff_m = kPyramidSigmas * sigma_depth_m;
  for (int l = 1; l < DepthPyramid::kLevels; ++l) {
    const ImageView<const float> fine = std::as_const(out.levels[l - 1]).view();
    Image<float>& coarse = out.levels[l];
    for (int y = 0; y < coarse.height(); ++y)
      for (int x = 0; x < coarse.width(); ++x) coarse.at(x, y) = pyr_down_at(fine, x, y, max_diff_m);
  }
  return true;
}

Intrinsics level_intrinsics(const Intrinsics& level0, int level) {
  Intrinsics K = level0.scaled(std::ldexp(1.0f, -level));
  K.width = pyramid_level_size(level0.width, level);
  K.height = pyramid_level_size(level0.height, level);
  return K;
}

}  // namespace sf::pipe
