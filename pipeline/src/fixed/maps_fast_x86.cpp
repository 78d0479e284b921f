// SSE4.1 bodies of compute_vertex_map_u16 and compute_normal_map_fast, 4 pixels a step (the
// sse41 and avx2 paths both run them: the work is shuffling 12-byte points in and out, which
// 256-bit lanes do not make cheaper). Points are deinterleaved from three 16-byte loads and
// interleaved back the same way. Compiled for SSE4.1 by function attribute only, without FMA,
// so each lane rounds exactly as the scalar per-element function does.
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

#include <algorithm>
#include <limits>

#include "pipeline/fixed/maps_fast.hpp"
#include "pipeline/fixed/maps_fast_shared.hpp"

namespace sf::pipe::detail {

namespace {

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "maps: points are three packed floats");

#define SF_SSE41 __attribute__((target("sse4.1")))

struct Soa {
  __m128 x, y, z;
};

// Points p[0..3] (12 floats) to x, y, z vectors.
SF_SSE41 inline Soa load4(const Eigen::Vector3f* p) {
  const float* f = p->data();
  const __m128 p0 = _mm_loadu_ps(f), p1 = _mm_loadu_ps(f + 4), p2 = _mm_loadu_ps(f + 8);
  const __m128 u = _mm_shuffle_ps(p1, p2, _MM_SHUFFLE(2, 1, 3, 2));  // x2 y2 x3 y3
  const __m128 v = _mm_shuffle_ps(p0, p1, _MM_SHUFFLE(1, 0, 2, 1));  // y0 z0 y1 z1
  const __m128 w = _mm_shuffle_ps(p2, p2, _MM_SHUFFLE(3, 0, 3, 0));  // z2 z3 z2 z3
  return {_mm_shuffle_ps(p0, u, _MM_SHUFFLE(2, 0, 3, 0)), _mm_shuffle_ps(v, u, _MM_SHUFFLE(3, 1, 2, 0)),
          _mm_shuffle_ps(v, w, _MM_SHUFFLE(1, 0, 3, 1))};
}

SF_SSE41 inline void store4(Eigen::Vector3f* p, __m128 x, __m128 y, __m128 z) {
  float* f = p->data();
  const __m128 a = _mm_shuffle_ps(x, y, _MM_SHUFFLE(2, 0, 2, 0));  // x0 x2 y0 y2
  const __m128 b = _mm_shuffle_ps(z, x, _MM_SHUFFLE(3, 1, 2, 0));  // z0 z2 x1 x3
  const __m128 c = _mm_shuffle_ps(y, z, _MM_SHUFFLE(3, 1, 3, 1));  // y1 y3 z1 z3
  _mm_storeu_ps(f, _mm_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)));
  _mm_storeu_ps(f + 4, _mm_shuffle_ps(c, a, _MM_SHUFFLE(3, 1, 2, 0)));
  _mm_storeu_ps(f + 8, _mm_shuffle_ps(b, c, _MM_SHUFFLE(3, 1, 3, 1)));
}

SF_SSE41 int vertex_row_sse41(const std::uint16_t* depth, int width, float metres_per_unit, const float* x_factors,
                              float y_factor, Eigen::Vector3f* out) {
  const __m128 scale = _mm_set1_ps(metres_per_unit);
  const __m128 yf = _mm_set1_ps(y_factor);
  const __m128 nan = _mm_set1_ps(std::numeric_limits<float>::quiet_NaN());
  int x = 0;
  for (; x + 4 <= width; x += 4) {
    const __m128i d = _mm_cvtepu16_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(depth + x)));
    const __m128 invalid = _mm_castsi128_ps(_mm_cmpeq_epi32(d, _mm_setzero_si128()));
    const __m128 z = _mm_mul_ps(_mm_cvtepi32_ps(d), scale);
    const __m128 vx = _mm_mul_ps(_mm_loadu_ps(x_factors + x), z);
    const __m128 vy = _mm_mul_ps(yf, z);
    store4(out + x, _mm_blendv_ps(vx, nan, invalid), _mm_blendv_ps(vy, nan, invalid), _mm_blendv_ps(z, nan, invalid));
  }
  return x;
}

