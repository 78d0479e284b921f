// The fast tracker (pipeline/fixed/icp_fast.hpp) against the float reference track() and each
// SIMD path against the scalar one.
#include <dlfcn.h>
#include <png.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "analytic_scene.hpp"
#include "pipeline/fixed/icp_fast.hpp"
#include "pipeline/icp.hpp"
#include "pipeline/kernels/icp_shared.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/pyramid.hpp"

namespace sf::pipe {
namespace {

using testing::CornerScene;

constexpr SimdPath kSimdPaths[] = {SimdPath::sse41, SimdPath::avx2, SimdPath::neon};

double rotation_error_deg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd((a.inverse() * b).linear()).angle() * 180.0 / M_PI;
}

void live_maps_from_depth(const Image<float>& depth, const Intrinsics& K, MapPyramid& live) {
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(K.width, K.height));
  ASSERT_TRUE(build_pyramid(depth.view(), 0.03f, pyramid));
  live.init(K.width, K.height);
  for (int level = 0; level < MapPyramid::kLevels; ++level) {
    compute_vertex_map(pyramid.levels[level].view(), level_intrinsics(K, level), live.levels[level].vertices.view());
    compute_normal_map(live.levels[level].vertices.view(), live.levels[level].normals.view());
  }
}

// The model as a raycast would give it: a view's live maps moved into the volume.
void model_maps_from_live(const MapPyramid& live, const Pose& T_volume_from_cam, MapPyramid& model) {
  const SurfaceMaps& fine = live.levels[0];
  model.init(fine.width(), fine.height());
  const Eigen::Matrix3f R = T_volume_from_cam.linear().cast<float>();
  const Eigen::Vector3f t = T_volume_from_cam.translation().cast<float>();
  for (int y = 0; y < fine.height(); ++y)
    for (int x = 0; x < fine.width(); ++x) {
      const Eigen::Vector3f& v = fine.vertices.at(x, y);
      const Eigen::Vector3f& n = fine.normals.at(x, y);
      const bool ok = is_valid(v) && is_valid(n);
      model.levels[0].vertices.at(x, y) = ok ? Eigen::Vector3f(R * v + t) : invalid_point();
      model.levels[0].normals.at(x, y) = ok ? Eigen::Vector3f(R * n) : invalid_point();
    }
  for (int level = 1; level < MapPyramid::kLevels; ++level)
    downsample_maps(model.levels[level - 1], model.levels[level]);
}

struct SceneMaps {
  CornerScene scene;
  Intrinsics K = testing::test_intrinsics(160, 120);
  MapPyramid live, model;

  void render(const Pose& T_scene_from_cam, MapPyramid& out) {
    Image<float> depth;
    scene.render(T_scene_from_cam, K, depth);
    live_maps_from_depth(depth, K, out);
  }
  void make(const Pose& T_ref, const Pose& T_live) {
    MapPyramid ref;
    render(T_ref, ref);
    model_maps_from_live(ref, T_ref, model);
    render(T_live, live);
  }
};

// Both trackers on the same input; the fast one on every path this CPU has. Returns the
// reference's result.
TrackResult expect_parity(const MapPyramid& live, const MapPyramid& model, const Intrinsics& K, const Pose& T_model,
                          const Pose& guess, const IcpConfig& config, double max_translation_m,
                          double max_rotation_deg) {
  const TrackResult ref = track(live, model, K, T_model, guess, config);
  IcpFast fast;
  fast.init(live.levels[0].width(), live.levels[0].height());
  for (SimdPath path : {SimdPath::scalar, SimdPath::sse41, SimdPath::avx2, SimdPath::neon}) {
    if (!simd_path_available(path)) continue;
    SCOPED_TRACE(to_string(path));
    const TrackResult r = fast.track(live, model, K, T_model, guess, config, path);
    EXPECT_EQ(r.state, ref.state) << r.reason << " / " << ref.reason;
    EXPECT_STREQ(r.reason, ref.reason);
    EXPECT_EQ(r.valid_pixels, ref.valid_pixels);
    if (ref.state != TrackingState::ok) continue;
    EXPECT_EQ(r.iterations, ref.iterations);
    EXPECT_LT((r.T_volume_from_cam.translation() - ref.T_volume_from_cam.translation()).norm(), max_translation_m);
    EXPECT_LT(rotation_error_deg(r.T_volume_from_cam, ref.T_volume_from_cam), max_rotation_deg);
    EXPECT_NEAR(r.inliers, ref.inliers, 1 + ref.inliers / 1000);
    // A few inliers more or less (a point on the threshold, where the reference's own rounding
    // differs: FMA contraction on aarch64) move the RMS by up to ~0.3%.
    EXPECT_NEAR(r.residual_rms_m, ref.residual_rms_m, 1e-6f + 1e-2f * ref.residual_rms_m);
  }
  return ref;
}

// --- rounding and the per-correspondence kernel -----------------------------------------------

