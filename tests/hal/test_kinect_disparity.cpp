#include <cstdlib>

#include <gtest/gtest.h>

#include "hal/kinect_disparity.hpp"

namespace sf::hal {
namespace {

// Expected values computed by hand from 1000 / (-0.0030711016 d + 3.3309495161).
TEST(KinectDisparity, TableMatchesHandComputedModel) {
  const auto& lut = kinect_mm_from_disparity_lut();
  EXPECT_EQ(lut[0], 300);      // 300.21
  EXPECT_EQ(lut[1], 300);      // 300.49
  EXPECT_EQ(lut[500], 557);    // 556.98
  EXPECT_EQ(lut[1000], 3848);  // 3848.40
  EXPECT_EQ(lut[1050], 9408);  // 9407.97
  EXPECT_NEAR(kinect_depth_mm_from_disparity(1000), 3848.405, 0.001);
}

TEST(KinectDisparity, NoMeasurementAndOutOfRangeReadAsZero) {
  const auto& lut = kinect_mm_from_disparity_lut();
  EXPECT_EQ(lut[kKinectDisparityInvalid], 0);
  EXPECT_EQ(lut[1053], 0);  // first beyond 10 m
  EXPECT_EQ(lut[1084], 0);  // 533 m: the model's pole is near
  EXPECT_EQ(lut[1085], 0);  // past the pole
  EXPECT_EQ(kinect_depth_mm_from_disparity(-1), 0.0);
  EXPECT_NE(lut[1052], 0);
}

TEST(KinectDisparity, TableIsMonotonicOverValidRange) {
  const auto& lut = kinect_mm_from_disparity_lut();
  for (int d = 1; d <= 1052; ++d) EXPECT_GE(lut[d], lut[d - 1]) << "d = " << d;
}

TEST(KinectDisparity, InverseRoundTripsEveryTableEntry) {
  const auto& lut = kinect_mm_from_disparity_lut();
  for (int d = 0; d <= 1052; ++d) {
    const std::uint16_t back = kinect_disparity_from_depth_mm(lut[d]);
    // Near 300 mm two disparities round to the same millimetre; either is the right answer.
    EXPECT_EQ(lut[back], lut[d]) << "d = " << d;
  }
}

TEST(KinectDisparity, InversePicksNearestRepresentableDepth) {
  const auto& lut = kinect_mm_from_disparity_lut();
  const std::uint16_t d = kinect_disparity_from_depth_mm(2000);
  ASSERT_NE(d, kKinectDisparityInvalid);
  EXPECT_LE(std::abs(lut[d] - 2000), std::abs(lut[d + 1] - 2000));
  EXPECT_LE(std::abs(lut[d] - 2000), std::abs(lut[d - 1] - 2000));
}

TEST(KinectDisparity, InverseRefusesWhatTheSensorCannotSee) {
  EXPECT_EQ(kinect_disparity_from_depth_mm(0), kKinectDisparityInvalid);
  EXPECT_EQ(kinect_disparity_from_depth_mm(200), kKinectDisparityInvalid);
  EXPECT_EQ(kinect_disparity_from_depth_mm(12000), kKinectDisparityInvalid);
}

}  // namespace
}  // namespace sf::hal
