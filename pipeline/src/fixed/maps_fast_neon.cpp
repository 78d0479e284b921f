// NEON bodies of compute_vertex_map_u16 and compute_normal_map_fast, 4 pixels a step: vld3/vst3
// move the 12-byte points in and out of x, y, z vectors. Built without FP contraction
// (pipeline/CMakeLists.txt), as the scalar per-element functions are, so every lane rounds as
// the scalar path does.
#if defined(__aarch64__)
#include <arm_neon.h>

#include <algorithm>
#include <limits>

#include "pipeline/fixed/maps_fast.hpp"
#include "pipeline/fixed/maps_fast_shared.hpp"

namespace sf::pipe::detail {

namespace {

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "maps: points are three packed floats");

int vertex_row_neon(const std::uint16_t* depth, int width, float metres_per_unit, const float* x_factors,
                    float y_factor, Eigen::Vector3f* out) {
  const float32x4_t nan = vdupq_n_f32(std::numeric_limits<float>::quiet_NaN());
  int x = 0;
  for (; x + 4 <= width; x += 4) {
    const uint32x4_t d = vmovl_u16(vld1_u16(depth + x));
    const uint32x4_t invalid = vceqq_u32(d, vdupq_n_u32(0));
    // A hole's z is the NaN itself: x and y, its products, are that NaN too (its bits: a quiet
    // NaN operand comes through a multiply unchanged, FPCR.DN being off).
    const float32x4_t z = vbslq_f32(invalid, nan, vmulq_n_f32(vcvtq_f32_u32(d), metres_per_unit));
    float32x4x3_t p;
    p.val[0] = vmulq_f32(vld1q_f32(x_factors + x), z);
    p.val[1] = vmulq_n_f32(z, y_factor);
    p.val[2] = z;
    vst3q_f32(out[x].data(), p);
  }
  return x;
}

int normal_row_neon(ImageView<const Eigen::Vector3f> v, int y, int spacing, Eigen::Vector3f* out) {
  const float32x4_t nan = vdupq_n_f32(std::numeric_limits<float>::quiet_NaN());
  const Eigen::Vector3f* row = v.row(y);
  const Eigen::Vector3f* row_up = v.row(y - spacing);
  const Eigen::Vector3f* row_down = v.row(y + spacing);
  int x = spacing;
  for (; x + 4 <= v.width - spacing; x += 4) {
    const float32x4x3_t left = vld3q_f32(row[x - spacing].data()), right = vld3q_f32(row[x + spacing].data());
    const float32x4x3_t up = vld3q_f32(row_up[x].data()), down = vld3q_f32(row_down[x].data());
    const float32x4_t centre_x = vld3q_f32(row[x].data()).val[0];
    // Valid: no NaN among the five x components (x == x is false for NaN). A NaN x of a
    // neighbour makes ny and length2 NaN, which the length2 > 0 test below rejects: only the
    // centre, which the product does not see, is tested here.
    uint32x4_t valid = vceqq_f32(centre_x, centre_x);
    const float32x4_t ax = vsubq_f32(down.val[0], up.val[0]), ay = vsubq_f32(down.val[1], up.val[1]),
                      az = vsubq_f32(down.val[2], up.val[2]);
    const float32x4_t bx = vsubq_f32(right.val[0], left.val[0]), by = vsubq_f32(right.val[1], left.val[1]),
                      bz = vsubq_f32(right.val[2], left.val[2]);
    const float32x4_t nx = vsubq_f32(vmulq_f32(ay, bz), vmulq_f32(az, by));
    const float32x4_t ny = vsubq_f32(vmulq_f32(az, bx), vmulq_f32(ax, bz));
    const float32x4_t nz = vsubq_f32(vmulq_f32(ax, by), vmulq_f32(ay, bx));
    const float32x4_t length2 = vaddq_f32(vaddq_f32(vmulq_f32(nx, nx), vmulq_f32(ny, ny)), vmulq_f32(nz, nz));
    valid = vandq_u32(valid, vcgtq_f32(length2, vdupq_n_f32(0.0f)));
    const float32x4_t inv = vdivq_f32(vdupq_n_f32(1.0f), vsqrtq_f32(length2));
    float32x4x3_t n;
    n.val[0] = vbslq_f32(valid, vmulq_f32(nx, inv), nan);
    n.val[1] = vbslq_f32(valid, vmulq_f32(ny, inv), nan);
    n.val[2] = vbslq_f32(valid, vmulq_f32(nz, inv), nan);
    vst3q_f32(out[x].data(), n);
  }
  return x;
}

}  // namespace

void vertex_map_u16_neon(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                         ImageView<Eigen::Vector3f> out) {
  for (int y = 0; y < out.height; ++y) {
    Eigen::Vector3f* row = out.row(y);
    const int x_done =
        vertex_row_neon(depth.row(y), out.width, metres_per_unit, lut.x_factors(), lut.y_factors()[y], row);
    for (int x = x_done; x < out.width; ++x)
      row[x] = vertex_u16_at(depth, metres_per_unit, lut.x_factors(), lut.y_factors(), x, y);
  }
}

void normal_map_fast_neon(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out, int spacing) {
  for (int y = 0; y < out.height; ++y) {
    Eigen::Vector3f* row = out.row(y);
    int x_done = 0;
    if (y >= spacing && y < out.height - spacing) {
      for (int x = 0; x < std::min(spacing, out.width); ++x) row[x] = normal_fast_at(vertices, x, y, spacing);
      x_done = std::max(normal_row_neon(vertices, y, spacing, row), std::min(spacing, out.width));
    }
    for (int x = x_done; x < out.width; ++x) row[x] = normal_fast_at(vertices, x, y, spacing);
  }
}

}  // namespace sf::pipe::detail
#endif