TEST(FixedIcp, RoundBiasRoundsLikeLroundOverTheImage) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> any(-0.49999997f, 700.0f);
  auto check = [](float x) {
    ASSERT_EQ(static_cast<long>(static_cast<int>(x + kRoundBias)), std::lround(x)) << "x = " << x;
  };
  for (int k = 0; k <= 1400; ++k) {  // every half and whole number, and the floats around them
    float x = 0.5f * static_cast<float>(k);
    float below = x, above = x;
    for (int step = 0; step < 4; ++step) {
      check(below);
      check(above);
      below = std::nextafter(below, -1.0f);
      above = std::nextafter(above, 1e9f);
    }
  }
  check(std::nextafter(-0.5f, 0.0f));
  for (int k = 0; k < 200000; ++k) check(any(rng));
}

TEST(FixedIcp, RowsEqualTheFloatReferenceBitForBit) {
#if !(defined(__x86_64__) || defined(__i386__))
  GTEST_SKIP() << "the float reference is compiled with FMA contraction on this target, so it rounds differently";
#endif
  SceneMaps s;
  const Pose T_ref = testing::small_motion(4.0, {0.2, 1.0, 0.1}, {0.03, -0.02, 0.01});
  s.make(T_ref, T_ref * testing::small_motion(2.0, {1, 0.3, 0}, {0.01, 0.02, -0.01}));
  const IcpConfig config;
  const Pose T_model_cam_from_volume = T_ref.inverse();
  const Pose T = T_ref * testing::small_motion(1.0, {0, 1, 0}, {0.005, 0, 0});
  for (int level = 0; level < MapPyramid::kLevels; ++level) {
    const SurfaceMaps& live = s.live.levels[level];
    const SurfaceMaps& model = s.model.levels[level];
    const Intrinsics K = s.K.scaled(std::pow(0.5f, static_cast<float>(level)));
    IcpThresholds th;
    th.max_distance_sq = config.distance_threshold_m * config.distance_threshold_m;
    th.min_normal_cos = static_cast<float>(std::cos(config.angle_threshold_deg * M_PI / 180.0));
    const IcpModelView view{model.vertices.data(), model.normals.data(), model.width(), model.height()};
    const IcpStep step = make_icp_step(T, T_model_cam_from_volume, K, view, config);
    EXPECT_EQ(step.max_distance_sq, th.max_distance_sq);
    EXPECT_EQ(step.min_normal_cos, th.min_normal_cos);
    int accepted = 0;
    for (int y = 0; y < live.height(); ++y)
      for (int x = 0; x < live.width(); ++x) {
        const Eigen::Vector3f& v = live.vertices.at(x, y);
        const Eigen::Vector3f& n = live.normals.at(x, y);
        if (!is_valid(v) || !is_valid(n)) continue;
        const float w = depth_noise_weight(v.z());
        const IcpPoints one{&v.x(), &v.y(), &v.z(), &n.x(), &n.y(), &n.z(), &w, 1};
        IcpRow expected;
        IcpFastRow got;
        const bool ref_ok = icp_row_at(live, model, K, T.linear().cast<float>(), T.translation().cast<float>(),
                                       T_model_cam_from_volume.linear().cast<float>(),
                                       T_model_cam_from_volume.translation().cast<float>(), th, x, y, expected);
        ASSERT_EQ(icp_fast_row(one, 0, view, step, got), ref_ok) << "level " << level << " pixel " << x << "," << y;
        if (!ref_ok) continue;
        ++accepted;
        for (int k = 0; k < 6; ++k) ASSERT_EQ(got.a[k], expected.a(k)) << "a" << k << " at " << x << "," << y;
        ASSERT_EQ(got.r, expected.r);
        ASSERT_EQ(got.w, expected.weight);
      }
    EXPECT_GT(accepted, live.width() * live.height() / 4) << "level " << level;
  }
}

// --- reduction: every path against the scalar one ---------------------------------------------

// A hand-made model and points near every threshold: distances and normal angles a few ulps
// either side, projections on the image border and on pixel halves, points at 10 m and behind
// the camera, NaN model pixels. Point i is made from model pixel (i mod pixels).
struct EdgeCases {
  static constexpr int kWidth = 24, kHeight = 16;
  std::vector<Eigen::Vector3f> vertices, normals;
  std::vector<float> vx, vy, vz, nx, ny, nz, w;
  IcpStep step;

