#include "firmware/appliance/preview.hpp"

#include <algorithm>
#include <cmath>

namespace sf::fw::app {

void render_preview(const pipe::SurfaceMaps& model, const Eigen::Matrix3f& R_volume_from_cam, std::uint8_t* pixels,
                    int width, int height) {
  const int source_width = model.width();
  const int source_height = model.height();
  // The direction towards the light (the camera) in the volume frame: minus the optical axis.
  const Eigen::Vector3f to_light = -R_volume_from_cam.col(2).normalized();
  for (int y = 0; y < height; ++y) {
    const int sy = source_height > 0 ? std::min(source_height - 1, (2 * y + 1) * source_height / (2 * height)) : 0;
    for (int x = 0; x < width; ++x) {
      std::uint8_t& out =
          pixels[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
      out = 0;
      if (source_width <= 0 || source_height <= 0) continue;
      const int sx = std::min(source_width - 1, (2 * x + 1) * source_width / (2 * width));
      const Eigen::Vector3f& n = model.normals.at(sx, sy);
      if (!std::isfinite(n.x()) || !std::isfinite(n.y()) || !std::isfinite(n.z())) continue;
      const float shade = std::clamp(n.dot(to_light), 0.0f, 1.0f);
      out = static_cast<std::uint8_t>(1.0f + std::nearbyint(shade * 254.0f));
    }
  }
}

}  // namespace sf::fw::app
