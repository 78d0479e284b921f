#include "pipeline/fixed/preprocess_u16.hpp"

namespace sf::pipe {

namespace detail {

void bilateral_u16_scalar(ImageView<const std::uint16_t> in, const BilateralU16Tables& t,
                          ImageView<std::uint16_t> out) {
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) out.at(x, y) = bilateral_u16_at(in, x, y, t);
}

}  // namespace detail

bool bilateral_u16(ImageView<const std::uint16_t> in, const BilateralU16Tables& tables, ImageView<std::uint16_t> out,
                   SimdPath path) {
  if (in.empty() || out.empty() || in.stride < in.width || out.stride < out.width || in.width != out.width ||
      in.height != out.height || static_cast<const void*>(in.data) == static_cast<const void*>(out.data) ||
      tables.radius < 0 || tables.radius > kMaxBilateralRadius || tables.range[0] == 0)
    return false;
  if constexpr (detail::kBuildHasX86Paths) {
    if (path == SimdPath::avx2) {
      detail::bilateral_u16_avx2(in, tables, out);
      return true;
    }
  }
  if constexpr (detail::kBuildHasNeonPaths) {
    if (path == SimdPath::neon) {
      detail::bilateral_u16_neon(in, tables, out);
      return true;
    }
  }
  detail::bilateral_u16_scalar(in, tables, out);
  return true;
}

}  // namespace sf::pipe