  explicit EdgeCases(int count, unsigned seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    std::uniform_int_distribution<int> kind(0, 9);
    step.R[0] = step.R[4] = step.R[8] = 1.0f;
    step.Rm[0] = step.Rm[4] = step.Rm[8] = 1.0f;
    step.fx = step.fy = 20.0f;
    step.cx = 0.5f * kWidth - 0.5f;
    step.cy = 0.5f * kHeight - 0.5f;
    step.u_limit = kWidth - 0.5f;
    step.v_limit = kHeight - 0.5f;
    step.max_distance_sq = 0.1f * 0.1f;
    step.min_normal_cos = static_cast<float>(std::cos(20.0 * M_PI / 180.0));
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        const float z = (x + y) % 5 == 0 ? 10.0f : 1.0f + 0.1f * static_cast<float>(x % 7);
        vertices.emplace_back((static_cast<float>(x) - step.cx) * z / step.fx,
                              (static_cast<float>(y) - step.cy) * z / step.fy, z);
        normals.push_back(Eigen::Vector3f(0.3f * unit(rng), 0.3f * unit(rng), -1.0f).normalized());
        if ((x * 7 + y * 3) % 11 == 0) vertices.back().x() = std::numeric_limits<float>::quiet_NaN();
        if ((x * 5 + y) % 13 == 0 && x + 1 < kWidth) normals.back().x() = std::numeric_limits<float>::quiet_NaN();
      }
    for (int i = 0; i < count; ++i) {
      const int p = i % (kWidth * kHeight);
      Eigen::Vector3f m = vertices[static_cast<std::size_t>(p)];
      if (std::isnan(m.x())) m.x() = 0.0f;
      Eigen::Vector3f n = normals[static_cast<std::size_t>(p)];
      if (std::isnan(n.x())) n = Eigen::Vector3f(0, 0, -1);
      Eigen::Vector3f v = m;
      const Eigen::Vector3f side = n.unitOrthogonal();
      switch (kind(rng)) {
        case 0:  // at the distance threshold, a few ulps either side
          v = m + side * std::nextafter(0.1f, unit(rng) > 0 ? 1.0f : 0.0f);
          break;
        case 1: {  // normal at the angle threshold
          const float angle = static_cast<float>(20.0 * M_PI / 180.0) * (1.0f + 1e-6f * unit(rng));
          n = (n * std::cos(angle) + side * std::sin(angle)).normalized();
          break;
        }
        case 2:  // projects on a pixel half (rounding ties)
          v = Eigen::Vector3f((std::round(unit(rng) * 10.0f) + 0.5f) * m.z() / step.fx, m.y(), m.z());
          break;
        case 3:  // on the image border, or on the map's last pixel
          if (unit(rng) > 0) {
            v = Eigen::Vector3f((-0.5f - step.cx + 1e-6f * unit(rng)) * m.z() / step.fx, m.y(), m.z());
          } else {
            v = vertices.back();
            if (std::isnan(v.x())) v.x() = (kWidth - 1 - step.cx) * v.z() / step.fx;
          }
          break;
        case 4:  // behind the camera or on its plane
          v.z() = unit(rng) > 0 ? 0.0f : -1.0f;
          break;
        default:  // near the model point
          v = m + 0.02f * Eigen::Vector3f(unit(rng), unit(rng), unit(rng));
      }
      vx.push_back(v.x());
      vy.push_back(v.y());
      vz.push_back(v.z());
      nx.push_back(n.x());
      ny.push_back(n.y());
      nz.push_back(n.z());
      w.push_back(depth_noise_weight(std::abs(v.z())));
    }
  }
  IcpPoints points(int count) const {
    return {vx.data(), vy.data(), vz.data(), nx.data(), ny.data(), nz.data(), w.data(), count};
  }
  IcpModelView model() const { return {vertices.data(), normals.data(), kWidth, kHeight}; }
};

// The rows' sums in double, and the sums of their absolute values (the error scale).
struct DoubleSums {
  IcpSums sums, magnitude;
};

DoubleSums double_sums(const IcpPoints& points, const IcpModelView& model, const IcpStep& step) {
  DoubleSums out;
  IcpFastRow row;
  for (int i = 0; i < points.count; ++i) {
    if (!icp_fast_row(points, i, model, step, row)) continue;
    ++out.sums.inliers;
    int k = 0;
    for (int r = 0; r < 6; ++r) {
      for (int c = r; c < 6; ++c, ++k) {
        const double term = double{row.w} * row.a[r] * row.a[c];
        out.sums.AtA[k] += term;
        out.magnitude.AtA[k] += std::abs(term);
      }
      const double term = double{row.w} * row.a[r] * row.r;
      out.sums.Atb[r] += term;
      out.magnitude.Atb[r] += std::abs(term);
    }
    out.sums.residual_sq += double{row.r} * row.r;
    out.magnitude.residual_sq += double{row.r} * row.r;
    out.sums.weight_sum += row.w;
    out.magnitude.weight_sum += row.w;
  }
  return out;
}

// A float partial of n terms is within (n + 2) u of the sum of the magnitudes (u = 2^-24):
// n - 1 additions and two roundings in the product.
void expect_bounded(const IcpSums& got, const DoubleSums& want, const char* what) {
  const double bound = (kIcpFlushLength + 2) * std::ldexp(1.0, -24);
  for (int k = 0; k < 21; ++k)
    EXPECT_LE(std::abs(got.AtA[k] - want.sums.AtA[k]), bound * want.magnitude.AtA[k] + 1e-30) << what << " AtA" << k;
  for (int k = 0; k < 6; ++k)
    EXPECT_LE(std::abs(got.Atb[k] - want.sums.Atb[k]), bound * want.magnitude.Atb[k] + 1e-30) << what << " Atb" << k;
  EXPECT_LE(std::abs(got.residual_sq - want.sums.residual_sq), bound * want.magnitude.residual_sq + 1e-30) << what;
  EXPECT_LE(std::abs(got.weight_sum - want.sums.weight_sum), bound * want.magnitude.weight_sum + 1e-30) << what;
}

