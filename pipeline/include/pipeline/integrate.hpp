#pragma once
// TSDF integration: fuses one depth image, seen from T_volume_from_cam, into the volume.
#include "pipeline/types/image.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"
#include "pipeline/volume.hpp"

namespace sf::pipe {

// depth_m: metres, 0 = invalid, at the resolution of K.
void integrate(TsdfVolume& volume, ImageView<const float> depth_m, const Intrinsics& K, const Pose& T_volume_from_cam);

}  // namespace sf::pipe
