#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "base/allocation_counter.hpp"
#include "firmware/appliance/appliance.hpp"
#include "firmware/appliance/preview.hpp"

namespace sf::fw::app {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(AppliancePreview, ShadesNormalsByALightAtTheCamera) {
  pipe::SurfaceMaps maps;
  maps.init(320, 240);
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      Eigen::Vector3f n(kNaN, kNaN, kNaN);                            // no hit
      if (x < 100) n = Eigen::Vector3f(0, 0, -1);                     // faces the camera
      else if (x < 200) n = Eigen::Vector3f(0, -1, -1).normalized();  // 45 degrees off
      else if (x < 300) n = Eigen::Vector3f(0, 0, 1);                 // faces away
      maps.normals.at(x, y) = n;
    }
  std::vector<std::uint8_t> pixels(160 * 120, 77);
  std::uint64_t allocations = 0;
  {
    AllocationScope scope;
    render_preview(maps, Eigen::Matrix3f::Identity(), pixels.data(), 160, 120);
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(pixels[60 * 160 + 10], 255);                                            // head on
  EXPECT_NEAR(pixels[60 * 160 + 75], 1 + std::nearbyint(254 * std::sqrt(0.5)), 1);  // 45 degrees
  EXPECT_EQ(pixels[60 * 160 + 125], 1);                                             // a hit, unlit
  EXPECT_EQ(pixels[60 * 160 + 155], 0);                                             // no surface
}

TEST(AppliancePreview, TheLightTurnsWithTheCamera) {
  pipe::SurfaceMaps maps;
  maps.init(160, 120);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) maps.normals.at(x, y) = Eigen::Vector3f(-1, 0, 0);
  std::vector<std::uint8_t> pixels(160 * 120, 0);
  // A camera looking along +x (its optical axis z maps to world x): the surface faces it.
  Eigen::Matrix3f R;
  R << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  render_preview(maps, R, pixels.data(), 160, 120);
  EXPECT_EQ(pixels[0], 255);
  render_preview(maps, Eigen::Matrix3f::Identity(), pixels.data(), 160, 120);
  EXPECT_EQ(pixels[0], 1);  // seen edge-on from the identity camera
}

// The preview (and status) schedule: frames end on a 30 Hz grid, a little late each time, and
// a 200 ms period still gives 5 previews a second (now + period gave one every 233 ms: 4.3 Hz).
TEST(PreviewSchedule, AFixedGridKeepsTheRateWhenFramesEndLate) {
  std::int64_t next_ms = 0;
  int previews = 0;
  for (int frame = 0; frame < 300; ++frame) {  // 10 s
    const std::int64_t now_ms = frame * 1000 / 30 + 3;
    if (now_ms >= next_ms) {
      advance_on_grid(next_ms, 200, now_ms);
      ++previews;
    }
  }
  EXPECT_EQ(previews, 50);
  // After a stall longer than the period the grid starts again from now (no burst to catch up).
  next_ms = 1000;
  advance_on_grid(next_ms, 200, 5000);
  EXPECT_EQ(next_ms, 5200);
}

}  // namespace
}  // namespace sf::fw::app