TEST(FixedIcp, EdgeCasesHitEveryVerdict) {
  // The edge-case generator must actually produce accepted and rejected points of each kind.
  const EdgeCases cases(4000);
  const IcpPoints points = cases.points(4000);
  const DoubleSums d = double_sums(points, cases.model(), cases.step);
  EXPECT_GT(d.sums.inliers, 1000);
  EXPECT_LT(d.sums.inliers, 3500);
}

TEST(FixedIcp, EveryPathFindsTheSameInliersAndBoundedSumsAtVectorWidths) {
  const EdgeCases cases(4096 + 64);
  int ran = 0;
  for (SimdPath path : kSimdPaths) {
    if (!simd_path_available(path)) continue;
    ++ran;
    const int width = path == SimdPath::avx2 ? 8 : 4;
    for (int n : {width - 1, width, width + 1, 2 * width - 1, 2 * width + 1, kIcpFlushLength * width - 1,
                  kIcpFlushLength * width, kIcpFlushLength * width + 1, 4096 + 63}) {
      SCOPED_TRACE(std::string(to_string(path)) + " n=" + std::to_string(n));
      const IcpPoints points = cases.points(n);
      const IcpSums scalar = icp_reduce_f32(SimdPath::scalar, points, cases.model(), cases.step);
      const IcpSums simd = icp_reduce_f32(path, points, cases.model(), cases.step);
      const DoubleSums exact = double_sums(points, cases.model(), cases.step);
      EXPECT_EQ(simd.inliers, scalar.inliers);
      EXPECT_EQ(simd.inliers, exact.sums.inliers);
      expect_bounded(scalar, exact, "scalar");
      expect_bounded(simd, exact, to_string(path));
      const IcpSums counts = icp_reduce_f32(path, points, cases.model(), cases.step, false);
      EXPECT_EQ(counts.inliers, scalar.inliers);
      EXPECT_LE(std::abs(counts.residual_sq - exact.sums.residual_sq),
                (kIcpFlushLength + 2) * std::ldexp(1.0, -24) * exact.sums.residual_sq + 1e-30);
    }
  }
  if (ran == 0) GTEST_SKIP() << "no SIMD path on this CPU (" << to_string(best_simd_path(false)) << ")";
}

TEST(FixedIcp, SaturatingInputsGiveTheSameVerdictOnEveryPath) {
  // Points at 10 m whose model points are 1e3 m away, huge and tiny weights, normals of length 1
  // at exactly the angle threshold: nothing may overflow or differ between paths.
  EdgeCases cases(257, 9);
  for (std::size_t i = 0; i < cases.vx.size(); ++i) {
    if (i % 3 == 0) cases.vz[i] = 10.0f;
    if (i % 5 == 0) cases.w[i] = depth_noise_weight(0.4f);
    if (i % 7 == 0) cases.w[i] = depth_noise_weight(10.0f);
  }
  for (auto& v : cases.vertices)
    if (v.z() == 10.0f) v *= 100.0f;
  const IcpPoints points = cases.points(257);
  const IcpSums scalar = icp_reduce_f32(SimdPath::scalar, points, cases.model(), cases.step);
  const DoubleSums exact = double_sums(points, cases.model(), cases.step);
  EXPECT_EQ(scalar.inliers, exact.sums.inliers);
  expect_bounded(scalar, exact, "scalar");
  for (SimdPath path : kSimdPaths) {
    if (!simd_path_available(path)) continue;
    const IcpSums simd = icp_reduce_f32(path, points, cases.model(), cases.step);
    EXPECT_EQ(simd.inliers, scalar.inliers) << to_string(path);
    expect_bounded(simd, exact, to_string(path));
  }
}

TEST(FixedIcp, AnUnavailablePathRunsTheScalarBody) {
  const EdgeCases cases(100);
  const IcpPoints points = cases.points(100);
  const IcpSums scalar = icp_reduce_f32(SimdPath::scalar, points, cases.model(), cases.step);
  for (SimdPath path : kSimdPaths) {
    if (simd_path_available(path)) continue;
    const IcpSums other = icp_reduce_f32(path, points, cases.model(), cases.step);
    EXPECT_EQ(other.inliers, scalar.inliers);
    for (int k = 0; k < 21; ++k) EXPECT_EQ(other.AtA[k], scalar.AtA[k]) << to_string(path);
  }
}

// --- accuracy of the accumulation: float partials against integers ---------------------------

