#pragma once
// The Kinect v1 disparity-to-depth model, shared by every backend that sees raw disparity
// (libfreenect FREENECT_DEPTH_11BIT, the gspca Kinect driver's V4L2 Y10B/Y16, fakenect dumps).
//
// Model: the raw 11-bit value d is linear in inverse depth,
//   1 / z_m = kKinectInvDepthSlope * d + kKinectInvDepthOffset,
// with Nicolas Burrus' published fit (OpenKinect wiki, "Imaging Information"):
// slope -0.0030711016 1/m, offset 3.3309495161 1/m. d = 0 is 300.2 mm, d = 500 is 557.0 mm,
// d = 1000 is 3848.4 mm, d = 1052 the last under 10 m; the depth diverges at d = 1085. The
// wiki puts the fit within 2 cm up to 2.5 m and 10 cm off at 4 m; it is not per-device.
// d = 2047 is the sensor's "no measurement"; depths beyond kKinectMaxDepthMm (10 m, where
// libfreenect's own FREENECT_DEPTH_MM stops too) and below one millimetre read as 0.
#include <array>
#include <cstdint>

namespace sf::hal {

inline constexpr int kKinectDisparityLevels = 2048;  // 11 bits
inline constexpr std::uint16_t kKinectDisparityInvalid = 2047;
inline constexpr double kKinectInvDepthSlope = -0.0030711016;  // 1/m per disparity unit
inline constexpr double kKinectInvDepthOffset = 3.3309495161;  // 1/m at d = 0
inline constexpr std::uint16_t kKinectMaxDepthMm = 10000;

// Millimetres for disparity d under the model, unrounded; 0 for d outside [0, 2046] or a depth
// outside (0, kKinectMaxDepthMm].
double kinect_depth_mm_from_disparity(int disparity);

// The model as a table: entry d is kinect_depth_mm_from_disparity(d) rounded to the nearest
// millimetre (0 = no measurement). Built once, on first use (thread-safe); read it per frame.
const std::array<std::uint16_t, kKinectDisparityLevels>& kinect_mm_from_disparity_lut();

// The inverse, for writing disparity (fakenect dumps, test vectors): the disparity whose
// table entry is nearest depth_mm. kKinectDisparityInvalid for 0 and for depths the model
// cannot express (nearer than table[0], 300 mm, or farther than kKinectMaxDepthMm).
std::uint16_t kinect_disparity_from_depth_mm(std::uint16_t depth_mm);

}  // namespace sf::hal
