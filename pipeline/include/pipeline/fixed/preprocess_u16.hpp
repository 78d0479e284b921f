#pragma once
// Depth preprocessing of the fixed engine, on uint16: the float reference's stages and
// per-element rules (preprocess.hpp) on integers: undistortion (nearest pixel), range/ROI crop
// fused into the block reduction, optional close and erosion, and bilateral_u16. Per-element
// rules: pipeline/fixed/preprocess_u16_shared.hpp. Every kernel takes a SimdPath that this CPU
// runs (simd_path_available) and calls one whole function for it; a path without a body of its
// own runs the scalar one.
#include <cstddef>
#include <cstdint>
#include <string>

#include "pipeline/config.hpp"
#include "pipeline/fixed/preprocess_u16_shared.hpp"
#include "pipeline/kernels/simd_path.hpp"
#include "pipeline/kernels/undistort_shared.hpp"
#include "pipeline/lens_undistortion.hpp"
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"

namespace sf::pipe {

// The integer crop/reduction parameters of a config and the input/compute sizes (sizes checked
// by check_preprocess_config). False, with one line in *error, when max_depth_m is past
// kMaxFilteredDepthMm.
bool reduce_u16_params(const PreprocessConfig& config, int input_width, int input_height, int compute_width,
                       int compute_height, ReduceU16Params& out, std::string* error = nullptr);

// Range LUT (fixedpoint RangeWeightLut as Q0.8, 64 entries of |difference| in quarter
// millimetres, step 2^k units with the smallest k that reaches 3.5 sigma: 2 mm for 30 mm) and
// Q0.8 spatial weights. False, with one line in *error, when the radius is past
// kMaxBilateralRadius or a sigma is not > 0.
bool init_bilateral_u16_tables(int radius, float sigma_space_px, float sigma_depth_m, BilateralU16Tables& out,
                               std::string* error = nullptr);

// @brief Crop and block reduction: per output pixel, the lower median of its block's cropped
//        samples, then the mean of those within p.max_diff_mm of it (reduce_u16_at).
// @param in_mm  input depth, millimetres, 0 = none.
// @param p      reduce_u16_params(): block factors, depth range and ROI (millimetres, pixels).
// @param out_q  the input size divided by p's factors; quarter millimetres, 0 = none.
// @param path   scalar, sse41 (runs scalar), avx2 or neon.
// @return false, writing nothing, when the sizes do not fit.
// Scaling and overflow: int32 sums of at most factor_x * factor_y offsets below 2^16; results are
// at most 4 * max_mm <= 65532 (init() refuses max_depth_m above 16.383 m, the largest depth a
// quarter-millimetre uint16 holds), so nothing saturates. Every path gives the same integers.
// Never allocates.
bool reduce_depth_u16(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q, SimdPath path);

// @brief Bilateral filter with LUT weights: out = centre + round(sum w (d - centre) / sum w) over
//        the valid samples of the (2r+1)^2 window clipped to the image (bilateral_u16_at).
// @param in      depth, quarter millimetres, 0 = none.
// @param tables  init_bilateral_u16_tables(): Q0.8 range and spatial weights, the weight shift.
// @param out     the size of in, not aliased; quarter millimetres, 0 where the centre is.
// @param path    scalar, sse41 (runs scalar), avx2 or neon (16 pixels a step).
// @return false, writing nothing, on a size mismatch or tables not built.
// Scaling and overflow: a weight is (space * range) >> weight_shift <= 32512, and
// init_bilateral_u16_tables picks the shift so that the weighted-offset sum over a whole window
// stays below 2^31 in the int32 accumulators; the quotient is taken in float (rounded once for
// each conversion and the division, the same on every path). The output clamps to [0, 65535],
// which a weighted mean of uint16 samples cannot leave. Never allocates.
bool bilateral_u16(ImageView<const std::uint16_t> in, const BilateralU16Tables& tables, ImageView<std::uint16_t> out,
                   SimdPath path);

class PreprocessorU16 {
 public:
  // Allocates every buffer. False, with a one-line reason in *error, when
  // check_preprocess_config() refuses the config or sizes, or max_depth_m is past 16.383 m.
  [[nodiscard]] bool init(const PreprocessConfig& config, int input_width, int input_height, int compute_width,
                          int compute_height, std::string* error = nullptr);
  // As Preprocessor::set_lens: call at init time (it allocates).
  [[nodiscard]] bool set_lens(const Intrinsics& lens, std::string* error = nullptr);
  bool undistorting() const { return lens_.active(); }

