#pragma once
// Pinhole intrinsics in pixels, at the resolution given by width x height, and the lens
// distortion of the images they describe (zero once undistorted).
#include <array>

#include <Eigen/Core>

namespace sf::pipe {

struct Intrinsics {
  float fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
  // Brown-Conrady k1, k2, p1, p2, k3 (OpenCV's and TUM's order), on normalised coordinates: a
  // point at (x, y) = ((u - cx) / fx, (v - cy) / fy) of an ideal pinhole image is seen at
  // distort(x, y) in this one. Independent of resolution.
  std::array<float, 5> distortion{};

  bool valid() const { return fx > 0 && fy > 0 && width > 0 && height > 0; }
  bool distorted() const {
    for (const float d : distortion)
      if (d != 0.0f) return true;
    return false;
  }

  // Intrinsics of the same camera sampled at width*factor x height*factor, with pixel centres
  // kept aligned (a pixel covers [x, x+1), so the centre shift is (factor - 1) / 2).
  Intrinsics scaled(float factor) const {
    const float shift = 0.5f * (factor - 1.0f);
    return {fx * factor,
            fy * factor,
            cx * factor + shift,
            cy * factor + shift,
            static_cast<int>(static_cast<float>(width) * factor + 0.5f),
            static_cast<int>(static_cast<float>(height) * factor + 0.5f),
            distortion};
  }

  Eigen::Vector3f back_project(float u, float v, float depth) const {
    return {(u - cx) * depth / fx, (v - cy) * depth / fy, depth};
  }
  Eigen::Vector2f project(const Eigen::Vector3f& p) const { return {p.x() * fx / p.z() + cx, p.y() * fy / p.z() + cy}; }
};

}  // namespace sf::pipe
