#pragma once
// Per-element kernels of the float reference's depth preprocessing and depth pyramid
// (preprocess.cpp, pyramid.cpp call them for every pixel). The fixed engine applies the same
// rules to integers (pipeline/fixed/preprocess_u16_shared.hpp), checked against these.
//
// Conventions: float depth is in metres, and a sample is valid when it is > 0 (0 = no
// measurement; NaN and negatives count as invalid too). Windows are clipped to the image: pixels
// outside it neither contribute nor count as holes. Means are taken as ref + mean(d - ref), so a
// constant input comes out bit-exact and nearby depths do not lose bits to the large common part.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "pipeline/types/image.hpp"

namespace sf::pipe {

inline bool is_valid_depth_m(float depth_m) { return depth_m > 0.0f; }

// ---- a. range / ROI crop ------------------------------------------------------------------

struct CropParams {
  float min_depth_m = 0.0f;                                      // inclusive
  float max_depth_m = 0.0f;                                      // inclusive
  int roi_left = 0, roi_top = 0, roi_right = 0, roi_bottom = 0;  // input pixels cut per border
};

inline constexpr float kMmPerM = 1000.0f;

// Metres, or 0 for no sample, out of range, or inside a cut border band. Division (not * 0.001f)
// so that the result is the float nearest to depth_mm / 1000: 300 mm is exactly 0.3f.
inline float crop_at(DepthView in_mm, int x, int y, const CropParams& p) {
  if (x < p.roi_left || y < p.roi_top || x >= in_mm.width - p.roi_right || y >= in_mm.height - p.roi_bottom)
    return 0.0f;
  const std::uint16_t depth_mm = in_mm.at(x, y);
  if (depth_mm == 0) return 0.0f;
  const float depth_m = static_cast<float>(depth_mm) / kMmPerM;
  return (depth_m >= p.min_depth_m && depth_m <= p.max_depth_m) ? depth_m : 0.0f;
}

// ---- b. block reduction -------------------------------------------------------------------

struct DownsampleParams {
  int factor_x = 1, factor_y = 1;  // input pixels per output pixel, per axis
  float max_diff_m = 0.0f;         // 3 * sigma_depth: samples farther from the median are left out
};

// Output pixel (x, y) from input block [x*fx, (x+1)*fx) x [y*fy, (y+1)*fy).
// Rule: take the block's lower median m of the valid samples (always a real sample, so the
// result never sits between two surfaces), then average the valid samples with |d - m| <=
// max_diff_m. A block across a depth step thus takes the majority side (ties: the nearer side)
// and never a value in between. No valid sample -> 0.
// The median is found by rank counting, O(n^2) in the block size, so no scratch is needed; n is
// 4 for the default 2x2 blocks.
inline float downsample_at(ImageView<const float> in, int x, int y, const DownsampleParams& p) {
  const int x0 = x * p.factor_x;
  const int y0 = y * p.factor_y;
  const int x1 = x0 + p.factor_x;
  const int y1 = y0 + p.factor_y;

  int valid = 0;
  for (int v = y0; v < y1; ++v)
    for (int u = x0; u < x1; ++u) valid += is_valid_depth_m(in.at(u, v)) ? 1 : 0;
  if (valid == 0) return 0.0f;

  // Lower median: the sample s with #(< s) <= k < #(<= s), k = (valid - 1) / 2.
  const int k = (valid - 1) / 2;
  float median = 0.0f;
  bool found = false;
  for (int v = y0; v < y1 && !found; ++v) {
    for (int u = x0; u < x1 && !found; ++u) {
      const float s = in.at(u, v);
      if (!is_valid_depth_m(s)) continue;
      int less = 0, less_or_equal = 0;
      for (int vv = y0; vv < y1; ++vv)
        for (int uu = x0; uu < x1; ++uu) {
          const float t = in.at(uu, vv);
          if (!is_valid_depth_m(t)) continue;
          less += t < s ? 1 : 0;
          less_or_equal += t <= s ? 1 : 0;
        }
      if (less <= k && k < less_or_equal) {
        median = s;
        found = true;
      }
    }
  }

  float offset_sum = 0.0f;
  int count = 0;
  for (int v = y0; v < y1; ++v)
    for (int u = x0; u < x1; ++u) {
      const float d = in.at(u, v);
      if (is_valid_depth_m(d) && std::fabs(d - median) <= p.max_diff_m) {
        offset_sum += d - median;
        ++count;
      }
    }
  return median + offset_sum / static_cast<float>(count);  // count >= 1: the median itself
}

// ---- c. morphological close and erosion of the valid mask --------------------------------

// Dilation of the valid mask by a (2r+1)^2 square: 1 where any sample in the window is valid.
inline std::uint8_t dilate_valid_at(ImageView<const float> in, int x, int y, int radius) {
  for (int v = std::max(0, y - radius); v <= std::min(in.height - 1, y + radius); ++v)
    for (int u = std::max(0, x - radius); u <= std::min(in.width - 1, x + radius); ++u)
      if (is_valid_depth_m(in.at(u, v))) return 1;
  return 0;
}

// Close = erosion of the dilated mask. Valid pixels keep their value (closing only adds). A hole
// pixel whose whole window is in the dilated mask becomes valid with the mean of the valid input
// samples in its window; there is at least one, since the pixel itself is in the dilated mask.
// For this erosion the outside of the image counts as a hole, so closing never fills in from the
// border: a cut ROI band stays cut, and holes within r of the border stay open.
inline float close_at(ImageView<const float> in, ImageView<const std::uint8_t> dilated, int x, int y, int radius) {
  const float centre = in.at(x, y);
  if (is_valid_depth_m(centre)) return centre;
  if (x < radius || y < radius || x >= in.width - radius || y >= in.height - radius) return 0.0f;
  for (int v = y - radius; v <= y + radius; ++v)
    for (int u = x - radius; u <= x + radius; ++u)
      if (dilated.at(u, v) == 0) return 0.0f;
  float ref = 0.0f;
  float offset_sum = 0.0f;
  int count = 0;
  for (int v = y - radius; v <= y + radius; ++v)
    for (int u = x - radius; u <= x + radius; ++u) {
      const float d = in.at(u, v);
      if (!is_valid_depth_m(d)) continue;
      if (count == 0) ref = d;
      offset_sum += d - ref;
      ++count;
    }
  return count > 0 ? ref + offset_sum / static_cast<float>(count) : 0.0f;
}

// Invalidates a valid pixel with an invalid one within Chebyshev distance r (the (2r+1)^2
// square): depth next to holes is where sensors produce flying pixels. The image border is not a
// hole.
inline float erode_at(ImageView<const float> in, int x, int y, int radius) {
  const float centre = in.at(x, y);
  if (!is_valid_depth_m(centre)) return 0.0f;
  for (int v = std::max(0, y - radius); v <= std::min(in.height - 1, y + radius); ++v)
    for (int u = std::max(0, x - radius); u <= std::min(in.width - 1, x + radius); ++u)
      if (!is_valid_depth_m(in.at(u, v))) return 0.0f;
  return centre;
}

// ---- d. bilateral filter ------------------------------------------------------------------

struct BilateralParams {
  int radius = 3;               // window half-width, pixels
  float sigma_space_px = 4.5f;  // spatial Gaussian
  float sigma_depth_m = 0.03f;  // range Gaussian
};

// Standard bilateral over the valid samples of the (2r+1)^2 window:
//   out = sum w d / sum w,  w = exp(-|q-p|^2 / (2 s_space^2) - (d_q - d_p)^2 / (2 s_depth^2)).
// Invalid centre -> 0; invalid neighbours get no weight. The centre's own weight is 1, so the
// denominator is never 0.
inline float bilateral_at(ImageView<const float> in, int x, int y, const BilateralParams& p) {
  const float centre = in.at(x, y);
  if (!is_valid_depth_m(centre)) return 0.0f;
  const float inv_two_var_space = 1.0f / (2.0f * p.sigma_space_px * p.sigma_space_px);
  const float inv_two_var_depth = 1.0f / (2.0f * p.sigma_depth_m * p.sigma_depth_m);
  float weight_sum = 0.0f;
  float weighted_offset_sum = 0.0f;
  for (int v = std::max(0, y - p.radius); v <= std::min(in.height - 1, y + p.radius); ++v) {
    for (int u = std::max(0, x - p.radius); u <= std::min(in.width - 1, x + p.radius); ++u) {
      const float d = in.at(u, v);
      if (!is_valid_depth_m(d)) continue;
      const float du = static_cast<float>(u - x);
      const float dv = static_cast<float>(v - y);
      const float diff = d - centre;
      const float w = std::exp(-(du * du + dv * dv) * inv_two_var_space - diff * diff * inv_two_var_depth);
      weight_sum += w;
      weighted_offset_sum += w * diff;
    }
  }
  return centre + weighted_offset_sum / weight_sum;
}

// ---- pyramid ------------------------------------------------------------------------------

// KinFu pyrDown on a 2x2 block (coarse pixel (x, y) covers fine [2x, 2x+2) x [2y, 2y+2), which
// is what Intrinsics::scaled(0.5) assumes). The block's centre sample is taken as (2x, 2y), as in
// KinFu: if it is invalid the result is invalid; otherwise the valid block samples within
// max_diff_m (3 sigma_depth) of it are averaged, so a depth step is not blurred into the next level.
inline float pyr_down_at(ImageView<const float> fine, int x, int y, float max_diff_m) {
  const float centre = fine.at(2 * x, 2 * y);
  if (!is_valid_depth_m(centre)) return 0.0f;
  float offset_sum = 0.0f;
  int count = 0;
  for (int v = 2 * y; v < 2 * y + 2; ++v)
    for (int u = 2 * x; u < 2 * x + 2; ++u) {
      const float d = fine.at(u, v);
      if (is_valid_depth_m(d) && std::fabs(d - centre) <= max_diff_m) {
        offset_sum += d - centre;
        ++count;
      }
    }
  return centre + offset_sum / static_cast<float>(count);  // count >= 1: the centre itself
}

}  // namespace sf::pipe
