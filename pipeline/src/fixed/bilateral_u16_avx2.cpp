// AVX2 body of bilateral_u16: 8 pixels a step over the rows and columns whose whole window is
// inside the image; the border band and the row tails go through bilateral_u16_at. Range weights
// come from the LUT by gather. Compiled for AVX2 by function attribute only.
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>

#include "pipeline/fixed/preprocess_u16.hpp"

namespace sf::pipe::detail {

namespace {

// kShiftOne: weight_shift 1 (all but very wide windows and sigmas), an immediate shift.
template <bool kShiftOne>
__attribute__((target("avx2"))) int bilateral_row_avx2(ImageView<const std::uint16_t> in, int y, int x_begin, int x_end,
                                                       const BilateralU16Tables& t, std::uint16_t* out) {
  const int r = t.radius;
  const int side = 2 * r + 1;
  const __m256i zero = _mm256_setzero_si256();
  const __m256i half = _mm256_set1_epi32(t.range_half);
  const __m128i range_shift = _mm_cvtsi32_si128(t.range_shift);
  const __m128i weight_shift = _mm_cvtsi32_si128(t.weight_shift);
  const __m256i past_end = _mm256_set1_epi32(kBilateralRangeLutSize);
  const __m256 magic = _mm256_set1_ps(kRoundMagic);
  const int* range = t.range.data();
  int x = x_begin;
  for (; x + 8 <= x_end; x += 8) {
    const __m256i centre = _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in.row(y) + x)));
    __m256i weight_sum = zero, weighted_offset_sum = zero;
    for (int dv = -r; dv <= r; ++dv) {
      const std::uint16_t* row = in.row(y + dv) + x;
      const std::int32_t* space = &t.space[static_cast<std::size_t>((dv + r) * side)];
      for (int du = -r; du <= r; ++du) {
        const __m256i d = _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + du)));
        const __m256i diff = _mm256_sub_epi32(d, centre);
        __m256i index = _mm256_srl_epi32(_mm256_add_epi32(_mm256_abs_epi32(diff), half), range_shift);
        // Invalid samples index the past-the-end 0 weight.
        index = _mm256_min_epu32(_mm256_or_si256(index, _mm256_cmpeq_epi32(d, zero)), past_end);
        const __m256i w_range = _mm256_i32gather_epi32(range, index, 4);
        // Both factors are in [0, 255] with zero upper halves: madd_epi16 is their exact product.
        const __m256i product = _mm256_madd_epi16(w_range, _mm256_set1_epi32(space[du + r]));
        __m256i w;
        if constexpr (kShiftOne) {
          w = _mm256_srli_epi32(product, 1);
        } else {
          w = _mm256_srl_epi32(product, weight_shift);
        }
        weight_sum = _mm256_add_epi32(weight_sum, w);
        weighted_offset_sum = _mm256_add_epi32(weighted_offset_sum, _mm256_mullo_epi32(w, diff));
      }
    }
    // An invalid centre may have no weight at all: divide by 1 there, the result is masked.
    const __m256 quotient = _mm256_div_ps(_mm256_cvtepi32_ps(weighted_offset_sum),
                                          _mm256_cvtepi32_ps(_mm256_max_epi32(weight_sum, _mm256_set1_epi32(1))));
    const __m256i q = _mm256_cvttps_epi32(_mm256_sub_ps(_mm256_add_ps(quotient, magic), magic));
    __m256i result = _mm256_min_epi32(_mm256_max_epi32(_mm256_add_epi32(centre, q), zero), _mm256_set1_epi32(65535));
    result = _mm256_andnot_si256(_mm256_cmpeq_epi32(centre, zero), result);
    const __m256i packed = _mm256_permute4x64_epi64(_mm256_packus_epi32(result, result), 0x08);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + x), _mm256_castsi256_si128(packed));
  }
  return x;
}

}  // namespace

void bilateral_u16_avx2(ImageView<const std::uint16_t> in, const BilateralU16Tables& t, ImageView<std::uint16_t> out) {
  const int r = t.radius;
  const bool shift_one = t.weight_shift == 1;
  for (int y = 0; y < out.height; ++y) {
    std::uint16_t* row = out.row(y);
    int x_done = 0;
    const bool inside = y >= r && y < out.height - r && out.width > 2 * r;
    if (inside) {
      for (int x = 0; x < r; ++x) row[x] = bilateral_u16_at(in, x, y, t);
      x_done = shift_one ? bilateral_row_avx2<true>(in, y, r, out.width - r, t, row)
                         : bilateral_row_avx2<false>(in, y, r, out.width - r, t, row);
    }
    for (int x = x_done; x < out.width; ++x) row[x] = bilateral_u16_at(in, x, y, t);
  }
}

}  // namespace sf::pipe::detail
#endif
