#pragma once
// Depth preprocessing of the fixed engine, on uint16: the float reference's stages and per-element
// rules (preprocess.hpp) on integers. Undistortion (nearest pixel, the reference's own map;
// undistort_depth_u16, which gathers 8 pixels a step on NEON: the clip's NEON preprocessing
// 12.6 -> 10.8 M aarch64 instructions a frame), range/ROI crop fused into the block reduction,
// optional close and erosion, and bilateral_u16. Per-element rules: pipeline/fixed/preprocess_u16_shared.hpp.
//
// Every kernel takes a SimdPath (pipeline/kernels/simd_path.hpp) that this CPU runs
// (simd_path_available) and calls one whole function for it. Paths without a body of their own
// run the scalar one: sse41 for reduce and bilateral (AVX2 or scalar are what x86 machines pick).
//
// Overflow behaviour (reduce_depth_u16): int32 sums of at most factor_x * factor_y offsets
// below 2^16; results <= 4 * max_mm <= 65532 (init() refuses max_depth_m above 16.383 m, the
// largest depth a quarter-millimetre uint16 holds), so nothing saturates.
// Overflow behaviour (bilateral_u16): int32 accumulators; BilateralU16Tables::init picks the
// weight shift so the weighted-offset sum over a whole window stays below 2^31 (see
// bilateral_u16_at); the output clamps to [0, 65535], which a weighted mean of uint16 samples
// never reaches past.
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
// Q0.8 spatial weights. False, with one line in *error, when
// the radius is past kMaxBilateralRadius or a sigma is not > 0.
bool init_bilateral_u16_tables(int radius, float sigma_space_px, float sigma_depth_m, BilateralU16Tables& out,
                               std::string* error = nullptr);

// Crop and block reduction: in_mm (millimetres) to out_q (quarter millimetres); out is the input
// size divided by p's factors. False, writing nothing, when the sizes do not fit. Never allocates.
bool reduce_depth_u16(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q, SimdPath path);

// bilateral_u16: same size in and out, not aliased. False, writing nothing, on a size mismatch
// or tables not built. Never allocates.
bool bilateral_u16(ImageView<const std::uint16_t> in, const BilateralU16Tables& tables,
                   ImageView<std::uint16_t> out, SimdPath path);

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
  // after undistortion, crop, reduction, close and erosion; unfiltered. For TSDF integration.
  const Image<std::uint16_t>& depth_mm() const { return depth_mm_; }
  // The same unfiltered depth before that rounding, in quarter millimetres
  // (kFilteredMetresPerUnit): what the pipeline integrates (see tsdf_integrate_q15).
  ImageView<const std::uint16_t> depth_quarter_mm() const {
    const Image<std::uint16_t>& last = config_.erode_radius > 0 ? eroded_q_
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
  Image<std::uint16_t> reduced_q_;    // compute size from here on; quarter millimetres
  Image<std::uint16_t> closed_q_;     // empty without close
  Image<std::uint8_t> dilated_;       // close scratch, or empty
  Image<std::uint16_t> eroded_q_;     // empty without erosion
  Image<std::uint16_t> depth_mm_;
  Image<std::uint16_t> filtered_;
};

// undistort_depth (preprocess.hpp) with a SIMD path: the same pixels, the same checks (false,
// writing nothing, where it refuses). NEON gathers 8 pixels a step: their source offsets in
// vector lanes, one load per pixel. Other paths run undistort_depth's loop (the gather is a load
// and a select a pixel there; SSE4.1/AVX2 have no cheaper 16-bit gather).
// Overflow behaviour: offsets y * stride + x in int32; an image holds fewer than 2^31 pixels.
bool undistort_depth_u16(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm,
                         SimdPath path);

namespace detail {
// Path bodies behind the dispatchers (sizes already checked). x86 ones exist on x86 builds,
// NEON ones on aarch64 builds.
void undistort_depth_neon(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm);
void reduce_depth_u16_scalar(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q);
void reduce_depth_u16_avx2(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q);
void reduce_depth_u16_neon(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q);
void bilateral_u16_scalar(ImageView<const std::uint16_t> in, const BilateralU16Tables& t,
                          ImageView<std::uint16_t> out);
void bilateral_u16_avx2(ImageView<const std::uint16_t> in, const BilateralU16Tables& t,
                        ImageView<std::uint16_t> out);
void bilateral_u16_neon(ImageView<const std::uint16_t> in, const BilateralU16Tables& t,
                        ImageView<std::uint16_t> out);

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
