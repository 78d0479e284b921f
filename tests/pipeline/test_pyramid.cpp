// The 3-level depth pyramid (KinFu pyrDown on 2x2 blocks) and the per-level intrinsics.
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/pyramid.hpp"

namespace sf::pipe {
namespace {

constexpr float kSigmaDepth = 0.03f;

TEST(DepthPyramid, EachLevelHalvesTheSize) {
  const int sizes[][2] = {{16, 12}, {17, 13}, {320, 240}};
  for (const auto& [w, h] : sizes) {
    DepthPyramid pyramid;
    ASSERT_TRUE(pyramid.init(w, h));
    int expected_w = w, expected_h = h;
    for (int l = 0; l < DepthPyramid::kLevels; ++l) {
      EXPECT_EQ(pyramid.levels[l].width(), expected_w) << w << "x" << h << " level " << l;
      EXPECT_EQ(pyramid.levels[l].height(), expected_h) << w << "x" << h << " level " << l;
      expected_w /= 2;
      expected_h /= 2;
    }
  }
}

TEST(DepthPyramid, InitRejectsALevel0TooSmallForThreeLevels) {
  DepthPyramid pyramid;
  std::string error;
  EXPECT_FALSE(pyramid.init(3, 12, &error));
  EXPECT_NE(error.find("3x12"), std::string::npos) << error;
  EXPECT_TRUE(pyramid.init(4, 4, &error)) << error;
}

TEST(DepthPyramid, LevelIntrinsicsKeepPixelCentresAligned) {
  const Intrinsics K0{100.0f, 110.0f, 15.3f, 11.7f, 32, 24};
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(K0.width, K0.height));
  const Eigen::Vector3f points[] = {{0.1f, -0.05f, 1.0f}, {-0.2f, 0.1f, 2.5f}, {0.0f, 0.0f, 0.7f}};
  for (int l = 0; l < DepthPyramid::kLevels; ++l) {
    const Intrinsics K = level_intrinsics(K0, l);
    EXPECT_EQ(K.width, pyramid.levels[l].width()) << "level " << l;
    EXPECT_EQ(K.height, pyramid.levels[l].height()) << "level " << l;
    const float scale = std::ldexp(1.0f, l);
    EXPECT_FLOAT_EQ(K.fx, K0.fx / scale);
    EXPECT_FLOAT_EQ(K.fy, K0.fy / scale);
    for (const Eigen::Vector3f& p : points) {
      // Coarse pixel i covers fine pixels [s*i, s*(i+1)), whose centre is fine s*i + (s-1)/2.
      const Eigen::Vector2f fine = K0.project(p);
      const Eigen::Vector2f coarse = K.project(p);
      EXPECT_NEAR(scale * coarse.x() + 0.5f * (scale - 1.0f), fine.x(), 1e-4f) << "level " << l;
      EXPECT_NEAR(scale * coarse.y() + 0.5f * (scale - 1.0f), fine.y(), 1e-4f) << "level " << l;
    }
  }
}

TEST(DepthPyramid, LevelIntrinsicsOfOddSizeMatchThePyramid) {
  const Intrinsics K0{50.0f, 50.0f, 8.0f, 6.0f, 17, 13};
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(K0.width, K0.height));
  for (int l = 0; l < DepthPyramid::kLevels; ++l) {
    EXPECT_EQ(level_intrinsics(K0, l).width, pyramid.levels[l].width());
    EXPECT_EQ(level_intrinsics(K0, l).height, pyramid.levels[l].height());
  }
}

TEST(DepthPyramid, Level0IsACopyOfTheInputView) {
  // An 8x6 view with stride 11: padding must not leak in.
  const int w = 8, h = 6, stride = 11;
  std::vector<float> buffer(static_cast<std::size_t>(stride * h), -7.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      buffer[static_cast<std::size_t>(y * stride + x)] = 1.0f + 0.01f * static_cast<float>(x + 10 * y);
  const ImageView<const float> view{buffer.data(), w, h, stride};
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(w, h));
  ASSERT_TRUE(build_pyramid(view, kSigmaDepth, pyramid));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) EXPECT_EQ(pyramid.levels[0].at(x, y), view.at(x, y));
}

