// The fast tracker's driver (levels, solve, verdicts: the reference's rules), the scalar body
// and the path dispatch. No FMA contraction here: the float reference on x86 has none, and
// the SIMD bodies round exactly as this file does (see icp_fast.hpp).
#include "pipeline/fixed/icp_fast.hpp"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "fixed/icp_fast_paths.hpp"
#include "pipeline/kernels/icp_shared.hpp"
#include "pipeline/kernels/maps_shared.hpp"

namespace sf::pipe {
namespace {

// The reference's constants (icp.cpp), with the same meaning.
constexpr double kPi = 3.14159265358979323846;
constexpr double kMinEigenPerInlier = 1e-6;

// The 3-term sum as Eigen evaluates a 3-vector dot product or matrix row on x86.
inline float sum3(float p0, float p1, float p2) { return p0 + (p1 + p2); }

inline bool row_at(const IcpPoints& pts, int i, const IcpModelView& model, const IcpStep& s, IcpFastRow& row) {
  const float cx = pts.vx[i], cy = pts.vy[i], cz = pts.vz[i];
  const float* R = s.R;
  const float vx = sum3(R[0] * cx, R[1] * cy, R[2] * cz) + s.t[0];
  const float vy = sum3(R[3] * cx, R[4] * cy, R[5] * cz) + s.t[1];
  const float vz = sum3(R[6] * cx, R[7] * cy, R[8] * cz) + s.t[2];
  const float* M = s.Rm;
  const float qx = sum3(M[0] * vx, M[1] * vy, M[2] * vz) + s.tm[0];
  const float qy = sum3(M[3] * vx, M[4] * vy, M[5] * vz) + s.tm[1];
  const float qz = sum3(M[6] * vx, M[7] * vy, M[8] * vz) + s.tm[2];
  if (!(qz > 0.0f)) return false;
  const float u = qx * s.fx / qz + s.cx;
  const float v = qy * s.fy / qz + s.cy;
  if (!(u > -0.5f && v > -0.5f && u < s.u_limit && v < s.v_limit)) return false;
  const int ui = static_cast<int>(u + kRoundBias);
  const int vi = static_cast<int>(v + kRoundBias);
  const std::size_t idx =
      static_cast<std::size_t>(vi) * static_cast<std::size_t>(model.width) + static_cast<std::size_t>(ui);
  const Eigen::Vector3f& vm = model.vertices[idx];
  const Eigen::Vector3f& nm = model.normals[idx];
  if (std::isnan(vm.x()) || std::isnan(nm.x())) return false;
  const float dx = vm.x() - vx, dy = vm.y() - vy, dz = vm.z() - vz;
  if (sum3(dx * dx, dy * dy, dz * dz) > s.max_distance_sq) return false;
  const float nx = pts.nx[i], ny = pts.ny[i], nz = pts.nz[i];
  const float rx = sum3(R[0] * nx, R[1] * ny, R[2] * nz);
  const float ry = sum3(R[3] * nx, R[4] * ny, R[5] * nz);
  const float rz = sum3(R[6] * nx, R[7] * ny, R[8] * nz);
  if (sum3(rx * nm.x(), ry * nm.y(), rz * nm.z()) < s.min_normal_cos) return false;
  row.a[0] = vy * nm.z() - vz * nm.y();
  row.a[1] = vz * nm.x() - vx * nm.z();
  row.a[2] = vx * nm.y() - vy * nm.x();
  row.a[3] = nm.x();
  row.a[4] = nm.y();
  row.a[5] = nm.z();
  row.r = sum3(nm.x() * dx, nm.y() * dy, nm.z() * dz);
  row.w = pts.w[i];
  return true;
}

using ReduceFn = IcpSums (*)(const IcpPoints&, const IcpModelView&, const IcpStep&, bool);
using PackFn = int (*)(const SurfaceMaps&, bool, float* const[7], std::size_t&);

#if defined(__x86_64__) || defined(__i386__)
constexpr ReduceFn kReduceSse41 = icp_fast::reduce_sse41;
constexpr ReduceFn kReduceAvx2 = icp_fast::reduce_avx2;
constexpr ReduceFn kReduceNeon = nullptr;
constexpr PackFn kPackNeon = nullptr;
#elif defined(__aarch64__)
constexpr ReduceFn kReduceSse41 = nullptr;
constexpr ReduceFn kReduceAvx2 = nullptr;
constexpr ReduceFn kReduceNeon = icp_fast::reduce_neon;
constexpr PackFn kPackNeon = icp_fast::pack_neon;
#else
constexpr ReduceFn kReduceSse41 = nullptr;
constexpr ReduceFn kReduceAvx2 = nullptr;
constexpr ReduceFn kReduceNeon = nullptr;
constexpr PackFn kPackNeon = nullptr;
#endif

IcpSums reduce_all_scalar(const IcpPoints& points, const IcpModelView& model, const IcpStep& step,
                          bool normal_equations) {
  IcpSums total;
  icp_fast::reduce_scalar(points, 0, points.count, model, step, normal_equations, total);
  return total;
}

ReduceFn reduce_fn(SimdPath path) {
  ReduceFn fn = nullptr;
  switch (path) {
    case SimdPath::scalar: break;
    case SimdPath::sse41: fn = kReduceSse41; break;
    case SimdPath::avx2: fn = kReduceAvx2; break;
    case SimdPath::neon: fn = kReduceNeon; break;
  }
  return fn != nullptr && simd_path_available(path) ? fn : reduce_all_scalar;
}

IcpModelView model_view(const SurfaceMaps& maps) {
  return {maps.vertices.data(), maps.normals.data(), maps.width(), maps.height()};
}

}  // namespace

namespace icp_fast {

void flush(FloatSums& partial, IcpSums& total) {
  for (int k = 0; k < 21; ++k) total.AtA[k] += static_cast<double>(partial.AtA[k]);
  for (int k = 0; k < 6; ++k) total.Atb[k] += static_cast<double>(partial.Atb[k]);
  total.residual_sq += static_cast<double>(partial.residual_sq);
  total.weight_sum += static_cast<double>(partial.weight_sum);
  partial = FloatSums{};
}

void reduce_scalar(const IcpPoints& points, int begin, int end, const IcpModelView& model, const IcpStep& step,
                   bool normal_equations, IcpSums& total) {
  FloatSums partial{};
  int terms = 0;
  IcpFastRow row;
  for (int i = begin; i < end; ++i) {
    if (!row_at(points, i, model, step, row)) continue;
    ++total.inliers;
    partial.residual_sq += row.r * row.r;
    if (normal_equations) {
      float wa[6];
      for (int k = 0; k < 6; ++k) wa[k] = row.w * row.a[k];
      int k = 0;
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) partial.AtA[k++] += wa[r] * row.a[c];
      for (int r = 0; r < 6; ++r) partial.Atb[r] += wa[r] * row.r;
      partial.weight_sum += row.w;
    }
    if (++terms == kIcpFlushLength) {
      flush(partial, total);
      terms = 0;
    }
  }
  flush(partial, total);
}

int pack_scalar(const SurfaceMaps& live, std::size_t begin, std::size_t end, bool weight_by_depth, float* const out[7],
                std::size_t& n) {
  const Eigen::Vector3f* vertices = live.vertices.data();
  const Eigen::Vector3f* normals = live.normals.data();
  int valid = 0;
  for (std::size_t p = begin; p < end; ++p) {
    const Eigen::Vector3f& v = vertices[p];
    if (!is_valid(v)) continue;
    ++valid;
    const Eigen::Vector3f& nrm = normals[p];
    if (!is_valid(nrm)) continue;
    out[0][n] = v.x();
    out[1][n] = v.y();
    out[2][n] = v.z();
    out[3][n] = nrm.x();
    out[4][n] = nrm.y();
    out[5][n] = nrm.z();
    out[6][n] = weight_by_depth ? depth_noise_weight(v.z()) : 1.0f;
    ++n;
  }
  return valid;
}

}  // namespace icp_fast