// Solves the 6x6 system of sums.
Eigen::Matrix<double, 6, 1> solve(const IcpSums& s) {
  Eigen::Matrix<double, 6, 6> A;
  int k = 0;
  for (int r = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c) A(r, c) = A(c, r) = s.AtA[k++];
  return A.ldlt().solve(Eigen::Map<const Eigen::Matrix<double, 6, 1>>(s.Atb));
}

TEST(FixedIcp, FloatPartialsSolveAsDoubleDoesAndIntegersDoNot) {
  SceneMaps s;
  const Pose T_ref = Pose::Identity();
  s.K = testing::test_intrinsics(320, 240);
  s.make(T_ref, testing::small_motion(1.5, {0.3, 1.0, 0.2}, {0.02, -0.01, 0.015}));
  IcpFast fast;
  fast.init(s.K.width, s.K.height);
  (void)fast.track(s.live, s.model, s.K, T_ref, T_ref, IcpConfig{}, SimdPath::scalar);  // packs the points
  const IcpPoints& points = fast.points(0);
  const IcpModelView view{s.model.levels[0].vertices.data(), s.model.levels[0].normals.data(), s.K.width, s.K.height};
  const IcpStep step = make_icp_step(T_ref, T_ref.inverse(), s.K, view, IcpConfig{});
  const Eigen::Matrix<double, 6, 1> x_double = solve(double_sums(points, view, step).sums);

  // Integer accumulation as a fixed-point engine would do it: a in Q4.11 (|a| < 16), r in
  // Q0.15 of 0.1 m, w in Q2.13, products in int64.
  IcpSums q;
  IcpFastRow row;
  auto quant = [](double x, double scale) { return static_cast<std::int64_t>(std::lround(x * scale)); };
  std::int64_t AtA[21] = {}, Atb[6] = {};
  for (int i = 0; i < points.count; ++i) {
    if (!icp_fast_row(points, i, view, step, row)) continue;
    std::int64_t a[6];
    for (int k = 0; k < 6; ++k) a[k] = quant(row.a[k], 2048.0);
    const std::int64_t r = quant(row.r / 0.1, 32768.0), w = quant(row.w, 8192.0);
    int k = 0;
    for (int rr = 0; rr < 6; ++rr) {
      for (int c = rr; c < 6; ++c) AtA[k++] += w * a[rr] * a[c];
      Atb[rr] += w * a[rr] * r;
    }
  }
  for (int k = 0; k < 21; ++k) q.AtA[k] = static_cast<double>(AtA[k]) / (8192.0 * 2048.0 * 2048.0);
  for (int k = 0; k < 6; ++k) q.Atb[k] = static_cast<double>(Atb[k]) * 0.1 / (8192.0 * 2048.0 * 32768.0);
  const double error_int = (solve(q) - x_double).norm();

  double worst_float = 0.0;
  for (SimdPath path : {SimdPath::scalar, SimdPath::sse41, SimdPath::avx2, SimdPath::neon}) {
    if (!simd_path_available(path)) continue;
    const double e = (solve(icp_reduce_f32(path, points, view, step)) - x_double).norm();
    worst_float = std::max(worst_float, e);
  }
  RecordProperty("increment_error_float", std::to_string(worst_float));
  RecordProperty("increment_error_int", std::to_string(error_int));
  std::printf("increment error vs double: float partials %.3g, Q-format integers %.3g (|x| = %.3g)\n", worst_float,
              error_int, x_double.norm());
  EXPECT_LT(worst_float, 1e-7 * x_double.norm() + 1e-12);
  EXPECT_GT(error_int, 10.0 * worst_float);
}

// --- track(): the fast tracker against the float reference ----------------------------------

TEST(FixedIcp, TracksAnalyticMotionsLikeTheFloatReference) {
  const Pose T_ref = testing::small_motion(10.0, {0, 1, 0}, {0.1, 0.0, 0.05});
  const Pose motions[] = {
      testing::small_motion(2.0, {0.3, 1.0, 0.2}, {0.02, -0.01, 0.015}),
      testing::small_motion(0.5, {1, 0, 0}, {0.0, 0.01, 0.0}),
      testing::small_motion(4.0, {0.1, 0.2, 1.0}, {-0.03, 0.02, 0.02}),
  };
  for (const Pose& motion : motions) {
    SceneMaps s;
    s.make(T_ref, T_ref * motion);
    expect_parity(s.live, s.model, s.K, T_ref, T_ref, IcpConfig{}, 1e-4, 0.01);
    IcpConfig unweighted;
    unweighted.weight_by_depth_noise = false;
    expect_parity(s.live, s.model, s.K, T_ref, T_ref, unweighted, 1e-4, 0.01);
  }
}