TEST(DepthPyramid, PlaneAtConstantDepthIsExactAtEveryLevel) {
  const Image<float> level0(16, 12, 1.337f);
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(16, 12));
  ASSERT_TRUE(build_pyramid(level0.view(), kSigmaDepth, pyramid));
  for (int l = 0; l < DepthPyramid::kLevels; ++l)
    for (int y = 0; y < pyramid.levels[l].height(); ++y)
      for (int x = 0; x < pyramid.levels[l].width(); ++x)
        EXPECT_EQ(pyramid.levels[l].at(x, y), 1.337f) << "level " << l << " at " << x << "," << y;
}

TEST(DepthPyramid, RampGivesItsValueAtEachCoarsePixelCentre) {
  // Dyadic slopes keep the float sums exact; the centre is where level_intrinsics puts it.
  const auto ramp = [](double x, double y) { return 1.0 + x / 256.0 + y / 512.0; };
  const int w = 16, h = 12;
  Image<float> level0(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) level0.at(x, y) = static_cast<float>(ramp(x, y));
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(w, h));
  ASSERT_TRUE(build_pyramid(std::as_const(level0).view(), kSigmaDepth, pyramid));
  for (int l = 1; l < DepthPyramid::kLevels; ++l) {
    const double s = std::ldexp(1.0, l);
    for (int y = 0; y < pyramid.levels[l].height(); ++y)
      for (int x = 0; x < pyramid.levels[l].width(); ++x)
        EXPECT_EQ(pyramid.levels[l].at(x, y), static_cast<float>(ramp(s * x + (s - 1) / 2, s * y + (s - 1) / 2)))
            << "level " << l << " at " << x << "," << y;
  }
}

TEST(DepthPyramid, DoesNotMixAcrossADepthStep) {
  const int w = 16, h = 12;
  Image<float> level0(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) level0.at(x, y) = x + y < 13 ? 0.5f : 1.5f;  // diagonal step
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(w, h));
  ASSERT_TRUE(build_pyramid(std::as_const(level0).view(), kSigmaDepth, pyramid));
  int near = 0, far = 0;
  for (int l = 1; l < DepthPyramid::kLevels; ++l)
    for (int y = 0; y < pyramid.levels[l].height(); ++y)
      for (int x = 0; x < pyramid.levels[l].width(); ++x) {
        const float d = pyramid.levels[l].at(x, y);
        EXPECT_TRUE(d == 0.5f || d == 1.5f) << "level " << l << " at " << x << "," << y << ": " << d;
        near += d == 0.5f ? 1 : 0;
        far += d == 1.5f ? 1 : 0;
      }
  EXPECT_GT(near, 0);
  EXPECT_GT(far, 0);
}

TEST(DepthPyramid, InvalidCentreSampleGivesAnInvalidCoarsePixel) {
  Image<float> level0(8, 8, 2.0f);
  level0.at(2, 2) = 0.0f;  // centre sample of level-1 pixel (1, 1); its other 3 are valid
  level0.at(5, 4) = 0.0f;  // level-1 pixel (2, 2): centre (4, 4) valid, one neighbour not
  level0.at(4, 5) = 0.0f;
  level0.at(5, 5) = 0.0f;
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(8, 8));
  ASSERT_TRUE(build_pyramid(std::as_const(level0).view(), kSigmaDepth, pyramid));
  EXPECT_EQ(pyramid.levels[1].at(1, 1), 0.0f);
  EXPECT_EQ(pyramid.levels[1].at(2, 2), 2.0f);  // the centre alone
  EXPECT_EQ(pyramid.levels[1].at(0, 0), 2.0f);
  EXPECT_EQ(pyramid.levels[2].at(0, 0), 2.0f);  // its centre, level-1 (0, 0), is valid
}

TEST(DepthPyramid, BuildRefusesAnInputOfTheWrongSize) {
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(16, 12));
  pyramid.levels[0].fill(-1.0f);
  const Image<float> wrong(16, 10, 1.0f);
  EXPECT_FALSE(build_pyramid(wrong.view(), kSigmaDepth, pyramid));
  EXPECT_EQ(pyramid.levels[0].at(0, 0), -1.0f);  // nothing written
}

}  // namespace
}  // namespace sf::pipe
