#pragma once
// Frame-to-model tracking: projective data association and point-to-plane ICP, coarse to fine.
#include <array>

#include "pipeline/config.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"

namespace sf::pipe {

enum class TrackingState { ok, lost };

struct TrackResult {
  TrackingState state = TrackingState::lost;
  Pose T_volume_from_cam = Pose::Identity();  // the estimate; the caller keeps the old pose if lost
  float residual_rms_m = 0.0f;                // point-to-plane RMS over the inliers of the last finest iteration
  int inliers = 0;                            // at the finest level
  int valid_pixels = 0;                       // valid live vertices at the finest level
  int iterations = 0;                         // run in all, over all levels
  const char* reason = "";                    // why it is lost, for status and logs
};

// frame: live maps in camera coordinates. model: raycast maps in volume coordinates, seen
// from T_volume_from_model_cam. K: intrinsics of level 0 (the others are derived).
// The estimate starts from T_volume_from_cam_guess.
TrackResult track(const MapPyramid& frame, const MapPyramid& model, const Intrinsics& K,
                  const Pose& T_volume_from_model_cam, const Pose& T_volume_from_cam_guess, const IcpConfig& config);

}  // namespace sf::pipe
