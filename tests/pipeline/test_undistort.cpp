// Lens undistortion: the map against an independent inversion of the lens model, the per-frame
// copy against the map, and the Preprocessor's switch.
#include <cmath>
#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include "pipeline/preprocess.hpp"

namespace sf::pipe {
namespace {

// TUM freiburg1's published colour-camera model (the depth is registered to it).
Intrinsics fr1_lens() {
  Intrinsics K{517.3f, 516.5f, 318.6f, 255.3f, 640, 480};
  K.distortion = {0.2624f, -0.9531f, -0.0054f, 0.0026f, 1.1633f};
  return K;
}

// Inverts the lens model the other way round from the map: from a distorted pixel back to the
// ideal one, by fixed-point iteration (OpenCV's undistortPoints method).
void undistort_pixel(const Intrinsics& K, double us, double vs, double& u, double& v) {
  const double xd = (us - K.cx) / K.fx, yd = (vs - K.cy) / K.fy;
  double x = xd, y = yd;
  for (int i = 0; i < 50; ++i) {
    double xx = 0, yy = 0;
    distort_normalised(K, x, y, xx, yy);
    x += xd - xx;
    y += yd - yy;
  }
  u = x * K.fx + K.cx;
  v = y * K.fy + K.cy;
}

TEST(Undistort, LensWithoutDistortionMapsEveryPixelToItself) {
  Intrinsics K = fr1_lens();
  K.distortion = {};
  EXPECT_FALSE(K.distorted());
  Image<SourcePixel> map(K.width, K.height);
  ASSERT_TRUE(build_undistort_map(K, map.view()));
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      ASSERT_EQ(map.at(u, v).x, u);
      ASSERT_EQ(map.at(u, v).y, v);
    }
}

TEST(Undistort, MapTakesTheSourcePixelThatTheInverseModelSendsBack) {
  const Intrinsics K = fr1_lens();
  ASSERT_TRUE(K.distorted());
  Image<SourcePixel> map(K.width, K.height);
  ASSERT_TRUE(build_undistort_map(K, map.view()));
  int outside = 0;
  double worst_px = 0, largest_shift_px = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const SourcePixel s = map.at(u, v);
      if (s.x < 0) {
        ++outside;
        continue;
      }
      double ub = 0, vb = 0;
      undistort_pixel(K, s.x, s.y, ub, vb);
      // Rounding to the nearest source pixel moves up to half a pixel there, a little more here.
      worst_px = std::max(worst_px, std::hypot(ub - u, vb - v));
      largest_shift_px = std::max(largest_shift_px, std::hypot(s.x - u, s.y - v));
    }
  EXPECT_LT(worst_px, 0.8);
  EXPECT_GT(largest_shift_px, 5.0) << "fr1's lens moves its border pixels outwards by several pixels";
  // Those border pixels see past the sensor's edge: the corners of the ideal image have no depth.
  EXPECT_GT(outside, 0);
  EXPECT_LT(outside, K.width * K.height / 10);
  EXPECT_LT(map.at(0, 0).x, 0);
  EXPECT_GE(map.at(320, 240).x, 0);
}

TEST(Undistort, EachOutputPixelIsItsMappedInputPixelOrZero) {
  const Intrinsics K = fr1_lens();
  Image<SourcePixel> map(K.width, K.height);
  ASSERT_TRUE(build_undistort_map(K, map.view()));
  DepthImage in(K.width, K.height), out(K.width, K.height);
  for (int y = 0; y < K.height; ++y)
    for (int x = 0; x < K.width; ++x) in.at(x, y) = static_cast<std::uint16_t>(1 + x + 7 * y);
  ASSERT_TRUE(undistort_depth(std::as_const(in).view(), std::as_const(map).view(), out.view()));
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const SourcePixel s = map.at(u, v);
      ASSERT_EQ(out.at(u, v), s.x < 0 ? 0 : in.at(s.x, s.y)) << u << "," << v;
    }
  DepthImage small(320, 240);
  EXPECT_FALSE(undistort_depth(std::as_const(small).view(), std::as_const(map).view(), out.view()));
  EXPECT_FALSE(undistort_depth(std::as_const(in).view(), std::as_const(map).view(), in.view())) << "in place";
}

TEST(Undistort, PreprocessorUndistortsOnlyADistortedLensAndOnlyWhenAsked) {
  PreprocessConfig config;
  Preprocessor pre;
  ASSERT_TRUE(pre.init(config, 640, 480, 320, 240));
  Intrinsics pinhole = fr1_lens();
  pinhole.distortion = {};
  ASSERT_TRUE(pre.set_lens(pinhole));
  EXPECT_FALSE(pre.undistorting());
  const std::size_t plain_bytes = pre.memory_bytes();
  ASSERT_TRUE(pre.set_lens(fr1_lens()));
  EXPECT_TRUE(pre.undistorting());
  EXPECT_EQ(pre.memory_bytes(), plain_bytes + 640 * 480 * (sizeof(SourcePixel) + sizeof(std::uint16_t)));

  Intrinsics wrong_size = fr1_lens().scaled(0.5f);
  std::string error;
  EXPECT_FALSE(pre.set_lens(wrong_size, &error));
  EXPECT_NE(error.find("lens is 320x240, the input 640x480"), std::string::npos) << error;

  config.undistort = false;
  ASSERT_TRUE(pre.init(config, 640, 480, 320, 240));
  ASSERT_TRUE(pre.set_lens(fr1_lens()));
  EXPECT_FALSE(pre.undistorting());
}

TEST(Undistort, PreprocessorOutputOfADistortedLensIsTheUndistortedImage) {
  // A depth that grows with the source column: after undistortion, each compute pixel must hold
  // the depth of the column its map points at (constant rows keep the block mean exact).
  const Intrinsics K = fr1_lens();
  PreprocessConfig config;
  config.bilateral_radius = 0;
  Preprocessor pre;
  ASSERT_TRUE(pre.init(config, 640, 480, 640, 480));
  ASSERT_TRUE(pre.set_lens(K));
  DepthImage in(640, 480);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) in.at(x, y) = static_cast<std::uint16_t>(1000 + x);
  ASSERT_TRUE(pre.run(std::as_const(in).view()));
  Image<SourcePixel> map(640, 480);
  ASSERT_TRUE(build_undistort_map(K, map.view()));
  for (int v = 0; v < 480; v += 37)
    for (int u = 0; u < 640; u += 41) {
      const SourcePixel s = map.at(u, v);
      const float expected = s.x < 0 ? 0.0f : static_cast<float>(1000 + s.x) / 1000.0f;
      EXPECT_FLOAT_EQ(pre.depth_m().at(u, v), expected) << u << "," << v;
    }
}

}  // namespace
}  // namespace sf::pipe
