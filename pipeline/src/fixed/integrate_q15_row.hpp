#pragma once
// Internal to tsdf_integrate_q15: the per-voxel function that every row body (scalar, AVX2,
// NEON) uses for its tail, and the row bodies' signature. Every file that includes this is built
// without FP contraction (pipeline/CMakeLists.txt), so a * b + c rounds twice on every path.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace sf::pipe::fixed_detail {

inline constexpr int kRowMax = 8;  // a row is at most one brick wide

// Everything a row body needs; built once per frame.
struct IntegrateRowParams {
  const std::uint16_t* depth = nullptr;
  int stride = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  float u_limit = 0, v_limit = 0;  // width - 0.5, height - 0.5
  float truncation_m = 0;
  float raw_per_m = 0;             // 32767 / truncation
  int min_unit = 1, max_unit = 0;  // the valid depth range, in depth units
  float metres_per_unit = 0.001f;  // of the depth image: 0.001 for millimetres
  int max_weight = 0;
  // Camera-frame offset of voxel i of a row from voxel 0: i * (R * x step), per coordinate.
  float lane_x[kRowMax] = {}, lane_y[kRowMax] = {}, lane_z[kRowMax] = {};
};

// round(a * b / 2^15), ties up: _mm_mulhrs_epi16 and vqrdmulhq_s16 on |a|, |b| <= 32768.
inline int mul_q15(int a, int b) { return (a * b + 0x4000) >> 15; }

// The Q15 running average of the raw SDF; w is the weight before this sample.
inline std::int16_t fuse_q15(int old_raw, int new_raw, int w) {
  if (w == 0) return static_cast<std::int16_t>(new_raw);
  const float a_f = 32768.0f / static_cast<float>(w + 1);  // no ties: 2^16 / (w + 1) is never odd
  const int a = static_cast<int>(std::nearbyint(a_f));
  const int fused = mul_q15(old_raw, 32768 - a) + mul_q15(new_raw, a);
  return static_cast<std::int16_t>(std::clamp(fused, -32767, 32767));
}

// One voxel at camera-frame (x, y, z). Returns without touching it when it is behind the camera,
// outside the image, on a pixel without valid depth, or more than a truncation behind the surface.
inline void integrate_voxel_q15(const IntegrateRowParams& p, float x, float y, float z, std::int16_t& sdf_raw,
                                std::uint8_t& weight) {
  if (!(z > 0.0f)) return;
  const float inv_z = 1.0f / z;
  const float xf = x * p.fx;
  const float yf = y * p.fy;
  const float uf = xf * inv_z + p.cx;
  const float vf = yf * inv_z + p.cy;
  if (!(uf > -0.5f && vf > -0.5f && uf < p.u_limit && vf < p.v_limit)) return;
  const int u = static_cast<int>(uf + 0.5f);  // uf + 0.5 > 0: truncation is round to nearest
  const int v = static_cast<int>(vf + 0.5f);
  const int d = p.depth[v * p.stride + u];
  if (d < p.min_unit || d > p.max_unit) return;
  const float xx = x * x;
  const float yy = y * y;
  const float zz = z * z;
  const float ray_scale = std::sqrt(xx + yy + zz) * inv_z;  // distance along the ray per metre of depth
  const float depth_m = static_cast<float>(d) * p.metres_per_unit;
  const float sdf_m = (depth_m - z) * ray_scale;
  if (sdf_m < -p.truncation_m) return;
  const float scaled = std::min(sdf_m * p.raw_per_m, 32767.0f);
  const int new_raw = std::max(static_cast<int>(std::nearbyint(scaled)), -32767);
  const int w = weight;
  sdf_raw = fuse_q15(sdf_raw, new_raw, w);
  weight = static_cast<std::uint8_t>(std::min(w + 1, p.max_weight));
}

// The rows of one brick: row (j, k) starts at camera-frame start + j * edge_y + k * edge_z and
// holds count <= kRowMax voxels at sdf / weight + j * stride_y + k * stride_z. It is culled when
// one of its six frustum values cull + j * cull_y + k * cull_z is negative (tsdf_integrate_q15).
struct BrickRows {
  float start[3] = {}, edge_y[3] = {}, edge_z[3] = {};
  float cull[6] = {}, cull_y[6] = {}, cull_z[6] = {};
  int count = 0, rows_y = 0, rows_z = 0;
  std::ptrdiff_t stride_y = 0, stride_z = 0;
  std::int16_t* sdf = nullptr;
  std::uint8_t* weight = nullptr;
};

// Row (j, k)'s camera-frame start, or false when the row is culled. The same float operations
// on every path, so that all of them visit the same rows.
inline bool row_start(const BrickRows& b, int j, int k, float& x, float& y, float& z) {
  const float oy = static_cast<float>(j), oz = static_cast<float>(k);
  bool inside = true;
  for (int i = 0; i < 6; ++i) inside = inside && !(b.cull[i] + b.cull_y[i] * oy + b.cull_z[i] * oz < 0.0f);
  if (!inside) return false;
  x = b.start[0] + b.edge_y[0] * oy + b.edge_z[0] * oz;
  y = b.start[1] + b.edge_y[1] * oy + b.edge_z[1] * oz;
  z = b.start[2] + b.edge_y[2] * oy + b.edge_z[2] * oz;
  return true;
}

// Integrates every row of the brick that is not culled; true when at least one row ran.
using IntegrateBrickFn = bool (*)(const IntegrateRowParams& p, const BrickRows& b);

inline void integrate_row_scalar(const IntegrateRowParams& p, float x0, float y0, float z0, int count,
                                 std::int16_t* sdf, std::uint8_t* weight) {
  for (int i = 0; i < count; ++i)
    integrate_voxel_q15(p, x0 + p.lane_x[i], y0 + p.lane_y[i], z0 + p.lane_z[i], sdf[i], weight[i]);
}

// Calls row(x0, y0, z0, count, sdf, weight) for every row of b that is not culled; true when one
// ran. Always inlined, so that a path's row body (a class whose call operator carries the path's
// target attribute) is inlined in turn into that path's brick function.
template <typename Row>
__attribute__((always_inline)) inline bool for_each_row(const BrickRows& b, const Row& row) {
  bool touched = false;
  for (int k = 0; k < b.rows_z; ++k)
    for (int j = 0; j < b.rows_y; ++j) {
      float x, y, z;
      if (!row_start(b, j, k, x, y, z)) continue;
      const std::ptrdiff_t at = j * b.stride_y + k * b.stride_z;
      row(x, y, z, b.count, b.sdf + at, b.weight + at);
      touched = true;
    }
  return touched;
}

struct ScalarRow {
  const IntegrateRowParams& p;
  void operator()(float x0, float y0, float z0, int count, std::int16_t* sdf, std::uint8_t* weight) const {
    integrate_row_scalar(p, x0, y0, z0, count, sdf, weight);
  }
};

inline bool integrate_brick_scalar(const IntegrateRowParams& p, const BrickRows& b) {
  return for_each_row(b, ScalarRow{p});
}

// Defined only where the instruction set exists (integrate_q15_avx2.cpp, integrate_q15_neon.cpp):
// the same rows as integrate_brick_scalar, each through the path's 8-voxel row body.
bool integrate_brick_avx2(const IntegrateRowParams& p, const BrickRows& b);
bool integrate_brick_neon(const IntegrateRowParams& p, const BrickRows& b);

}  // namespace sf::pipe::fixed_detail
