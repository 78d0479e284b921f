#pragma once
// Kinect v1 style depth degradation for the synthetic source: axial Gaussian noise that grows
// with z^2 (Nguyen, Izadi, Lovell 2012), disparity quantised to 1/8 pixel, and the holes a real
// sensor leaves at grazing angles, occlusion edges and outside its range. Each effect can be
// switched off on its own so that tests can measure one at a time.
#include <cstdint>
#include <random>

namespace sf::hal::synthetic {

// Kinect v1 disparity geometry: z = b * f / d, with d in pixels, measured in 1/8 pixel steps.
inline constexpr double kBaselineM = 0.075;
inline constexpr double kDisparityFocalPx = 580.0;
inline constexpr double kDisparitySubpixels = 8.0;

struct NoiseOptions {
  bool axial = true;            // Gaussian depth noise with sigma = axial_sigma_m(z)
  bool quantise = true;         // disparity rounded to 1/8 px, then converted back to depth
  bool grazing_dropout = true;  // no return where the view ray meets the surface too obliquely
  bool edge_dropout = true;     // no return next to an occlusion boundary
  bool range_limits = true;     // no return nearer than min_depth_m or farther than max_depth_m

  double max_incidence_deg = 78.0;  // angle between view ray and surface normal
  // A neighbour whose noise-free depth differs by more than edge_fraction * z (or that has no
  // surface at all) marks the pixel as an occlusion edge.
  double edge_fraction = 0.03;
  int edge_radius_px = 1;  // neighbours within this square window are compared
  double min_depth_m = 0.4;
  double max_depth_m = 4.5;

  // Exact depth: every effect off except the sensor's range limits.
  static NoiseOptions none() {
    NoiseOptions o;
    o.axial = o.quantise = o.grazing_dropout = o.edge_dropout = false;
    return o;
  }
};

// sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 metres, for z in metres.
double axial_sigma_m(double z_m);

// Depth after a round trip through Kinect v1 disparity (z -> d = b f / z -> nearest 1/8 px ->
// b f / d). Returns 0 for z <= 0 or a disparity that rounds to 0.
double quantise_depth_m(double z_m);

// Seeded, allocation-free Gaussian source: std::mt19937 plus our own Box-Muller, so that the
// same seed gives the same noise on every platform and standard library.
class NoiseRng {
 public:
  explicit NoiseRng(std::uint32_t seed = 1) : engine_(seed) {}
  void reseed(std::uint32_t seed) {
    engine_.seed(seed);
    has_spare_ = false;
  }
  // One sample of N(0, 1).
  double gaussian();

 private:
  std::mt19937 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace sf::hal::synthetic