  // One frame in millimetres (0 = none). Never allocates. False, with both outputs all invalid,
  // when the frame is not the input size (or init() has not succeeded).
  [[nodiscard]] bool run(DepthView input_mm, SimdPath path);

  // Compute size, millimetres (the quarter-millimetre result rounded, halves up), 0 = invalid:
  // after undistortion, crop, reduction, close and erosion; unfiltered. The float reference's
  // depth_m() in whole millimetres (the parity tests compare them).
  const Image<std::uint16_t>& depth_mm() const { return depth_mm_; }
  // The same unfiltered depth before that rounding, in quarter millimetres
  // (kFilteredMetresPerUnit): what the pipeline integrates, and its raycast's depth hint.
  ImageView<const std::uint16_t> depth_quarter_mm() const {
    const Image<std::uint16_t>& last = config_.erode_radius > 0         ? eroded_q_
                                       : config_.morph_close_radius > 0 ? closed_q_
                                                                        : reduced_q_;
    return last.view();
  }
  // The same depth, in quarter millimetres (kFilteredUnitsPerMm), through bilateral_u16. For the
  // pyramid and tracking; metres = value * kFilteredMetresPerUnit.
  const Image<std::uint16_t>& filtered() const { return filtered_; }
  static constexpr int kFilteredUnitsPerMm = sf::pipe::kFilteredUnitsPerMm;

  const PreprocessConfig& config() const { return config_; }
  int compute_width() const { return depth_mm_.width(); }
  int compute_height() const { return depth_mm_.height(); }
  std::size_t memory_bytes() const;

 private:
  PreprocessConfig config_;
  ReduceU16Params reduce_;
  BilateralU16Tables bilateral_;
  int input_width_ = 0;
  int input_height_ = 0;
  bool ready_ = false;
  LensUndistortion lens_;
  Image<std::uint16_t> reduced_q_;  // compute size from here on; quarter millimetres
  Image<std::uint16_t> closed_q_;   // empty without close
  Image<std::uint8_t> dilated_;     // close scratch, or empty
  Image<std::uint16_t> eroded_q_;   // empty without erosion
  Image<std::uint16_t> depth_mm_;
  Image<std::uint16_t> filtered_;
};

// @brief undistort_depth (preprocess.hpp) with a SIMD path: each output pixel copies its map's
//        nearest source pixel, or 0 where it has none.
// @param in_mm   depth, millimetres.
// @param map     the lens's source pixels (LensUndistortion), the size of in_mm.
// @param out_mm  the size of in_mm, not aliased.
// @param path    neon gathers 8 pixels a step (source offsets in vector lanes, one load a pixel);
//                other paths run undistort_depth's loop (SSE4.1 and AVX2 have no cheaper 16-bit
//                gather).
// @return false, writing nothing, where undistort_depth refuses the sizes.
// Scaling and overflow: offsets y * stride + x in int32; an image holds fewer than 2^31 pixels.
bool undistort_depth_u16(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm,
                         SimdPath path);

namespace detail {
// Path bodies behind the dispatchers (sizes already checked). x86 ones exist on x86 builds,
// NEON ones on aarch64 builds.
void undistort_depth_neon(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm);
void reduce_depth_u16_scalar(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q);
void reduce_depth_u16_avx2(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q);
void reduce_depth_u16_neon(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q);
void bilateral_u16_scalar(ImageView<const std::uint16_t> in, const BilateralU16Tables& t, ImageView<std::uint16_t> out);
void bilateral_u16_avx2(ImageView<const std::uint16_t> in, const BilateralU16Tables& t, ImageView<std::uint16_t> out);
void bilateral_u16_neon(ImageView<const std::uint16_t> in, const BilateralU16Tables& t, ImageView<std::uint16_t> out);

#if defined(__x86_64__) || defined(__i386__)
inline constexpr bool kBuildHasX86Paths = true;
#else
inline constexpr bool kBuildHasX86Paths = false;
#endif
#if defined(__aarch64__)
inline constexpr bool kBuildHasNeonPaths = true;
#else
inline constexpr bool kBuildHasNeonPaths = false;
#endif
}  // namespace detail

}  // namespace sf::pipe