bool icp_fast_row(const IcpPoints& points, int i, const IcpModelView& model, const IcpStep& step, IcpFastRow& row) {
  return row_at(points, i, model, step, row);
}

IcpSums icp_reduce_f32(SimdPath path, const IcpPoints& points, const IcpModelView& model, const IcpStep& step,
                       bool normal_equations) {
  return reduce_fn(path)(points, model, step, normal_equations);
}

IcpStep make_icp_step(const Pose& T_volume_from_cam, const Pose& T_model_cam_from_volume, const Intrinsics& K_level,
                      const IcpModelView& model, const IcpConfig& config) {
  IcpStep s;
  const Eigen::Matrix3f R = T_volume_from_cam.linear().cast<float>();
  const Eigen::Vector3f t = T_volume_from_cam.translation().cast<float>();
  const Eigen::Matrix3f Rm = T_model_cam_from_volume.linear().cast<float>();
  const Eigen::Vector3f tm = T_model_cam_from_volume.translation().cast<float>();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      s.R[3 * r + c] = R(r, c);
      s.Rm[3 * r + c] = Rm(r, c);
    }
    s.t[r] = t(r);
    s.tm[r] = tm(r);
  }
  s.fx = K_level.fx;
  s.fy = K_level.fy;
  s.cx = K_level.cx;
  s.cy = K_level.cy;
  s.u_limit = static_cast<float>(model.width) - 0.5f;
  s.v_limit = static_cast<float>(model.height) - 0.5f;
  s.max_distance_sq = config.distance_threshold_m * config.distance_threshold_m;
  s.min_normal_cos = static_cast<float>(std::cos(config.angle_threshold_deg * kPi / 180.0));
  return s;
}

void IcpFast::init(int width, int height) {
  std::size_t total = 0;
  for (std::size_t level = 0; level < MapPyramid::kLevels; ++level) {
    capacity_[level] = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    offset_[level] = total;
    total += 7 * capacity_[level];
    width /= 2;
    height /= 2;
  }
  scratch_.assign(total, 0.0f);
  points_ = {};
}

