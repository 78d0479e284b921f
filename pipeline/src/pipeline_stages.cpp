// The stages of Pipeline::process() for each engine: the fixed engine's kernels
// (pipeline/fixed/) or the float reference's.
#include <algorithm>

#include "pipeline/fixed/integrate_q15.hpp"
#include "pipeline/fixed/raycast_q15.hpp"
#include "pipeline/integrate.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/raycast.hpp"

namespace sf::pipe {

bool Pipeline::init_engine(const Intrinsics& input, std::string* error) {
  const int w = config_.compute_width;
  const int h = config_.compute_height;
  if (!fixed()) {
    simd_ = SimdPath::scalar;
    return preprocessor_.init(config_.preprocess, input.width, input.height, w, h, error) &&
           preprocessor_.set_lens(input, error) && depth_pyramid_.init(w, h, error);
  }
  simd_ = best_simd_path(config_.force_scalar);
  if (!preprocessor_u16_.init(config_.preprocess, input.width, input.height, w, h, error) ||
      !preprocessor_u16_.set_lens(input, error) || !depth_pyramid_u16_.init(w, h, error))
    return false;
  for (int level = 0; level < MapPyramid::kLevels; ++level)
    vertex_luts_[level].init(level_intrinsics(K_compute_, level));
  icp_fast_.init(w, h);
  bricks_.init(volume_);  // sized from the volume, which init() has made
  return true;
}

bool Pipeline::preprocess_stage(DepthView depth_mm) {
  if (!fixed()) {
    if (!preprocessor_.run(depth_mm)) return false;
    (void)build_pyramid(preprocessor_.filtered_m().view(), config_.preprocess.bilateral_sigma_depth_m, depth_pyramid_);
    for (int level = 0; level < MapPyramid::kLevels; ++level) {
      SurfaceMaps& maps = live_.levels[level];
      compute_vertex_map(depth_pyramid_.levels[level].view(), level_intrinsics(K_compute_, level),
                         maps.vertices.view());
      compute_normal_map(maps.vertices.view(), maps.normals.view());
    }
    return true;
  }
  if (!preprocessor_u16_.run(depth_mm, simd_)) return false;
  (void)build_pyramid_u16(preprocessor_u16_.filtered().view(), config_.preprocess.bilateral_sigma_depth_m,
                          depth_pyramid_u16_, simd_);
  for (int level = 0; level < MapPyramid::kLevels; ++level) {
    SurfaceMaps& maps = live_.levels[level];
    compute_vertex_map_u16(depth_pyramid_u16_.levels[level].view(), kFilteredMetresPerUnit, vertex_luts_[level],
                           maps.vertices.view(), simd_);
    compute_normal_map_fast(maps.vertices.view(), maps.normals.view(), simd_);
  }
  return true;
}

TrackResult Pipeline::track_stage(const Pose& guess, const IcpConfig& icp) {
  if (!fixed()) return track(live_, model_, K_compute_, T_volume_from_model_cam_, guess, icp);
  // The fixed engine stops a level at increments of 0.1 mm and 0.1 mrad, a tenth of the
  // sensor's depth noise, where the reference waits for 1e-6. Measured on fr1/rpy (360 frames):
  // 13.8 instead of 18.2 iterations a frame, ATE 0.02497 m instead of 0.02501 m, every frame
  // tracked; 3e-4 still holds (11.8 iterations), at 1e-3 tracking drifts and is lost.
  constexpr double kFixedConvergedIncrement = 1e-4;
  IcpConfig fast = icp;
  fast.converged_increment = std::max(icp.converged_increment, kFixedConvergedIncrement);
  return icp_fast_.track(live_, model_, K_compute_, T_volume_from_model_cam_, guess, fast, simd_);
}

void Pipeline::integrate_stage() {
  if (!fixed()) {
    integrate(volume_, preprocessor_.depth_m().view(), K_compute_, T_volume_from_cam_);
    return;
  }
  tsdf_integrate_q15(volume_, bricks_, preprocessor_u16_.depth_quarter_mm(), kFilteredMetresPerUnit, K_compute_,
                     T_volume_from_cam_, config_.preprocess.min_depth_m, config_.preprocess.max_depth_m, simd_);
}

void Pipeline::raycast_stage() {
  const float near_m = config_.preprocess.min_depth_m;
  const float far_m = config_.preprocess.max_depth_m;
  if (fixed()) {
    // The frame just integrated, at this pose, tells each ray where its surface is.
    const RayDepthHint hint{preprocessor_u16_.depth_quarter_mm(), kFilteredMetresPerUnit};
    (void)raycast_q15(volume_, bricks_, K_compute_, T_volume_from_cam_, near_m, far_m, config_.raycast,
                      model_.levels[0], simd_, &hint);
    for (int level = 1; level < MapPyramid::kLevels; ++level)
      downsample_maps_f32(model_.levels[level - 1], model_.levels[level], simd_);
    return;
  }
  raycast(volume_, K_compute_, T_volume_from_cam_, near_m, far_m, config_.raycast, model_.levels[0]);
  for (int level = 1; level < MapPyramid::kLevels; ++level)
    downsample_maps(model_.levels[level - 1], model_.levels[level]);
}

}  // namespace sf::pipe
