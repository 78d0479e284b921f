#include "pipeline/fixed/pyramid_u16.hpp"

#include <cmath>
#include <cstring>
#include <utility>

#include "pipeline/fixed/preprocess_u16.hpp"
#include "pipeline/pyramid.hpp"

namespace sf::pipe {

namespace {
constexpr double kPyramidSigmas = 3.0;  // as pyramid.cpp: KinFu's pyrDown threshold
}  // namespace

bool DepthPyramidU16::init(int w, int h, std::string* error) {
  const int min_size = 1 << (kLevels - 1);
  if (w < min_size || h < min_size) {
    if (error != nullptr)
      *error = "pyramid: level 0 size " + std::to_string(w) + "x" + std::to_string(h) + " is too small for " +
               std::to_string(kLevels) + " levels (need at least " + std::to_string(min_size) + "x" +
               std::to_string(min_size) + ")";
    for (auto& level : levels) level.allocate(0, 0);
    return false;
  }
  for (int l = 0; l < kLevels; ++l) levels[l].allocate(pyramid_level_size(w, l), pyramid_level_size(h, l), 0);
  return true;
}

std::size_t DepthPyramidU16::memory_bytes() const {
  std::size_t bytes = 0;
  for (const auto& level : levels) bytes += level.size() * sizeof(std::uint16_t);
  return bytes;
}

std::int32_t pyramid_u16_max_diff(float sigma_depth_m) {
  // The float product the reference compares with, in whole quarter millimetres (1e-3: the
  // float 3 * 0.03f is a hair under 0.09).
  const double units =
      static_cast<double>(static_cast<float>(kPyramidSigmas) * sigma_depth_m) * 1000.0 * kFilteredUnitsPerMm;
  return static_cast<std::int32_t>(std::min(65535.0, std::floor(units + 1e-3)));
}

namespace detail {
void pyr_down_u16_scalar(ImageView<const std::uint16_t> fine, std::int32_t max_diff, ImageView<std::uint16_t> coarse) {
  for (int y = 0; y < coarse.height; ++y)
    for (int x = 0; x < coarse.width; ++x) coarse.at(x, y) = pyr_down_u16_at(fine, x, y, max_diff);
}
}  // namespace detail

void pyr_down_u16(ImageView<const std::uint16_t> fine, std::int32_t max_diff, ImageView<std::uint16_t> coarse,
                  SimdPath path) {
  if constexpr (detail::kBuildHasX86Paths) {
    if (path == SimdPath::avx2) return detail::pyr_down_u16_avx2(fine, max_diff, coarse);
  }
  if constexpr (detail::kBuildHasNeonPaths) {
    if (path == SimdPath::neon) return detail::pyr_down_u16_neon(fine, max_diff, coarse);
  }
  detail::pyr_down_u16_scalar(fine, max_diff, coarse);
}

bool build_pyramid_u16(ImageView<const std::uint16_t> level0, float sigma_depth_m, DepthPyramidU16& out,
                       SimdPath path) {
  Image<std::uint16_t>& base = out.levels[0];
  if (level0.data == nullptr || level0.stride < level0.width || level0.width != base.width() ||
      level0.height != base.height() || base.size() == 0 || level0.data == base.data())
    return false;
  for (int y = 0; y < base.height(); ++y)
    std::memcpy(base.view().row(y), level0.row(y), static_cast<std::size_t>(base.width()) * sizeof(std::uint16_t));
  const std::int32_t max_diff = pyramid_u16_max_diff(sigma_depth_m);
  for (int l = 1; l < DepthPyramidU16::kLevels; ++l)
    pyr_down_u16(std::as_const(out.levels[l - 1]).view(), max_diff, out.levels[l].view(), path);
  return true;
}

}  // namespace sf::pipe
