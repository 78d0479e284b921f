#pragma once
// Every pipeline parameter, with its documented default. firmware/ fills this from TOML
// (config/default.toml documents every key); the pipeline never reads files itself.
#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace sf::pipe {

struct PreprocessConfig {
  float min_depth_m = 0.3f;  // nearer samples are dropped (Kinect v1 cannot measure them)
  float max_depth_m = 4.0f;  // farther samples are dropped (noise grows with z^2)
  // Region of interest, in input pixels cut from each border; 0 keeps the whole image.
  int roi_left = 0, roi_top = 0, roi_right = 0, roi_bottom = 0;
  int morph_close_radius = 0;             // 0 = off; fills holes narrower than 2r+1 pixels
  int erode_radius = 0;                   // 0 = off; drops samples within r pixels of a hole (edge noise)
  int bilateral_radius = 3;               // half-width of the window, compute pixels
  float bilateral_sigma_space_px = 4.5f;  // spatial Gaussian sigma, compute pixels
  float bilateral_sigma_depth_m = 0.03f;  // range Gaussian sigma; a larger step is kept as an edge
  // Remove the lens distortion the source reports (TUM freiburg1/2 have it), nearest pixel, before
  // anything else; a source without distortion costs nothing.
  bool undistort = true;
};

struct IcpConfig {
  static constexpr int kLevels = 3;
  std::array<int, kLevels> iterations_coarse_to_fine{4, 5, 10};
  float distance_threshold_m = 0.10f;         // correspondences farther apart are rejected
  float angle_threshold_deg = 20.0f;          // and so are those whose normals differ more
  float max_residual_m = 0.03f;               // tracking is LOST above this point-to-plane RMS (finest level)
  float min_inlier_fraction = 0.10f;          // or below this share of valid compute pixels
  bool weight_by_depth_noise = true;          // weigh each point by 1/sigma_z^2 of its depth
  float max_translation_per_frame_m = 0.15f;  // or when the frame moved farther than a hand can
  float max_rotation_per_frame_deg = 20.0f;
  // A level stops iterating once an increment is below this, in radians and in metres alike.
  // The reference's 1e-6; the fixed engine's pipeline stops earlier (pipeline_stages.cpp).
  double converged_increment = 1e-6;
};

struct VolumeConfig {
  Eigen::Vector3i resolution{256, 256, 256};
  // Room scale by default: a hand-held sweep may turn the camera 90 degrees in any direction
  // (TUM fr1/rpy does), and what it then sees must still be inside. config/object.toml has
  // a 1.5 m object volume with 6 mm voxels.
  Eigen::Vector3f size_m{8.0f, 8.0f, 8.0f};
  float truncation_m = 0.08f;    // TSDF band half-width, about 2.5 voxels
  std::uint8_t max_weight = 64;  // running-average cap; keeps the model adaptable
  // Where the first camera sits in the volume, as fractions of size_m: at its centre, so the
  // volume reaches 4 m (the depth limit) every way it may turn.
  Eigen::Vector3f first_camera_at{0.5f, 0.5f, 0.5f};
};

struct RaycastConfig {
  // March step: this fraction of |tsdf| * truncation, the distance to the surface the TSDF
  // promises (the whole band far from it); never below half a voxel.
  float step_fraction_of_truncation = 0.8f;
};

// Which kernels run the frame: the fast fixed-point/SIMD engine, or the float reference that
// every fast kernel is checked against (kept in the tree, unchanged in behaviour).
enum class KernelEngine { fixed, float_ref };

// What the pipeline gives up, in this order, when frames overrun the budget (see deadline.hpp).
struct DeadlineConfig {
  // Off for lossless file replays (results repeat exactly); firmware turns it on for live
  // sensors and `scan --realtime`, where a late frame costs the next ones.
  bool enabled = false;
  float budget_ms = 33.3f;  // one frame of a 30 Hz sensor
};

struct PipelineConfig {
  int compute_width = 320;  // the input is reduced to this by block averaging
  int compute_height = 240;
  KernelEngine kernels = KernelEngine::fixed;
  // The fixed engine's plain scalar path everywhere (SCANFORGE_FORCE_SCALAR=1; not a config key).
  bool force_scalar = false;
  DeadlineConfig deadline;
  PreprocessConfig preprocess;
  IcpConfig icp;
  VolumeConfig volume;
  RaycastConfig raycast;
};

}  // namespace sf::pipe
