#pragma once
// Per-element kernels of lens undistortion. The map is built once, at init, from the lens model
// (distorted_source_pixel); each frame then copies one source pixel per output pixel
// (undistort_at). Depth is never interpolated: a blend of two surfaces across an edge would be
// a point on neither, so the nearest source pixel is taken. undistort_at is the per-pixel step of
// undistort_depth (preprocess.cpp) and the tail of undistort_depth_u16's NEON body.
#include <cmath>
#include <cstdint>

#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"

namespace sf::pipe {

// The input pixel that ideal (undistorted) pixel (u, v) comes from; x < 0 when none does.
struct SourcePixel {
  std::int16_t x = -1;
  std::int16_t y = -1;
};

// Brown-Conrady, as OpenCV's projectPoints: where the normalised pinhole point (x, y) is seen
// through the lens. In double: this runs at init only, and the map should be exact.
inline void distort_normalised(const Intrinsics& K, double x, double y, double& xd, double& yd) {
  const double k1 = K.distortion[0], k2 = K.distortion[1], p1 = K.distortion[2], p2 = K.distortion[3],
               k3 = K.distortion[4];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
}

// The nearest input pixel to where the ray of ideal pixel (u, v) lands, or none when it lands
// outside the image.
inline SourcePixel distorted_source_pixel(const Intrinsics& K, int u, int v) {
  const double x = (u - static_cast<double>(K.cx)) / K.fx;
  const double y = (v - static_cast<double>(K.cy)) / K.fy;
  double xd = 0, yd = 0;
  distort_normalised(K, x, y, xd, yd);
  const double us = std::round(xd * K.fx + K.cx);
  const double vs = std::round(yd * K.fy + K.cy);
  if (!(us >= 0 && us < K.width && vs >= 0 && vs < K.height)) return {};
  return {static_cast<std::int16_t>(us), static_cast<std::int16_t>(vs)};
}

// The images an undistortion takes: all of one size, the output not the input.
inline bool undistort_sizes_fit(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm) {
  const bool input_usable = !in_mm.empty() && in_mm.width > 0 && in_mm.height > 0 && in_mm.stride >= in_mm.width;
  return input_usable && !map.empty() && !out_mm.empty() && map.width == in_mm.width && map.height == in_mm.height &&
         out_mm.width == in_mm.width && out_mm.height == in_mm.height && in_mm.data != out_mm.data;
}

inline std::uint16_t undistort_at(DepthView in_mm, ImageView<const SourcePixel> map, int u, int v) {
  const SourcePixel s = map.at(u, v);
  return s.x < 0 ? std::uint16_t{0} : in_mm.at(s.x, s.y);
}

}  // namespace sf::pipe
