#include "pipeline/preprocess.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

namespace sf::pipe {

namespace {

bool fail(std::string* error, const char* format, double a = 0, double b = 0, double c = 0, double d = 0) {
  if (error != nullptr) {
    char line[256];
    std::snprintf(line, sizeof line, format, a, b, c, d);
    *error = line;
  }
  return false;
}

template <typename A, typename B>
bool same_size(ImageView<A> a, ImageView<B> b) {
  return a.width == b.width && a.height == b.height;
}

template <typename T>
bool usable(ImageView<T> view) {
  return !view.empty() && view.width > 0 && view.height > 0 && view.stride >= view.width;
}

void copy_image(ImageView<const float> in, ImageView<float> out) {
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) out.at(x, y) = in.at(x, y);
}

}  // namespace

CropParams crop_params(const PreprocessConfig& config) {
  return {config.min_depth_m, config.max_depth_m, config.roi_left, config.roi_top, config.roi_right, config.roi_bottom};
}

BilateralParams bilateral_params(const PreprocessConfig& config) {
  return {config.bilateral_radius, config.bilateral_sigma_space_px, config.bilateral_sigma_depth_m};
}

bool check_preprocess_config(const PreprocessConfig& c, int input_width, int input_height, int compute_width,
                             int compute_height, std::string* error) {
  if (input_width <= 0 || input_height <= 0)
    return fail(error, "preprocess: input size %gx%g must be positive", input_width, input_height);
  if (compute_width <= 0 || compute_height <= 0)
    return fail(error, "compute.width x compute.height %gx%g must be positive", compute_width, compute_height);
  if (input_width % compute_width != 0)
    return fail(error, "compute.width %g does not divide the input width %g (need an integer factor)", compute_width,
                input_width);
  if (input_height % compute_height != 0)
    return fail(error, "compute.height %g does not divide the input height %g (need an integer factor)", compute_height,
                input_height);
  if (!(c.min_depth_m >= 0.0f) || !std::isfinite(c.min_depth_m))
    return fail(error, "preprocess.min_depth_m %g must be >= 0", c.min_depth_m);
  if (!(c.max_depth_m > c.min_depth_m) || !std::isfinite(c.max_depth_m))
    return fail(error, "preprocess.max_depth_m %g must be above min_depth_m %g", c.max_depth_m, c.min_depth_m);
  if (c.roi_left < 0 || c.roi_top < 0 || c.roi_right < 0 || c.roi_bottom < 0)
    return fail(error, "preprocess.roi_left/top/right/bottom %g/%g/%g/%g must be >= 0", c.roi_left, c.roi_top,
                c.roi_right, c.roi_bottom);
  if (c.roi_left + c.roi_right >= input_width)
    return fail(error, "preprocess.roi_left + roi_right (%g) leave nothing of the input width %g",
                c.roi_left + c.roi_right, input_width);
  if (c.roi_top + c.roi_bottom >= input_height)
    return fail(error, "preprocess.roi_top + roi_bottom (%g) leave nothing of the input height %g",
                c.roi_top + c.roi_bottom, input_height);
  if (c.morph_close_radius < 0)
    return fail(error, "preprocess.morph_close_radius %g must be >= 0", c.morph_close_radius);
  if (c.erode_radius < 0) return fail(error, "preprocess.erode_radius %g must be >= 0", c.erode_radius);
  if (c.bilateral_radius < 0) return fail(error, "preprocess.bilateral_radius %g must be >= 0", c.bilateral_radius);
  if (!(c.bilateral_sigma_space_px > 0.0f) || !std::isfinite(c.bilateral_sigma_space_px))
    return fail(error, "preprocess.bilateral_sigma_space_px %g must be > 0", c.bilateral_sigma_space_px);
  if (!(c.bilateral_sigma_depth_m > 0.0f) || !std::isfinite(c.bilateral_sigma_depth_m))
    return fail(error, "preprocess.bilateral_sigma_depth_m %g must be > 0", c.bilateral_sigma_depth_m);
  return true;
}

