// AVX2 body of reduce_depth_u16: 8 output pixels (16 input columns, two rows) a step, for 2x2
// blocks wholly inside the ROI; everything else, and other block factors, goes through
// reduce_u16_at. Compiled for AVX2 by function attribute only, so the binary runs without it.
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

#include "pipeline/fixed/preprocess_u16.hpp"

namespace sf::pipe::detail {

namespace {

#define SF_AVX2 __attribute__((target("avx2")))

// The sample, or 0 when out of [min, max] (min >= 1, so 0 stays 0).
SF_AVX2 inline __m256i crop8(__m256i d, __m256i min_minus_1, __m256i max_plus_1) {
  const __m256i keep = _mm256_and_si256(_mm256_cmpgt_epi32(d, min_minus_1), _mm256_cmpgt_epi32(max_plus_1, d));
  return _mm256_and_si256(d, keep);
}

// Adds d - m to sum and 1 to count (as -1) where d is valid and within max_diff of m.
SF_AVX2 inline void accumulate8(__m256i d, __m256i m, __m256i max_diff_plus_1, __m256i& sum, __m256i& neg_count) {
  const __m256i diff = _mm256_sub_epi32(d, m);
  const __m256i keep = _mm256_and_si256(_mm256_cmpgt_epi32(d, _mm256_setzero_si256()),
                                        _mm256_cmpgt_epi32(max_diff_plus_1, _mm256_abs_epi32(diff)));
  sum = _mm256_add_epi32(sum, _mm256_and_si256(diff, keep));
  neg_count = _mm256_add_epi32(neg_count, keep);
}

SF_AVX2 void reduce_row_2x2(const std::uint16_t* row0, const std::uint16_t* row1, int x_begin, int x_end,
                            const ReduceU16Params& p, std::uint16_t* out, int& x_done) {
  const __m256i low16 = _mm256_set1_epi32(0xFFFF);
  const __m256i min_minus_1 = _mm256_set1_epi32(p.min_mm - 1);
  const __m256i max_plus_1 = _mm256_set1_epi32(p.max_mm + 1);
  const __m256i max_diff_plus_1 = _mm256_set1_epi32(p.max_diff_mm + 1);
  const __m256i zero = _mm256_setzero_si256();
  const __m256 magic = _mm256_set1_ps(kRoundMagic);
  int x = x_begin;
  for (; x + 8 <= x_end; x += 8) {
    const __m256i r0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row0 + 2 * x));
    const __m256i r1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row1 + 2 * x));
    const __m256i a = crop8(_mm256_and_si256(r0, low16), min_minus_1, max_plus_1);
    const __m256i b = crop8(_mm256_srli_epi32(r0, 16), min_minus_1, max_plus_1);
    const __m256i c = crop8(_mm256_and_si256(r1, low16), min_minus_1, max_plus_1);
    const __m256i d = crop8(_mm256_srli_epi32(r1, 16), min_minus_1, max_plus_1);
    // Sorting network; invalid samples (0) sort first.
    const __m256i lo1 = _mm256_min_epi32(a, b), hi1 = _mm256_max_epi32(a, b);
    const __m256i lo2 = _mm256_min_epi32(c, d), hi2 = _mm256_max_epi32(c, d);
    const __m256i s3 = _mm256_max_epi32(hi1, hi2);
    const __m256i m1 = _mm256_max_epi32(lo1, lo2), m2 = _mm256_min_epi32(hi1, hi2);
    const __m256i s1 = _mm256_min_epi32(m1, m2), s2 = _mm256_max_epi32(m1, m2);
    // Lower median of the n valid ones: s1 for n = 4, s3 for n = 1, else s2 (0 when n = 0).
    const __m256i neg_n = _mm256_add_epi32(_mm256_add_epi32(_mm256_cmpgt_epi32(a, zero), _mm256_cmpgt_epi32(b, zero)),
                                           _mm256_add_epi32(_mm256_cmpgt_epi32(c, zero), _mm256_cmpgt_epi32(d, zero)));
    __m256i median = _mm256_blendv_epi8(s2, s1, _mm256_cmpeq_epi32(neg_n, _mm256_set1_epi32(-4)));
    median = _mm256_blendv_epi8(median, s3, _mm256_cmpeq_epi32(neg_n, _mm256_set1_epi32(-1)));
    __m256i sum = zero, neg_count = zero;
    accumulate8(a, median, max_diff_plus_1, sum, neg_count);
    accumulate8(b, median, max_diff_plus_1, sum, neg_count);
    accumulate8(c, median, max_diff_plus_1, sum, neg_count);
    accumulate8(d, median, max_diff_plus_1, sum, neg_count);
    // No valid sample: median, sum and count are 0, and 0 / 1 keeps the result 0.
    const __m256i count = _mm256_max_epi32(_mm256_sub_epi32(zero, neg_count), _mm256_set1_epi32(1));
    const __m256 quotient = _mm256_div_ps(_mm256_cvtepi32_ps(_mm256_slli_epi32(sum, 2)), _mm256_cvtepi32_ps(count));
    const __m256i rounded = _mm256_cvttps_epi32(_mm256_sub_ps(_mm256_add_ps(quotient, magic), magic));
    const __m256i q = _mm256_add_epi32(_mm256_slli_epi32(median, 2), rounded);
    const __m256i packed = _mm256_permute4x64_epi64(_mm256_packus_epi32(q, q), 0x08);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x), _mm256_castsi256_si128(packed));
  }
  x_done = x;
}

}  // namespace

void reduce_depth_u16_avx2(DepthView in_mm, const ReduceU16Params& p, ImageView<std::uint16_t> out_q) {
  if (p.factor_x != 2 || p.factor_y != 2) {
    reduce_depth_u16_scalar(in_mm, p, out_q);
    return;
  }
  // Output columns whose block lies inside the ROI columns.
  const int xa = std::min(out_q.width, (std::max(p.x_begin, 0) + 1) / 2);
  const int xb = std::max(xa, std::min(out_q.width, p.x_end / 2));
  for (int y = 0; y < out_q.height; ++y) {
    std::uint16_t* out = out_q.row(y);
    const bool rows_inside = 2 * y >= p.y_begin && 2 * y + 2 <= p.y_end;
    int x_done = xa;
    if (rows_inside) reduce_row_2x2(in_mm.row(2 * y), in_mm.row(2 * y + 1), xa, xb, p, out, x_done);
    else x_done = 0;
    for (int x = 0; x < (rows_inside ? xa : 0); ++x) out[x] = reduce_u16_at(in_mm, x, y, p);
    for (int x = x_done; x < out_q.width; ++x) out[x] = reduce_u16_at(in_mm, x, y, p);
  }
}

}  // namespace sf::pipe::detail
#endif