TEST(FixedIcp, IsLostForTheSameReasonsAsTheFloatReference) {
  {  // a far wall only: nothing matches
    SceneMaps s;
    MapPyramid ref;
    s.render(Pose::Identity(), ref);
    model_maps_from_live(ref, Pose::Identity(), s.model);
    Image<float> depth(s.K.width, s.K.height, 3.5f);
    live_maps_from_depth(depth, s.K, s.live);
    expect_parity(s.live, s.model, s.K, Pose::Identity(), Pose::Identity(), IcpConfig{}, 1e-4, 0.01);
  }
  {  // a single plane: degenerate
    SceneMaps s;
    s.scene.ball_radius = 0.0;
    s.scene.planes[1] = s.scene.planes[0];
    s.scene.planes[2] = s.scene.planes[0];
    s.make(Pose::Identity(), testing::small_motion(0.5, {0, 1, 0}, {0.01, 0, 0}));
    const TrackResult ref =
        expect_parity(s.live, s.model, s.K, Pose::Identity(), Pose::Identity(), IcpConfig{}, 1e-4, 0.01);
    EXPECT_EQ(ref.state, TrackingState::lost);
  }
  {  // an implausible jump and a strict residual
    SceneMaps s;
    s.make(Pose::Identity(), testing::small_motion(2.0, {0, 1, 0}, {0.04, 0, 0}));
    IcpConfig jumpy;
    jumpy.max_translation_per_frame_m = 0.01f;
    expect_parity(s.live, s.model, s.K, Pose::Identity(), Pose::Identity(), jumpy, 1e-4, 0.01);
    IcpConfig strict;
    strict.max_residual_m = 1e-9f;
    expect_parity(s.live, s.model, s.K, Pose::Identity(), Pose::Identity(), strict, 1e-4, 0.01);
  }
}

TEST(FixedIcp, RefusesAFrameLargerThanItsScratch) {
  SceneMaps s;
  s.make(Pose::Identity(), Pose::Identity());
  IcpFast fast;
  fast.init(s.K.width / 2, s.K.height / 2);
  const TrackResult r =
      fast.track(s.live, s.model, s.K, Pose::Identity(), Pose::Identity(), IcpConfig{}, SimdPath::scalar);
  EXPECT_EQ(r.state, TrackingState::lost);
  EXPECT_NE(std::string(r.reason).find("init"), std::string::npos);
}

// Packing the live points (NEON has a body of its own): every path packs the same valid
// vertices with valid normals, in raster order, with the same weights, bit for bit, and counts
// the same valid vertices; at pixel counts around the vector width, with holes in vertices and
// in normals alone, all valid and all holes.
TEST(FixedIcp, EveryPathPacksTheSameLivePoints) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f), depth(0.3f, 12.0f), chance(0.0f, 1.0f);
  int compared = 0;
  for (int width : {3, 4, 5, 7, 8, 9, 31, 33}) {
    for (float hole_rate : {0.0f, 0.15f, 1.0f}) {
      const int height = 6;
      MapPyramid live;
      live.init(width, height);
      for (SurfaceMaps& maps : live.levels)
        for (std::size_t p = 0; p < maps.vertices.size(); ++p) {
          const float z = depth(rng);
          maps.vertices.data()[p] =
              chance(rng) < hole_rate ? invalid_point() : Eigen::Vector3f(z * unit(rng), z * unit(rng), z);
          maps.normals.data()[p] =
              chance(rng) < hole_rate ? invalid_point() : Eigen::Vector3f(unit(rng), unit(rng), -1.0f).normalized();
        }
      for (bool weight_by_depth : {true, false}) {
        IcpConfig config;
        config.weight_by_depth_noise = weight_by_depth;
        IcpFast scalar, simd;
        scalar.init(width, height);
        simd.init(width, height);
        const TrackResult want = scalar.track(live, live, testing::test_intrinsics(width, height), Pose::Identity(),
                                              Pose::Identity(), config, SimdPath::scalar);
        for (SimdPath path : kSimdPaths) {
          if (!simd_path_available(path)) continue;
          SCOPED_TRACE(std::string(to_string(path)) + " width " + std::to_string(width) + " holes " +
                       std::to_string(hole_rate) + (weight_by_depth ? " weighted" : ""));
          const TrackResult got = simd.track(live, live, testing::test_intrinsics(width, height), Pose::Identity(),
                                             Pose::Identity(), config, path);
          EXPECT_EQ(got.valid_pixels, want.valid_pixels);
          for (int level = 0; level < MapPyramid::kLevels; ++level) {
            const IcpPoints& a = simd.points(level);
            const IcpPoints& b = scalar.points(level);
            ASSERT_EQ(a.count, b.count) << "level " << level;
            const float* columns_a[7] = {a.vx, a.vy, a.vz, a.nx, a.ny, a.nz, a.w};
            const float* columns_b[7] = {b.vx, b.vy, b.vz, b.nx, b.ny, b.nz, b.w};
            for (int c = 0; c < 7; ++c)
              for (int i = 0; i < a.count; ++i)
                ASSERT_EQ(columns_a[c][i], columns_b[c][i]) << "level " << level << " column " << c << " point " << i;
            compared += a.count;
          }
        }
      }
    }
  }
  if (compared == 0) GTEST_SKIP() << "no SIMD path on this CPU";
  EXPECT_GT(compared, 1000);
}