bool crop_depth_mm_to_m(DepthView in_mm, const CropParams& params, ImageView<float> out_m) {
  if (!usable(in_mm) || !usable(out_m) || !same_size(in_mm, out_m)) return false;
  for (int y = 0; y < out_m.height; ++y)
    for (int x = 0; x < out_m.width; ++x) out_m.at(x, y) = crop_at(in_mm, x, y, params);
  return true;
}

bool downsample_depth(ImageView<const float> in_m, float sigma_depth_m, ImageView<float> out_m) {
  if (!usable(in_m) || !usable(out_m) || in_m.data == out_m.data) return false;
  if (in_m.width % out_m.width != 0 || in_m.height % out_m.height != 0) return false;
  const DownsampleParams params{in_m.width / out_m.width, in_m.height / out_m.height,
                                kDownsampleSigmas * sigma_depth_m};
  for (int y = 0; y < out_m.height; ++y)
    for (int x = 0; x < out_m.width; ++x) out_m.at(x, y) = downsample_at(in_m, x, y, params);
  return true;
}

bool build_undistort_map(const Intrinsics& lens, ImageView<SourcePixel> map) {
  if (map.empty() || map.width != lens.width || map.height != lens.height || !lens.valid()) return false;
  for (int v = 0; v < map.height; ++v)
    for (int u = 0; u < map.width; ++u) map.at(u, v) = distorted_source_pixel(lens, u, v);
  return true;
}

bool undistort_depth(DepthView in_mm, ImageView<const SourcePixel> map, ImageView<std::uint16_t> out_mm) {
  if (!undistort_sizes_fit(in_mm, map, out_mm)) return false;
  for (int v = 0; v < out_mm.height; ++v)
    for (int u = 0; u < out_mm.width; ++u) out_mm.at(u, v) = undistort_at(in_mm, map, u, v);
  return true;
}

bool morph_close(ImageView<const float> in_m, int radius, ImageView<std::uint8_t> mask_scratch,
                 ImageView<float> out_m) {
  if (!usable(in_m) || !usable(out_m) || !same_size(in_m, out_m) || in_m.data == out_m.data || radius < 0) return false;
  if (radius == 0) {
    copy_image(in_m, out_m);
    return true;
  }
  if (!usable(mask_scratch) || !same_size(in_m, mask_scratch)) return false;
  for (int y = 0; y < in_m.height; ++y)
    for (int x = 0; x < in_m.width; ++x) mask_scratch.at(x, y) = dilate_valid_at(in_m, x, y, radius);
  const ImageView<const std::uint8_t> dilated{mask_scratch.data, mask_scratch.width, mask_scratch.height,
                                              mask_scratch.stride};
  for (int y = 0; y < out_m.height; ++y)
    for (int x = 0; x < out_m.width; ++x) out_m.at(x, y) = close_at(in_m, dilated, x, y, radius);
  return true;
}

bool erode_invalid(ImageView<const float> in_m, int radius, ImageView<float> out_m) {
  if (!usable(in_m) || !usable(out_m) || !same_size(in_m, out_m) || in_m.data == out_m.data || radius < 0) return false;
  for (int y = 0; y < out_m.height; ++y)
    for (int x = 0; x < out_m.width; ++x) out_m.at(x, y) = erode_at(in_m, x, y, radius);
  return true;
}

bool bilateral_filter(ImageView<const float> in_m, const BilateralParams& params, ImageView<float> out_m) {
  if (!usable(in_m) || !usable(out_m) || !same_size(in_m, out_m) || in_m.data == out_m.data || params.radius < 0 ||
      !(params.sigma_space_px > 0.0f) || !(params.sigma_depth_m > 0.0f))
    return false;
  for (int y = 0; y < out_m.height; ++y)
    for (int x = 0; x < out_m.width; ++x) out_m.at(x, y) = bilateral_at(in_m, x, y, params);
  return true;
}

