// AVX2 body of pyr_down_u16: 8 coarse pixels (16 fine columns, two rows) a step; row tails go
// through pyr_down_u16_at. Compiled for AVX2 by function attribute only.
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

#include "pipeline/fixed/preprocess_u16_shared.hpp"
#include "pipeline/fixed/pyramid_u16.hpp"

namespace sf::pipe::detail {

namespace {

__attribute__((target("avx2"))) inline void keep8(__m256i d, __m256i centre, __m256i max_diff_plus_1, __m256i& sum,
                                                  __m256i& neg_count) {
  const __m256i diff = _mm256_sub_epi32(d, centre);
  const __m256i keep = _mm256_and_si256(_mm256_cmpgt_epi32(d, _mm256_setzero_si256()),
                                        _mm256_cmpgt_epi32(max_diff_plus_1, _mm256_abs_epi32(diff)));
  sum = _mm256_add_epi32(sum, _mm256_and_si256(diff, keep));
  neg_count = _mm256_add_epi32(neg_count, keep);
}

__attribute__((target("avx2"))) int pyr_down_row_avx2(const std::uint16_t* row0, const std::uint16_t* row1, int width,
                                                      std::int32_t max_diff, std::uint16_t* out) {
  const __m256i low16 = _mm256_set1_epi32(0xFFFF);
  const __m256i zero = _mm256_setzero_si256();
  const __m256i max_diff_plus_1 = _mm256_set1_epi32(max_diff + 1);
  const __m256 magic = _mm256_set1_ps(kRoundMagic);
  int x = 0;
  for (; x + 8 <= width; x += 8) {
    const __m256i r0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row0 + 2 * x));
    const __m256i r1 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row1 + 2 * x));
    const __m256i centre = _mm256_and_si256(r0, low16);
    __m256i sum = zero, neg_count = zero;
    keep8(centre, centre, max_diff_plus_1, sum, neg_count);
    keep8(_mm256_srli_epi32(r0, 16), centre, max_diff_plus_1, sum, neg_count);
    keep8(_mm256_and_si256(r1, low16), centre, max_diff_plus_1, sum, neg_count);
    keep8(_mm256_srli_epi32(r1, 16), centre, max_diff_plus_1, sum, neg_count);
    // Invalid centre: count 0 -> divide by 1 and mask.
    const __m256i count = _mm256_max_epi32(_mm256_sub_epi32(zero, neg_count), _mm256_set1_epi32(1));
    const __m256 quotient = _mm256_div_ps(_mm256_cvtepi32_ps(sum), _mm256_cvtepi32_ps(count));
    const __m256i q = _mm256_cvttps_epi32(_mm256_sub_ps(_mm256_add_ps(quotient, magic), magic));
    const __m256i result = _mm256_andnot_si256(_mm256_cmpeq_epi32(centre, zero), _mm256_add_epi32(centre, q));
    const __m256i packed = _mm256_permute4x64_epi64(_mm256_packus_epi32(result, result), 0x08);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x), _mm256_castsi256_si128(packed));
  }
  return x;
}

}  // namespace

void pyr_down_u16_avx2(ImageView<const std::uint16_t> fine, std::int32_t max_diff, ImageView<std::uint16_t> coarse) {
  for (int y = 0; y < coarse.height; ++y) {
    std::uint16_t* out = coarse.row(y);
    const int x_done = pyr_down_row_avx2(fine.row(2 * y), fine.row(2 * y + 1), coarse.width, max_diff, out);
    for (int x = x_done; x < coarse.width; ++x) out[x] = pyr_down_u16_at(fine, x, y, max_diff);
  }
}

}  // namespace sf::pipe::detail
#endif