// --- downsample_maps_f32 ----------------------------------------------------------------------

bool near_float(float a, float b, float tolerance) {
  return (std::isnan(a) && std::isnan(b)) || std::abs(a - b) <= tolerance;
}

// Counts the coarse entries where got and want differ by more than tolerance (0: at all; NaN
// matches NaN).
int count_differences(const SurfaceMaps& got, const SurfaceMaps& want, float tolerance = 0.0f) {
  int differ = 0;
  for (std::size_t p = 0; p < want.vertices.size(); ++p)
    for (int k = 0; k < 3; ++k)
      if (!near_float(got.vertices.data()[p](k), want.vertices.data()[p](k), tolerance) ||
          !near_float(got.normals.data()[p](k), want.normals.data()[p](k), tolerance)) {
        ++differ;
        break;
      }
  return differ;
}

// The reference rounds like this file on x86; on aarch64 it is compiled with FMA contraction
// (its normal's length, its spread test), so it is held to 1e-6 there, and a tap right at the
// spread may go the other way.
#if defined(__x86_64__) || defined(__i386__)
constexpr float kReferenceTolerance = 0.0f;
#else
constexpr float kReferenceTolerance = 1e-6f;
#endif

// Fine maps of width 2 * coarse_width with holes, depth edges at and around the 5 cm spread,
// and normals that cancel.
SurfaceMaps edge_fine_maps(int coarse_width, int coarse_height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::uniform_int_distribution<int> kind(0, 7);
  SurfaceMaps fine;
  fine.init(2 * coarse_width, 2 * coarse_height);
  for (int y = 0; y < fine.height(); ++y)
    for (int x = 0; x < fine.width(); ++x) {
      Eigen::Vector3f v(0.01f * static_cast<float>(x), 0.01f * static_cast<float>(y), 7.5f + 0.01f * unit(rng));
      Eigen::Vector3f n = Eigen::Vector3f(0.2f * unit(rng), 0.2f * unit(rng), -1.0f).normalized();
      switch (kind(rng)) {
        case 0: v.x() = std::numeric_limits<float>::quiet_NaN(); break;
        case 1: n.x() = std::numeric_limits<float>::quiet_NaN(); break;
        case 2: v.z() += std::nextafter(0.05f, unit(rng) > 0 ? 1.0f : 0.0f); break;  // at the spread
        case 3: v.z() += 0.3f; break;                                                // a depth edge
        case 4: n = (x % 2 == 0 ? 1.0f : -1.0f) * Eigen::Vector3f(0, 0, 1); break;   // normals cancel
        default: break;
      }
      if ((x / 2 + y / 2) % 5 == 0) v.x() = std::numeric_limits<float>::quiet_NaN();  // a blank block
      fine.vertices.at(x, y) = v;
      fine.normals.at(x, y) = n;
    }
  return fine;
}

TEST(FixedIcp, DownsampleEqualsTheReferenceBitForBitAtVectorWidths) {
  for (int coarse_width : {1, 3, 4, 5, 7, 8, 9, 160}) {
    SCOPED_TRACE("coarse width " + std::to_string(coarse_width));
    const SurfaceMaps fine = edge_fine_maps(coarse_width, 6, static_cast<unsigned>(coarse_width));
    SurfaceMaps want, scalar;
    want.init(coarse_width, 6);
    scalar.init(coarse_width, 6);
    downsample_maps(fine, want);
    downsample_maps_f32(fine, scalar, SimdPath::scalar);
    EXPECT_LE(count_differences(scalar, want, kReferenceTolerance), kReferenceTolerance > 0 ? coarse_width + 1 : 0);
    int invalid = 0;
    for (std::size_t p = 0; p < scalar.vertices.size(); ++p) invalid += is_valid(scalar.vertices.data()[p]) ? 0 : 1;
    if (coarse_width >= 8) {
      EXPECT_GT(invalid, 0);
    }
    for (SimdPath path : kSimdPaths) {
      if (!simd_path_available(path)) continue;
      SurfaceMaps simd;
      simd.init(coarse_width, 6);
      downsample_maps_f32(fine, simd, path);
      EXPECT_EQ(count_differences(simd, scalar), 0) << to_string(path);
    }
  }
}

TEST(FixedIcp, DownsampleEqualsTheReferenceOnAnAnalyticModel) {
  SceneMaps s;
  s.K = testing::test_intrinsics(320, 240);
  s.make(Pose::Identity(), Pose::Identity());
  for (int level = 1; level < MapPyramid::kLevels; ++level) {
    const SurfaceMaps& fine = s.model.levels[level - 1];
    SurfaceMaps got;
    got.init(fine.width() / 2, fine.height() / 2);
    downsample_maps_f32(fine, got, best_simd_path(false));
    EXPECT_LE(count_differences(got, s.model.levels[level], kReferenceTolerance),
              kReferenceTolerance > 0 ? got.width() : 0)
        << "level " << level;
  }
}

// --- real frames ------------------------------------------------------------------------------

