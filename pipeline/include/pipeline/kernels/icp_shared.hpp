#pragma once
// Per-correspondence ICP kernel of the float reference (icp.cpp): finds the model point for one
// live pixel and forms its point-to-plane row, in metres and float. The fast tracker's
// icp_fast_row (pipeline/fixed/icp_fast.hpp) does the same operations in the same order; both
// trackers weigh rows with depth_noise_weight and step their pose with apply_increment.
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/types/intrinsics.hpp"
#include "pipeline/types/pose.hpp"

namespace sf::pipe {

struct IcpThresholds {
  float max_distance_sq = 0.0f;  // metres^2
  float min_normal_cos = 0.0f;
  bool weight_by_depth = true;
};

// Row of the linearised system for x = (rotation rx ry rz, translation tx ty tz):
// residual r = n_model . (v_model - v_live_volume), row a = [v_live_volume x n_model, n_model].
struct IcpRow {
  Eigen::Matrix<float, 6, 1> a;
  float r;
  float weight;  // inverse variance of the live depth, relative to a sample at 1 m
};

// Kinect v1 axial noise grows with the square of depth (Nguyen et al. 2012); weighting each
// row by the inverse variance keeps noisy far walls from outvoting near geometry.
inline float depth_noise_weight(float z_m) {
  constexpr float kSigmaAt1m = 0.0012f + 0.0019f * 0.36f;
  const float dz = z_m - 0.4f;
  const float sigma = 0.0012f + 0.0019f * dz * dz;
  return (kSigmaAt1m * kSigmaAt1m) / (sigma * sigma);
}

// R, t: current estimate volume_from_cam. R_model_inv, t_model_inv: model_cam_from_volume.
inline bool icp_row_at(const SurfaceMaps& live, const SurfaceMaps& model, const Intrinsics& K, const Eigen::Matrix3f& R,
                       const Eigen::Vector3f& t, const Eigen::Matrix3f& R_model_inv, const Eigen::Vector3f& t_model_inv,
                       const IcpThresholds& th, int x, int y, IcpRow& row) {
  const Eigen::Vector3f& v_cam = live.vertices.at(x, y);
  const Eigen::Vector3f& n_cam = live.normals.at(x, y);
  if (!is_valid(v_cam) || !is_valid(n_cam)) return false;
  const Eigen::Vector3f v = R * v_cam + t;
  const Eigen::Vector3f p_model_cam = R_model_inv * v + t_model_inv;
  if (!(p_model_cam.z() > 0.0f)) return false;
  const Eigen::Vector2f uv = K.project(p_model_cam);
  // Checked as floats first: a point near the camera plane projects far outside int range.
  if (!(uv.x() > -0.5f && uv.y() > -0.5f && uv.x() < static_cast<float>(model.width()) - 0.5f &&
        uv.y() < static_cast<float>(model.height()) - 0.5f))
    return false;
  const int u = static_cast<int>(std::lround(uv.x()));
  const int w = static_cast<int>(std::lround(uv.y()));
  const Eigen::Vector3f& v_model = model.vertices.at(u, w);
  const Eigen::Vector3f& n_model = model.normals.at(u, w);
  if (!is_valid(v_model) || !is_valid(n_model)) return false;
  if ((v_model - v).squaredNorm() > th.max_distance_sq) return false;
  if ((R * n_cam).dot(n_model) < th.min_normal_cos) return false;
  row.a.head<3>() = v.cross(n_model);
  row.a.tail<3>() = n_model;
  row.r = n_model.dot(v_model - v);
  row.weight = th.weight_by_depth ? depth_noise_weight(v_cam.z()) : 1.0f;
  return true;
}

// Applies the small motion x = (rotation, translation), expressed in the volume frame; both
// trackers (icp.cpp, fixed/icp_fast.cpp) step their estimate with it.
inline Pose apply_increment(const Eigen::Matrix<double, 6, 1>& x, const Pose& T) {
  const Eigen::Vector3d w = x.head<3>();
  const double angle = w.norm();
  Pose increment = Pose::Identity();
  if (angle > 0.0) increment.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  increment.translation() = x.tail<3>();
  Pose out = increment * T;
  // Keep the rotation orthonormal after many small updates.
  out.linear() = Eigen::Quaterniond(out.linear()).normalized().toRotationMatrix();
  return out;
}

}  // namespace sf::pipe
