#include "hal/synthetic/kinect_noise.hpp"

#include <cmath>

namespace sf::hal::synthetic {

double axial_sigma_m(double z_m) {
  const double dz = z_m - 0.4;
  return 0.0012 + 0.0019 * dz * dz;
}

double quantise_depth_m(double z_m) {
  if (!(z_m > 0.0)) return 0.0;
  constexpr double kBf = kBaselineM * kDisparityFocalPx;
  const double steps = std::round(kBf / z_m * kDisparitySubpixels);
  return steps > 0.0 ? kBf * kDisparitySubpixels / steps : 0.0;
}

double NoiseRng::gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Marsaglia's polar form of Box-Muller: no sin/cos, about 1.27 pairs of draws per two samples.
  constexpr double kScale = 2.0 / 4294967296.0;
  double u = 0.0, v = 0.0, s = 0.0;
  do {
    u = static_cast<double>(engine_()) * kScale - 1.0;
    v = static_cast<double>(engine_()) * kScale - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * factor;
  has_spare_ = true;
  return u * factor;
}

}  // namespace sf::hal::synthetic