bool Preprocessor::init(const PreprocessConfig& config, int input_width, int input_height, int compute_width,
                        int compute_height, std::string* error) {
  ready_ = false;
  if (!check_preprocess_config(config, input_width, input_height, compute_width, compute_height, error)) return false;
  config_ = config;
  crop_ = crop_params(config);
  bilateral_ = bilateral_params(config);
  input_width_ = input_width;
  input_height_ = input_height;
  cropped_.allocate(input_width, input_height, 0.0f);
  reduced_.allocate(compute_width, compute_height, 0.0f);
  closed_.allocate(config.morph_close_radius > 0 ? compute_width : 0,
                   config.morph_close_radius > 0 ? compute_height : 0, 0.0f);
  dilated_.allocate(config.morph_close_radius > 0 ? compute_width : 0,
                    config.morph_close_radius > 0 ? compute_height : 0, 0);
  depth_.allocate(compute_width, compute_height, 0.0f);
  filtered_.allocate(compute_width, compute_height, 0.0f);
  lens_.clear();
  ready_ = true;
  return true;
}

bool LensUndistortion::set_lens(bool enabled, const Intrinsics& lens, int width, int height, std::string* error) {
  clear();
  if (!enabled || !lens.distorted()) return true;
  if (lens.width != width || lens.height != height)
    return fail(error, "preprocess: lens is %gx%g, the input %gx%g", lens.width, lens.height, width, height);
  map_.allocate(width, height);
  undistorted_.allocate(width, height, 0);
  if (build_undistort_map(lens, map_.view())) return true;
  clear();
  return fail(error, "preprocess: lens intrinsics are not valid (fx %g, fy %g)", lens.fx, lens.fy);
}

void LensUndistortion::clear() {
  map_.allocate(0, 0);
  undistorted_.allocate(0, 0);
}

bool LensUndistortion::apply(DepthView& input_mm) {
  if (!active()) return true;
  const bool ok = undistort_depth(input_mm, std::as_const(map_).view(), undistorted_.view());
  input_mm = std::as_const(undistorted_).view();
  return ok;
}

std::size_t LensUndistortion::memory_bytes() const {
  return map_.size() * sizeof(SourcePixel) + undistorted_.size() * sizeof(std::uint16_t);
}

bool Preprocessor::set_lens(const Intrinsics& lens, std::string* error) {
  return lens_.set_lens(config_.undistort, lens, input_width_, input_height_, error);
}

bool Preprocessor::run(DepthView input_mm) {
  if (!ready_ || !usable(input_mm) || input_mm.width != input_width_ || input_mm.height != input_height_) {
    depth_.fill(0.0f);
    filtered_.fill(0.0f);
    return false;
  }
  // Sizes were fixed by init(), so the stage calls below cannot refuse; ok only guards that.
  bool ok = lens_.apply(input_mm);
  ok = ok && crop_depth_mm_to_m(input_mm, crop_, cropped_.view());
  ok = ok && downsample_depth(std::as_const(cropped_).view(), config_.bilateral_sigma_depth_m, reduced_.view());

  ImageView<const float> current = std::as_const(reduced_).view();
  if (config_.morph_close_radius > 0) {
    ok = ok && morph_close(current, config_.morph_close_radius, dilated_.view(), closed_.view());
    current = std::as_const(closed_).view();
  }
  if (config_.erode_radius > 0) {
    ok = ok && erode_invalid(current, config_.erode_radius, depth_.view());
  } else {
    copy_image(current, depth_.view());
  }
  ok = ok && bilateral_filter(std::as_const(depth_).view(), bilateral_, filtered_.view());
  if (!ok) {
    depth_.fill(0.0f);
    filtered_.fill(0.0f);
  }
  return ok;
}

std::size_t Preprocessor::memory_bytes() const {
  return (cropped_.size() + reduced_.size() + closed_.size() + depth_.size() + filtered_.size()) * sizeof(float) +
         dilated_.size() + lens_.memory_bytes();
}

}  // namespace sf::pipe