int IcpFast::pack_level(const SurfaceMaps& live, int level, bool weight_by_depth, SimdPath path) {
  const std::size_t cap = capacity_[static_cast<std::size_t>(level)];
  float* base = scratch_.data() + offset_[static_cast<std::size_t>(level)];
  float* out[7];
  for (std::size_t k = 0; k < 7; ++k) out[k] = base + k * cap;
  std::size_t n = 0;
  PackFn pack = nullptr;
  if (path == SimdPath::neon && simd_path_available(path)) pack = kPackNeon;
  const int valid = pack != nullptr ? pack(live, weight_by_depth, out, n)
                                    : icp_fast::pack_scalar(live, 0, live.vertices.size(), weight_by_depth, out, n);
  points_[static_cast<std::size_t>(level)] = {out[0], out[1], out[2], out[3],
                                              out[4], out[5], out[6], static_cast<int>(n)};
  return valid;
}

TrackResult IcpFast::track(const MapPyramid& frame, const MapPyramid& model, const Intrinsics& K,
                           const Pose& T_volume_from_model_cam, const Pose& T_volume_from_cam_guess,
                           const IcpConfig& config, SimdPath path) {
  TrackResult result;
  for (std::size_t level = 0; level < MapPyramid::kLevels; ++level) {
    if (frame.levels[level].vertices.size() > capacity_[level]) {
      result.reason = "IcpFast::init() was given a smaller image than the frame";
      return result;
    }
  }
  const ReduceFn reduce = reduce_fn(path);
  const Pose T_model_cam_from_volume = T_volume_from_model_cam.inverse();
  int valid_level0 = 0;
  for (int level = 0; level < MapPyramid::kLevels; ++level) {
    const int valid =
        pack_level(frame.levels[static_cast<std::size_t>(level)], level, config.weight_by_depth_noise, path);
    if (level == 0) valid_level0 = valid;
  }

  Pose T = T_volume_from_cam_guess;
  // The finest level's sums from an iteration whose increment was below converged_increment: the
  // pose it leaves differs by less than that, so these sums judge it and no further pass is made
  // (as KinectFusion and InfiniTAM judge by the last iteration's residuals).
  IcpSums converged_sums;
  bool converged_at_finest = false;
  for (int level = MapPyramid::kLevels - 1; level >= 0; --level) {
    const std::size_t l = static_cast<std::size_t>(level);
    const Intrinsics K_level = K.scaled(std::pow(0.5f, static_cast<float>(level)));
    const IcpModelView view = model_view(model.levels[l]);
    const int iterations = config.iterations_coarse_to_fine[MapPyramid::kLevels - 1 - l];
    for (int i = 0; i < iterations; ++i) {
      const IcpSums sums =
          reduce(points_[l], view, make_icp_step(T, T_model_cam_from_volume, K_level, view, config), true);
      ++result.iterations;
      if (sums.inliers < 6) {
        result.reason = "too few correspondences";
        return result;
      }
      Eigen::Matrix<double, 6, 6> AtA;
      int k = 0;
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) AtA(r, c) = AtA(c, r) = sums.AtA[k++];
      const Eigen::Map<const Eigen::Matrix<double, 6, 1>> Atb(sums.Atb);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(AtA, Eigen::EigenvaluesOnly);
      if (eig.eigenvalues()(0) < kMinEigenPerInlier * sums.weight_sum) {
        result.reason = "geometry does not constrain the pose";
        return result;
      }
      const Eigen::Matrix<double, 6, 1> x = AtA.ldlt().solve(Atb);
      if (!x.allFinite()) {
        result.reason = "solver failed";
        return result;
      }
      T = apply_increment(x, T);
      if (x.head<3>().norm() < config.converged_increment && x.tail<3>().norm() < config.converged_increment) {
        if (level == 0) {
          converged_sums = sums;
          converged_at_finest = true;
        }
        break;
      }
    }
  }
  // Judge the final pose by the residual it leaves at the finest level: the converged
  // iteration's (at a pose less than converged_increment from it), or one more pass.
  const IcpModelView view0 = model_view(model.levels[0]);
  const IcpSums last = converged_at_finest ? converged_sums
                                           : reduce(points_[0], view0,
                                                    make_icp_step(T, T_model_cam_from_volume, K, view0, config), false);
  result.T_volume_from_cam = T;
  result.inliers = last.inliers;
  result.valid_pixels = valid_level0;
  result.residual_rms_m = last.inliers > 0 ? static_cast<float>(std::sqrt(last.residual_sq / last.inliers)) : 0.0f;

  const Pose motion = T_volume_from_model_cam.inverse() * T;
  const double rotation_deg = Eigen::AngleAxisd(motion.linear()).angle() * 180.0 / kPi;
  if (static_cast<float>(last.inliers) < config.min_inlier_fraction * static_cast<float>(valid_level0) ||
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
