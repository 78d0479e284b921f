#include "pipeline/icp.hpp"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "pipeline/kernels/icp_shared.hpp"

namespace sf::pipe {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Below this smallest eigenvalue of A^T A (per inlier) the geometry cannot constrain all six
// degrees of freedom (a single plane, say), and the solution would be noise.
constexpr double kMinEigenPerInlier = 1e-6;

struct NormalEquations {
  Eigen::Matrix<double, 6, 6> AtA = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> Atb = Eigen::Matrix<double, 6, 1>::Zero();
  double residual_sq = 0.0;  // unweighted, in metres^2: what the LOST verdict judges
  double weight_sum = 0.0;
  int inliers = 0;
  int valid = 0;
};

NormalEquations accumulate(const SurfaceMaps& live, const SurfaceMaps& model, const Intrinsics& K,
                           const Pose& T_volume_from_cam, const Pose& T_model_cam_from_volume,
                           const IcpThresholds& th) {
  const Eigen::Matrix3f R = T_volume_from_cam.linear().cast<float>();
  const Eigen::Vector3f t = T_volume_from_cam.translation().cast<float>();
  const Eigen::Matrix3f R_model_inv = T_model_cam_from_volume.linear().cast<float>();
  const Eigen::Vector3f t_model_inv = T_model_cam_from_volume.translation().cast<float>();
  NormalEquations eq;
  IcpRow row;
  for (int y = 0; y < live.height(); ++y) {
    for (int x = 0; x < live.width(); ++x) {
      if (is_valid(live.vertices.at(x, y))) ++eq.valid;
      if (!icp_row_at(live, model, K, R, t, R_model_inv, t_model_inv, th, x, y, row)) continue;
      const Eigen::Matrix<double, 6, 1> a = row.a.cast<double>();
      const double w = row.weight;
      eq.AtA.selfadjointView<Eigen::Upper>().rankUpdate(a, w);
      eq.Atb += a * (w * static_cast<double>(row.r));
      eq.weight_sum += w;
      eq.residual_sq += static_cast<double>(row.r) * static_cast<double>(row.r);
      ++eq.inliers;
    }
  }
  eq.AtA = eq.AtA.selfadjointView<Eigen::Upper>();
  return eq;
}

}  // namespace

TrackResult track(const MapPyramid& frame, const MapPyramid& model, const Intrinsics& K,
                  const Pose& T_volume_from_model_cam, const Pose& T_volume_from_cam_guess, const IcpConfig& config) {
  IcpThresholds th;
  th.max_distance_sq = config.distance_threshold_m * config.distance_threshold_m;
  th.min_normal_cos = static_cast<float>(std::cos(config.angle_threshold_deg * kPi / 180.0));
  th.weight_by_depth = config.weight_by_depth_noise;
  const Pose T_model_cam_from_volume = T_volume_from_model_cam.inverse();

  TrackResult result;
  Pose T = T_volume_from_cam_guess;
  NormalEquations last;
  for (int level = MapPyramid::kLevels - 1; level >= 0; --level) {
    const Intrinsics K_level = K.scaled(std::pow(0.5f, static_cast<float>(level)));
    const int iterations = config.iterations_coarse_to_fine[MapPyramid::kLevels - 1 - level];
    for (int i = 0; i < iterations; ++i) {
      last = accumulate(frame.levels[level], model.levels[level], K_level, T, T_model_cam_from_volume, th);
      ++result.iterations;
      if (last.inliers < 6) {
        result.reason = "too few correspondences";
        return result;
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(last.AtA, Eigen::EigenvaluesOnly);
      if (eig.eigenvalues()(0) < kMinEigenPerInlier * last.weight_sum) {
        result.reason = "geometry does not constrain the pose";
        return result;
      }
      const Eigen::Matrix<double, 6, 1> x = last.AtA.ldlt().solve(last.Atb);
      if (!x.allFinite()) {
        result.reason = "solver failed";
        return result;
      }
      T = apply_increment(x, T);
      if (x.head<3>().norm() < config.converged_increment && x.tail<3>().norm() < config.converged_increment) break;
    }
  }
  // Judge the final pose by the residual it leaves at the finest level.
  last = accumulate(frame.levels[0], model.levels[0], K, T, T_model_cam_from_volume, th);
  result.T_volume_from_cam = T;
  result.inliers = last.inliers;
  result.valid_pixels = last.valid;
  result.residual_rms_m = last.inliers > 0 ? static_cast<float>(std::sqrt(last.residual_sq / last.inliers)) : 0.0f;

  // How far the camera moved since the last tracked frame, where the model was raycast from
  // (not how far ICP moved from the guess, which a velocity guess would make meaningless).
  const Pose motion = T_volume_from_model_cam.inverse() * T;
  const double rotation_deg = Eigen::AngleAxisd(motion.linear()).angle() * 180.0 / kPi;
  if (static_cast<float>(last.inliers) < config.min_inlier_fraction * static_cast<float>(last.valid) ||
      last.inliers < 6) {
    result.reason = "too few inliers";
  } else if (result.residual_rms_m > config.max_residual_m) {
    result.reason = "residual too large";
  } else if (motion.translation().norm() > config.max_translation_per_frame_m ||
             rotation_deg > config.max_rotation_per_frame_deg) {
    result.reason = "implausible jump";
  } else {
    result.state = TrackingState::ok;
  }
  return result;
}

}  // namespace sf::pipe