// Interior pixels x .. x+3 of row y, all four inside [spacing, width - 1 - spacing].
SF_SSE41 int normal_row_sse41(ImageView<const Eigen::Vector3f> v, int y, int spacing, Eigen::Vector3f* out) {
  const __m128 nan = _mm_set1_ps(std::numeric_limits<float>::quiet_NaN());
  const __m128 zero = _mm_setzero_ps();
  const __m128 one = _mm_set1_ps(1.0f);
  const Eigen::Vector3f* row = v.row(y);
  const Eigen::Vector3f* row_up = v.row(y - spacing);
  const Eigen::Vector3f* row_down = v.row(y + spacing);
  int x = spacing;
  for (; x + 4 <= v.width - spacing; x += 4) {
    const Soa left = load4(row + x - spacing), right = load4(row + x + spacing);
    const Soa up = load4(row_up + x), down = load4(row_down + x);
    const __m128 centre_x = load4(row + x).x;
    // Valid: no NaN among the five x components.
    __m128 valid = _mm_and_ps(_mm_cmpord_ps(left.x, right.x), _mm_cmpord_ps(up.x, down.x));
    valid = _mm_and_ps(valid, _mm_cmpord_ps(centre_x, centre_x));
    const __m128 ax = _mm_sub_ps(down.x, up.x), ay = _mm_sub_ps(down.y, up.y), az = _mm_sub_ps(down.z, up.z);
    const __m128 bx = _mm_sub_ps(right.x, left.x), by = _mm_sub_ps(right.y, left.y), bz = _mm_sub_ps(right.z, left.z);
    const __m128 nx = _mm_sub_ps(_mm_mul_ps(ay, bz), _mm_mul_ps(az, by));
    const __m128 ny = _mm_sub_ps(_mm_mul_ps(az, bx), _mm_mul_ps(ax, bz));
    const __m128 nz = _mm_sub_ps(_mm_mul_ps(ax, by), _mm_mul_ps(ay, bx));
    const __m128 length2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, nx), _mm_mul_ps(ny, ny)), _mm_mul_ps(nz, nz));
    valid = _mm_and_ps(valid, _mm_cmpgt_ps(length2, zero));
    const __m128 inv = _mm_div_ps(one, _mm_sqrt_ps(length2));
    store4(out + x, _mm_blendv_ps(nan, _mm_mul_ps(nx, inv), valid), _mm_blendv_ps(nan, _mm_mul_ps(ny, inv), valid),
           _mm_blendv_ps(nan, _mm_mul_ps(nz, inv), valid));
  }
  return x;
}

}  // namespace

void vertex_map_u16_sse41(ImageView<const std::uint16_t> depth, float metres_per_unit, const VertexLut& lut,
                          ImageView<Eigen::Vector3f> out) {
  for (int y = 0; y < out.height; ++y) {
    Eigen::Vector3f* row = out.row(y);
    const int x_done =
        vertex_row_sse41(depth.row(y), out.width, metres_per_unit, lut.x_factors(), lut.y_factors()[y], row);
    for (int x = x_done; x < out.width; ++x)
      row[x] = vertex_u16_at(depth, metres_per_unit, lut.x_factors(), lut.y_factors(), x, y);
  }
}

void normal_map_fast_sse41(ImageView<const Eigen::Vector3f> vertices, ImageView<Eigen::Vector3f> out, int spacing) {
  for (int y = 0; y < out.height; ++y) {
    Eigen::Vector3f* row = out.row(y);
    int x_done = 0;
    if (y >= spacing && y < out.height - spacing) {
      for (int x = 0; x < std::min(spacing, out.width); ++x) row[x] = normal_fast_at(vertices, x, y, spacing);
      x_done = std::max(normal_row_sse41(vertices, y, spacing, row), std::min(spacing, out.width));
    }
    for (int x = x_done; x < out.width; ++x) row[x] = normal_fast_at(vertices, x, y, spacing);
  }
}

}  // namespace sf::pipe::detail
#endif
