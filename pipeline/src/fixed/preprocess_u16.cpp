#include "pipeline/fixed/preprocess_u16.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "fixedpoint/fixed.hpp"
#include "fixedpoint/lut.hpp"
#include "pipeline/preprocess.hpp"

namespace sf::pipe {

namespace {

bool fail(std::string* error, const char* format, double a = 0, double b = 0) {
  if (error != nullptr) {
    char line[256];
    std::snprintf(line, sizeof line, format, a, b);
    *error = line;
  }
  return false;
}

template <typename T>
bool usable(ImageView<T> view) {
  return !view.empty() && view.width > 0 && view.height > 0 && view.stride >= view.width;
}

// A Q1_15 weight in [0, 32767] as Q0.8 (255 = 1), rounded.
std::uint8_t q15_to_q8(std::int32_t raw) { return static_cast<std::uint8_t>((raw * 255 + 16383) / 32767); }

}  // namespace

bool reduce_u16_params(const PreprocessConfig& c, int input_width, int input_height, int compute_width,
                       int compute_height, ReduceU16Params& out, std::string* error) {
  if (compute_width <= 0 || compute_height <= 0 || input_width % compute_width != 0 ||
      input_height % compute_height != 0)
    return fail(error, "preprocess: compute size %g x %g does not divide the input", compute_width, compute_height);
  ReduceU16Params p;
  p.factor_x = input_width / compute_width;
  p.factor_y = input_height / compute_height;
  // The integer limits that keep exactly what crop_at keeps: mm / 1000 in float, compared in float.
  int min_mm = 65536, max_mm = 0;
  for (int mm = 1; mm <= 65535; ++mm) {
    const float m = static_cast<float>(mm) / kMmPerM;
    if (m >= c.min_depth_m && m <= c.max_depth_m) {
      min_mm = std::min(min_mm, mm);
      max_mm = mm;
    }
  }
  if (max_mm > kMaxFilteredDepthMm)
    return fail(error,
                "preprocess.max_depth_m %g is past %g m, the fixed engine's largest depth (quarter millimetres "
                "in uint16)",
                c.max_depth_m, kMaxFilteredDepthMm / 1000.0);
  if (min_mm > max_mm) return fail(error, "preprocess.min_depth_m %g keeps no millimetre sample", c.min_depth_m);
  p.min_mm = static_cast<std::uint16_t>(min_mm);
  p.max_mm = static_cast<std::uint16_t>(max_mm);
  p.x_begin = c.roi_left;
  p.x_end = input_width - c.roi_right;
  p.y_begin = c.roi_top;
  p.y_end = input_height - c.roi_bottom;
  // Whole millimetres within kDownsampleSigmas sigma (a sample exactly on the float threshold
  // may fall either side of the reference's float comparison).
  p.max_diff_mm =
      static_cast<int>(std::floor(static_cast<double>(kDownsampleSigmas * c.bilateral_sigma_depth_m) * 1000.0 + 1e-3));
  out = p;
  return true;
}

bool init_bilateral_u16_tables(int radius, float sigma_space_px, float sigma_depth_m, BilateralU16Tables& out,
                               std::string* error) {
  if (radius < 0 || radius > kMaxBilateralRadius)
    return fail(error, "preprocess.bilateral_radius %g is out of range [0, %g]", radius, kMaxBilateralRadius);
  if (!(sigma_space_px > 0.0f) || !std::isfinite(sigma_space_px))
    return fail(error, "preprocess.bilateral_sigma_space_px %g must be > 0", sigma_space_px);
  if (!(sigma_depth_m > 0.0f) || !std::isfinite(sigma_depth_m))
    return fail(error, "preprocess.bilateral_sigma_depth_m %g must be > 0", sigma_depth_m);
  BilateralU16Tables t;
  t.radius = radius;
  const double sigma_units = static_cast<double>(sigma_depth_m) * 1000.0 * kFilteredUnitsPerMm;
  // Smallest power-of-two step whose table reaches 3.5 sigma: farther, exp(-x^2/2) is under half
  // a Q0.8 step. Sigmas past what 2^9-unit steps reach (about 37 m) get a shorter table.
  while (t.range_shift < kMaxBilateralRangeShift &&
         static_cast<double>(kBilateralRangeLutSize) * std::ldexp(1.0, t.range_shift) < 3.5 * sigma_units)
    ++t.range_shift;
  t.range_half = t.range_shift > 0 ? (1 << (t.range_shift - 1)) : 0;
  const fx::RangeWeightLut<kBilateralRangeLutSize> lut(sigma_units, std::ldexp(1.0, t.range_shift));
  if (!lut.valid()) return fail(error, "preprocess.bilateral_sigma_depth_m %g gives no range table", sigma_depth_m);
  for (std::size_t i = 0; i < kBilateralRangeLutSize; ++i) {
    t.range_u8[i] = q15_to_q8(lut.entry_raw(i));
    t.range[i] = t.range_u8[i];
  }
  t.range[kBilateralRangeLutSize] = 0;

  const int side = 2 * radius + 1;
  const double inv_two_var = 1.0 / (2.0 * static_cast<double>(sigma_space_px) * sigma_space_px);
  for (int dv = -radius; dv <= radius; ++dv)
    for (int du = -radius; du <= radius; ++du)
      t.space[static_cast<std::size_t>((dv + radius) * side + du + radius)] =
          q15_to_q8(fx::Q1_15(std::exp(-static_cast<double>(du * du + dv * dv) * inv_two_var)).raw());

  // Largest |difference| that maps to each range entry, for the accumulator bound.
  const auto max_diff_of = [&](int i) -> std::int64_t {
    return (static_cast<std::int64_t>(i) << t.range_shift) + (t.range_shift > 0 ? t.range_half - 1 : 0);
  };
  for (t.weight_shift = 1; t.weight_shift < 15; ++t.weight_shift) {
    std::int64_t bound = 0;
    for (int tap = 0; tap < side * side; ++tap) {
      std::int64_t worst = 0;
      for (int i = 0; i < kBilateralRangeLutSize; ++i) {
        const std::int64_t w = (static_cast<std::int64_t>(t.space[static_cast<std::size_t>(tap)]) *
                                t.range[static_cast<std::size_t>(i)]) >>
                               t.weight_shift;
        worst = std::max(worst, w * max_diff_of(i));
      }
      bound += worst;
    }
    if (bound < (std::int64_t{1} << 31) - 1) break;
  }
  out = t;
  return true;
}

namespace detail {

void reduce_depth_u16_scalar(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q) {
  for (int y = 0; y < out_q.height; ++y)
    for (int x = 0; x < out_q.width; ++x) out_q.at(x, y) = reduce_u16_at(in_mm, x, y, p);
}

}  // namespace detail

namespace {

// reduce_u16_at for 1x1 blocks: the cropped sample in quarter millimetres. A loop the compiler
// vectorises (the SIMD paths' form for a compute size equal to the input's).
void reduce_depth_u16_unit(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q) {
  const int x_begin = std::clamp(p.x_begin, 0, out_q.width), x_end = std::clamp(p.x_end, x_begin, out_q.width);
  for (int y = 0; y < out_q.height; ++y) {
    std::uint16_t* out = out_q.row(y);
    const bool row_kept = y >= p.y_begin && y < p.y_end;
    const std::uint16_t* in = in_mm.row(y);
    for (int x = 0; x < out_q.width; ++x) out[x] = 0;
    if (!row_kept) continue;
    for (int x = x_begin; x < x_end; ++x) {
      const std::uint16_t d = in[x];
      out[x] = (d >= p.min_mm && d <= p.max_mm) ? static_cast<std::uint16_t>(kFilteredUnitsPerMm * d) : 0;
    }
  }
}

}  // namespace

bool undistort_depth_u16(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm,
                         SimdPath path) {
  if constexpr (detail::kBuildHasNeonPaths) {
    if (path == SimdPath::neon) {
      if (!undistort_sizes_fit(in_mm, map, out_mm)) return false;
      detail::undistort_depth_neon(in_mm, map, out_mm);
      return true;
    }
  }
  return undistort_depth(in_mm, map, out_mm);
}

bool reduce_depth_u16(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q, SimdPath path) {
  if (!usable(in_mm) || !usable(out_q) || p.factor_x < 1 || p.factor_y < 1 || in_mm.width != out_q.width * p.factor_x ||
      in_mm.height != out_q.height * p.factor_y ||
      static_cast<const void*>(in_mm.data) == static_cast<const void*>(out_q.data))
    return false;
  if (path != SimdPath::scalar && p.factor_x == 1 && p.factor_y == 1) {
    reduce_depth_u16_unit(in_mm, p, out_q);
    return true;
  }
  if constexpr (detail::kBuildHasX86Paths) {
    if (path == SimdPath::avx2) {
      detail::reduce_depth_u16_avx2(in_mm, p, out_q);
      return true;
    }
  }
  if constexpr (detail::kBuildHasNeonPaths) {
    if (path == SimdPath::neon) {
      detail::reduce_depth_u16_neon(in_mm, p, out_q);
      return true;
    }
  }
  detail::reduce_depth_u16_scalar(in_mm, p, out_q);
  return true;
}

bool PreprocessorU16::init(const PreprocessConfig& config, int input_width, int input_height, int compute_width,
                           int compute_height, std::string* error) {
  ready_ = false;
  if (!check_preprocess_config(config, input_width, input_height, compute_width, compute_height, error)) return false;
  if (!reduce_u16_params(config, input_width, input_height, compute_width, compute_height, reduce_, error))
    return false;
  if (!init_bilateral_u16_tables(config.bilateral_radius, config.bilateral_sigma_space_px,
                                 config.bilateral_sigma_depth_m, bilateral_, error))
    return false;
  if (config.morph_close_radius > kMaxBilateralRadius)
    return fail(error, "preprocess.morph_close_radius %g is past %g", config.morph_close_radius, kMaxBilateralRadius);
  config_ = config;
  input_width_ = input_width;
  input_height_ = input_height;
  const bool closing = config.morph_close_radius > 0;
  reduced_q_.allocate(compute_width, compute_height, 0);
  closed_q_.allocate(closing ? compute_width : 0, closing ? compute_height : 0, 0);
  dilated_.allocate(closing ? compute_width : 0, closing ? compute_height : 0, 0);
  eroded_q_.allocate(config.erode_radius > 0 ? compute_width : 0, config.erode_radius > 0 ? compute_height : 0, 0);
  depth_mm_.allocate(compute_width, compute_height, 0);
  filtered_.allocate(compute_width, compute_height, 0);
  lens_.clear();
  ready_ = true;
  return true;
}

bool PreprocessorU16::set_lens(const Intrinsics& lens, std::string* error) {
  return lens_.set_lens(config_.undistort, lens, input_width_, input_height_, error);
}

bool PreprocessorU16::run(DepthView input_mm, SimdPath path) {
  if (!ready_ || !usable(input_mm) || input_mm.width != input_width_ || input_mm.height != input_height_) {
    depth_mm_.fill(0);
    filtered_.fill(0);
    return false;
  }
  // Sizes were fixed by init(), so the stage calls below cannot refuse; ok only guards that.
  bool ok = true;
  if (lens_.active()) {
    ok = undistort_depth_u16(input_mm, lens_.map(), lens_.output(), path);
    input_mm = lens_.output();
  }
  ok = ok && reduce_depth_u16(input_mm, reduce_, reduced_q_.view(), path);

  ImageView<const std::uint16_t> current = std::as_const(reduced_q_).view();
  const int close_r = config_.morph_close_radius;
  if (close_r > 0) {
    for (int y = 0; y < current.height; ++y)
      for (int x = 0; x < current.width; ++x) dilated_.at(x, y) = dilate_valid_u16_at(current, x, y, close_r);
    const ImageView<const std::uint8_t> dilated = std::as_const(dilated_).view();
    for (int y = 0; y < current.height; ++y)
      for (int x = 0; x < current.width; ++x) closed_q_.at(x, y) = close_u16_at(current, dilated, x, y, close_r);
    current = std::as_const(closed_q_).view();
  }
  const int erode_r = config_.erode_radius;
  if (erode_r > 0) {
    for (int y = 0; y < current.height; ++y)
      for (int x = 0; x < current.width; ++x) eroded_q_.at(x, y) = erode_u16_at(current, x, y, erode_r);
    current = std::as_const(eroded_q_).view();
  }
  // Millimetres for integration: quarter millimetres rounded, halves up (65535 + 2 fits int).
  for (int y = 0; y < current.height; ++y) {
    const std::uint16_t* q = current.row(y);
    std::uint16_t* mm = depth_mm_.view().row(y);
    for (int x = 0; x < current.width; ++x)
      mm[x] = static_cast<std::uint16_t>((static_cast<unsigned>(q[x]) + kFilteredUnitsPerMm / 2) / kFilteredUnitsPerMm);
  }
  ok = ok && bilateral_u16(current, bilateral_, filtered_.view(), path);
  if (!ok) {
    depth_mm_.fill(0);
    filtered_.fill(0);
  }
  return ok;
}

std::size_t PreprocessorU16::memory_bytes() const {
  return (reduced_q_.size() + closed_q_.size() + eroded_q_.size() + depth_mm_.size() + filtered_.size()) *
             sizeof(std::uint16_t) +
         dilated_.size() + lens_.memory_bytes() + sizeof(bilateral_);
}

}  // namespace sf::pipe
