#pragma once
// Raycast of the TSDF model into vertex/normal maps (volume frame) as seen from a pose.
#include "pipeline/config.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

// Marches every pixel's ray from near_m to far_m (depths along the optical axis) and writes the
// first zero crossing from outside to inside; pixels that hit nothing are invalid.
void raycast(const TsdfVolume& volume, const Intrinsics& K, const Pose& T_volume_from_cam, float near_m, float far_m,
             const RaycastConfig& config, SurfaceMaps& out);

}  // namespace sf::pipe