// 16-bit PNG depth through libpng's simplified API, opened at run time: this test binary links
// only the pipeline layer. Empty on any failure.
struct PngLib {
  void* handle = nullptr;
  int (*begin)(png_imagep, const char*) = nullptr;
  int (*finish)(png_imagep, png_const_colorp, void*, png_int_32, void*) = nullptr;
  void (*free_image)(png_imagep) = nullptr;
  PngLib() {
    handle = dlopen("libpng16.so.16", RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) return;
    begin = reinterpret_cast<decltype(begin)>(dlsym(handle, "png_image_begin_read_from_file"));
    finish = reinterpret_cast<decltype(finish)>(dlsym(handle, "png_image_finish_read"));
    free_image = reinterpret_cast<decltype(free_image)>(dlsym(handle, "png_image_free"));
  }
  ~PngLib() {
    if (handle != nullptr) dlclose(handle);
  }
  bool ok() const { return begin != nullptr && finish != nullptr && free_image != nullptr; }

  // Raw 16-bit samples (no gamma: the TUM files have no gAMA chunk and are read as linear).
  bool read(const std::string& path, std::vector<std::uint16_t>& out, int& width, int& height) const {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    if (!begin(&image, path.c_str())) return false;
    image.format = PNG_FORMAT_LINEAR_Y;
    width = static_cast<int>(image.width);
    height = static_cast<int>(image.height);
    out.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
    const bool done = finish(&image, nullptr, out.data(), 0, nullptr) != 0;
    free_image(&image);
    return done;
  }
};

// Compute-resolution depth (every other pixel of 640x480, metres) of the clip's frames.
bool read_clip_frames(const PngLib& png, int first, int count, std::vector<Image<float>>& frames, std::string& why) {
  const std::string dir = std::string(SF_SOURCE_DIR) + "/data/tum_fr1_rpy_clip";
  std::ifstream list(dir + "/depth.txt");
  if (!list) {
    why = dir + "/depth.txt not found";
    return false;
  }
  std::string line;
  int index = 0;
  while (std::getline(list, line) && static_cast<int>(frames.size()) < count) {
    if (line.empty() || line[0] == '#') continue;
    if (index++ < first) continue;
    std::istringstream fields(line);
    std::string stamp, file;
    fields >> stamp >> file;
    std::vector<std::uint16_t> raw;
    int w = 0, h = 0;
    if (!png.read(dir + "/" + file, raw, w, h) || w != 640 || h != 480) {
      why = dir + "/" + file + " could not be read as 640x480 16-bit PNG";
      return false;
    }
    Image<float> depth(320, 240, 0.0f);
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x) {
        const float z =
            static_cast<float>(raw[static_cast<std::size_t>(2 * y) * 640 + static_cast<std::size_t>(2 * x)]) / 5000.0f;
        depth.at(x, y) = z > 0.4f && z < 4.0f ? z : 0.0f;
      }
    frames.push_back(std::move(depth));
  }
  return true;
}

TEST(FixedIcp, TracksRealClipFramesLikeTheFloatReference) {
  const PngLib png;
  if (!png.ok()) GTEST_SKIP() << "libpng16.so.16 cannot be opened at run time: " << dlerror();
  std::vector<Image<float>> frames;
  std::string why;
  if (!read_clip_frames(png, 10, 8, frames, why)) GTEST_SKIP() << why;
  ASSERT_EQ(frames.size(), 8u);
  EXPECT_GT(frames[0].at(160, 120), 0.4f);  // a plausible depth: the decode is raw, not gamma-mapped
  // fr1 at 320x240 (undistortion does not matter for parity).
  const Intrinsics K{517.3f / 2, 516.5f / 2, 318.6f / 2 - 0.25f, 255.3f / 2 - 0.25f, 320, 240};
  // Frame k+1 against the model of frame k (and three apart), with the model camera at the
  // middle of an 8 m volume as the pipeline puts it.
  Pose T_volume = Pose::Identity();
  T_volume.translation() = Eigen::Vector3d(4.0, 4.0, 4.0);
  int tracked = 0;
  // Three pairs (the reference is slow under qemu): one and three frames apart.
  for (std::size_t k = 0; k + 3 < frames.size(); k += 3) {
    for (std::size_t gap : {std::size_t{1}, std::size_t{3}}) {
      if (k > 0 && gap == 3) continue;
      SCOPED_TRACE("frame " + std::to_string(10 + k) + " +" + std::to_string(gap));
      MapPyramid ref_live, model, live;
      live_maps_from_depth(frames[k], K, ref_live);
      model_maps_from_live(ref_live, T_volume, model);
      live_maps_from_depth(frames[k + gap], K, live);
      const TrackResult ref = expect_parity(live, model, K, T_volume, T_volume, IcpConfig{}, 1e-4, 0.01);
      tracked += ref.state == TrackingState::ok ? 1 : 0;
    }
  }
  EXPECT_GE(tracked, 2);
}

}  // namespace
}  // namespace sf::pipe
