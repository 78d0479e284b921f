#pragma once
// Depth preprocessing, float reference: lens undistortion (when the source has distortion),
// range/ROI crop (mm -> m), block reduction to the compute resolution, optional morphological
// close and erosion of the valid mask, bilateral filter.
// This is the oracle that the fixed-point and NEON kernels are checked against: clarity first.
// Float images hold metres; 0 = invalid. The per-element rules are documented in
// pipeline/kernels/preprocess_shared.hpp.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pipeline/config.hpp"
#include "pipeline/kernels/preprocess_shared.hpp"
#include "pipeline/kernels/undistort_shared.hpp"
#include "pipeline/lens_undistortion.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"

namespace sf::pipe {

// Block reduction keeps samples within this many sigma_depth of the block's median.
inline constexpr float kDownsampleSigmas = 3.0f;

CropParams crop_params(const PreprocessConfig& config);
BilateralParams bilateral_params(const PreprocessConfig& config);

// False, with one line naming the field and value in *error (if given), when the config or the
// sizes cannot work: e.g. an input size that is not an integer multiple of the compute size.
bool check_preprocess_config(const PreprocessConfig& config, int input_width, int input_height, int compute_width,
                             int compute_height, std::string* error);

// Stage functions with caller-owned outputs, in pipeline order. `out` must not alias `in`. Each
// returns false, writing nothing, when the sizes do not fit; none allocates.

// Fills map (the lens' image size) with distorted_source_pixel of every pixel.
bool build_undistort_map(const Intrinsics& lens, ImageView<SourcePixel> map);
// Same size in, map and out: out(u, v) = in at map(u, v), or 0.
bool undistort_depth(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm);
// Same size in and out.
bool crop_depth_mm_to_m(DepthView in_mm, const CropParams& params, ImageView<float> out_m);
// in must be an integer multiple of out in each axis (factor >= 1); see downsample_at.
bool downsample_depth(ImageView<const float> in_m, float sigma_depth_m, ImageView<float> out_m);
// Dilation then erosion by a (2r+1)^2 square; mask_scratch is the size of in. radius 0 copies.
bool morph_close(ImageView<const float> in_m, int radius, ImageView<std::uint8_t> mask_scratch, ImageView<float> out_m);
// Drops valid pixels within r (square window) of an invalid one. radius 0 copies.
bool erode_invalid(ImageView<const float> in_m, int radius, ImageView<float> out_m);
bool bilateral_filter(ImageView<const float> in_m, const BilateralParams& params, ImageView<float> out_m);

class Preprocessor {
 public:
  // Allocates every buffer, scratch included. False, with a one-line reason in *error, when
  // check_preprocess_config() refuses the config or sizes.
  [[nodiscard]] bool init(const PreprocessConfig& config, int input_width, int input_height, int compute_width,
                          int compute_height, std::string* error = nullptr);
  // Call after init(), at init time (it allocates): when config.undistort is on and the lens is
  // distorted, run() removes its distortion first. False, with a reason, when the lens is not
  // the input size.
  [[nodiscard]] bool set_lens(const Intrinsics& lens, std::string* error = nullptr);
  bool undistorting() const { return lens_.active(); }

  // One frame, in millimetres (0 = none). Never allocates. False, with both outputs all invalid,
  // when the frame is not the input size given to init() (or init() has not succeeded).
  [[nodiscard]] bool run(DepthView input_mm);

  // After crop, reduction, close and erosion; unfiltered. For TSDF integration.
  const Image<float>& depth_m() const { return depth_; }
  // depth_m() through the bilateral filter. For the pyramid and tracking.
  const Image<float>& filtered_m() const { return filtered_; }

  const PreprocessConfig& config() const { return config_; }
  int compute_width() const { return depth_.width(); }
  int compute_height() const { return depth_.height(); }
  std::size_t memory_bytes() const;

 private:
  PreprocessConfig config_;
  CropParams crop_;
  BilateralParams bilateral_;
  int input_width_ = 0;
  int input_height_ = 0;
  bool ready_ = false;
  LensUndistortion lens_;
  Image<float> cropped_;  // input size
  Image<float> reduced_;  // compute size, from here on
  Image<float> closed_;
  Image<std::uint8_t> dilated_;  // close scratch
  Image<float> depth_;
  Image<float> filtered_;
};

}  // namespace sf::pipe
