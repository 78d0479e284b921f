#include "pipeline/fixed/maps_fast.hpp"

#include "pipeline/fixed/maps_fast_shared.hpp"

namespace sf::pipe {

namespace {
#if defined(__x86_64__) || defined(__i386__)
constexpr bool kX86 = true;
#else
constexpr bool kX86 = false;
#endif
#if defined(__aarch64__)
constexpr bool kNeon = true;
#else
constexpr bool kNeon = false;
#endif

template <typename A, typename B>
bool same_size(ImageView<A> a, ImageView<B> b) {
  return a.width == b.width && a.height == b.height && !a.empty() && !b.empty() && a.stride >= a.width &&
         b.stride >= b.width;
}
}  // namespace

void VertexLut::init(const Intrinsics& K_level) {
  x_.assign(static_cast<std::size_t>(K_level.width > 0 ? K_level.width : 0), 0.0f);
  y_.assign(static_cast<std::size_t>(K_level.height > 0 ? K_level.height : 0), 0.0f);
  for (std::size_t u = 0; u < x_.size(); ++u) x_[u] = (static_cast<float>(u) - K_level.cx) / K_level.fx;
  for (std::size_t v = 0; v < y_.size(); ++v) y_[v] = (static_cast<float>(v) - K_level.cy) / K_level.fy;
}

namespace detail {

void vertex_map_u16_scalar(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                           ImageView<Eigen::Vector3f> out) {
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      out.at(x, y) = vertex_u16_at(depth, metres_per_unit, lut.x_factors(), lut.y_factors(), x, y);
}

void normal_map_fast_scalar(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out, int spacing) {
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) out.at(x, y) = normal_fast_at(vertices, x, y, spacing);
}

}  // namespace detail

void compute_vertex_map_u16(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                            ImageView<Eigen::Vector3f> out, SimdPath path) {
  if (!same_size(depth, out) || lut.width() != out.width || lut.height() != out.height) return;
  if constexpr (kX86) {
    if (path == SimdPath::sse41 || path == SimdPath::avx2)
      return detail::vertex_map_u16_sse41(depth, metres_per_unit, lut, out);
  }
  if constexpr (kNeon) {
    if (path == SimdPath::neon) return detail::vertex_map_u16_neon(depth, metres_per_unit, lut, out);
  }
  detail::vertex_map_u16_scalar(depth, metres_per_unit, lut, out);
}

void compute_normal_map_fast(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out, SimdPath path,
                             int spacing) {
  if (!same_size(vertices, out) || vertices.data == out.data || spacing < 1) return;
  if constexpr (kX86) {
    if (path == SimdPath::sse41 || path == SimdPath::avx2) return detail::normal_map_fast_sse41(vertices, out, spacing);
  }
  if constexpr (kNeon) {
    if (path == SimdPath::neon) return detail::normal_map_fast_neon(vertices, out, spacing);
  }
  detail::normal_map_fast_scalar(vertices, out, spacing);
}

}  // namespace sf::pipe
