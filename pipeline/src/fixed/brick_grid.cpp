#include "pipeline/fixed/brick_grid.hpp"

#include <algorithm>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__ARM_NEON)
#include <arm_neon.h>
#endif

namespace sf::pipe {

void BrickGrid::init(const TsdfVolume& volume) {
  const Eigen::Vector3i& n = volume.resolution();
  dims_ = (n.array() + (kSize - 1)).cwiseMax(0) / kSize;
  const std::size_t count =
      static_cast<std::size_t>(dims_.x()) * static_cast<std::size_t>(dims_.y()) * static_cast<std::size_t>(dims_.z());
  min_sdf_.assign(count, static_cast<std::int16_t>(Voxel::kMaxRaw));
  observed_.assign(count, 0);
  negative_.assign(count, 0);
  saturated_.assign(count, 0);
  skip_.assign(count, 1);
  constexpr int kS = 1 << kSuperShift;
  super_dims_ = (dims_.array() + (kS - 1)) / kS;
  super_skip_.assign(static_cast<std::size_t>(super_dims_.prod()), 1);
}

void BrickGrid::reset() {
  std::fill(min_sdf_.begin(), min_sdf_.end(), static_cast<std::int16_t>(Voxel::kMaxRaw));
  std::fill(observed_.begin(), observed_.end(), std::uint8_t{0});
  std::fill(negative_.begin(), negative_.end(), std::uint8_t{0});
  std::fill(saturated_.begin(), saturated_.end(), std::uint8_t{0});
  std::fill(skip_.begin(), skip_.end(), std::uint8_t{1});
  std::fill(super_skip_.begin(), super_skip_.end(), std::uint8_t{1});
}

namespace {

// What a brick's rows hold, accumulated row by row.
struct BrickAccumulator {
  int seen = 0;                 // 1: an observed voxel
  int lowest = Voxel::kMaxRaw;  // smallest observed SDF
  int saturated = 1;            // 1: every voxel kMaxRaw at full weight
};

// One row of count voxels: folds it into acc; returns whether it holds an observed voxel <= 0.
// The reference for the SIMD bodies below.
bool add_row_scalar(const std::int16_t* sdf, const std::uint8_t* weight, int count, int full, BrickAccumulator& acc) {
  int negative = 0;
  for (int x = 0; x < count; ++x) {
    const int w = weight[x], s = sdf[x];
    const int observed = w != 0 ? 1 : 0;
    acc.seen |= observed;
    acc.lowest = std::min(acc.lowest, observed != 0 ? s : static_cast<int>(Voxel::kMaxRaw));
    negative |= observed & (s <= 0 ? 1 : 0);
    acc.saturated &= (w == full ? 1 : 0) & (s == Voxel::kMaxRaw ? 1 : 0);
  }
  return negative != 0;
}

// A whole row (BrickGrid::kSize = 8 voxels: one register of int16) at a time, with the baseline
// vector unit of each target (SSE2 on x86-64, NEON on aarch64); the same results as
// add_row_scalar, checked by test_fixed_integrate's brick tests.
#if defined(__SSE2__)
struct RowAccumulator {
  __m128i lowest = _mm_set1_epi16(Voxel::kMaxRaw);
  __m128i seen = _mm_setzero_si128();
  __m128i saturated = _mm_set1_epi16(-1);
  __m128i full;
  explicit RowAccumulator(int f) : full(_mm_set1_epi16(static_cast<std::int16_t>(f))) {}
  bool add(const std::int16_t* sdf, const std::uint8_t* weight) {
    const __m128i zero = _mm_setzero_si128();
    const __m128i max_raw = _mm_set1_epi16(Voxel::kMaxRaw);
    const __m128i s = _mm_loadu_si128(reinterpret_cast<const __m128i*>(sdf));
    const __m128i w = _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(weight)), zero);
    const __m128i unseen = _mm_cmpeq_epi16(w, zero);
    seen = _mm_or_si128(seen, _mm_andnot_si128(unseen, _mm_set1_epi16(-1)));
    lowest = _mm_min_epi16(lowest, _mm_or_si128(_mm_and_si128(unseen, max_raw), _mm_andnot_si128(unseen, s)));
    saturated = _mm_and_si128(saturated, _mm_and_si128(_mm_cmpeq_epi16(w, full), _mm_cmpeq_epi16(s, max_raw)));
    const __m128i negative = _mm_andnot_si128(unseen, _mm_cmplt_epi16(s, _mm_set1_epi16(1)));
    return _mm_movemask_epi8(negative) != 0;
  }
  void finish(BrickAccumulator& acc) const {
    __m128i m = _mm_min_epi16(lowest, _mm_shuffle_epi32(lowest, 0x4E));
    m = _mm_min_epi16(m, _mm_shuffle_epi32(m, 0xB1));
    m = _mm_min_epi16(m, _mm_shufflelo_epi16(m, 0xB1));
    acc.lowest = std::min(acc.lowest, static_cast<int>(static_cast<std::int16_t>(_mm_cvtsi128_si32(m))));
    acc.seen |= _mm_movemask_epi8(seen) != 0 ? 1 : 0;
    acc.saturated &= _mm_movemask_epi8(saturated) == 0xFFFF ? 1 : 0;
  }
};
#elif defined(__ARM_NEON)
struct RowAccumulator {
  int16x8_t lowest = vdupq_n_s16(Voxel::kMaxRaw);
  uint16x8_t seen = vdupq_n_u16(0);
  uint16x8_t saturated = vdupq_n_u16(0xFFFF);
  uint16x8_t full;
  explicit RowAccumulator(int f) : full(vdupq_n_u16(static_cast<std::uint16_t>(f))) {}
  bool add(const std::int16_t* sdf, const std::uint8_t* weight) {
    const int16x8_t s = vld1q_s16(sdf);
    const uint16x8_t w = vmovl_u8(vld1_u8(weight));
    const uint16x8_t observed = vtstq_u16(w, w);
    seen = vorrq_u16(seen, observed);
    lowest = vminq_s16(lowest, vbslq_s16(observed, s, vdupq_n_s16(Voxel::kMaxRaw)));
    saturated = vandq_u16(saturated, vandq_u16(vceqq_u16(w, full), vceqq_s16(s, vdupq_n_s16(Voxel::kMaxRaw))));
    return vmaxvq_u16(vandq_u16(observed, vclezq_s16(s))) != 0;
  }
  void finish(BrickAccumulator& acc) const {
    acc.lowest = std::min(acc.lowest, static_cast<int>(vminvq_s16(lowest)));
    acc.seen |= vmaxvq_u16(seen) != 0 ? 1 : 0;
    acc.saturated &= vminvq_u16(saturated) == 0xFFFF ? 1 : 0;
  }
};
#else
struct RowAccumulator {  // no vector unit: the scalar rows
  BrickAccumulator rows;
  int full;
  explicit RowAccumulator(int f) : full(f) {}
  bool add(const std::int16_t* sdf, const std::uint8_t* weight) { return add_row_scalar(sdf, weight, 8, full, rows); }
  void finish(BrickAccumulator& acc) const {
    acc.seen |= rows.seen;
    acc.lowest = std::min(acc.lowest, rows.lowest);
    acc.saturated &= rows.saturated;
  }
};
#endif
static_assert(BrickGrid::kSize == 8, "RowAccumulator holds one brick row of 8 voxels");

}  // namespace

BrickGrid::BrickState BrickGrid::scan_brick(const TsdfVolume& volume, int bx, int by, int bz) {
  const Eigen::Vector3i& n = volume.resolution();
  const int x0 = bx * kSize, y0 = by * kSize, z0 = bz * kSize;
  const int x1 = std::min(x0 + kSize, n.x()), y1 = std::min(y0 + kSize, n.y()), z1 = std::min(z0 + kSize, n.z());
  const std::int16_t* sdf = volume.sdf_data();
  const std::uint8_t* weight = volume.weight_data();
  const int full = volume.config().max_weight;
  const bool whole_rows = x1 - x0 == kSize;  // rows cut by the volume's border go the scalar way
  BrickAccumulator acc;
  RowAccumulator rows(full);
  unsigned negative = 0;
  for (int z = z0; z < z1; ++z)
    for (int y = y0; y < y1; ++y) {
      const std::size_t first = volume.index(x0, y, z);
      const bool row_negative = whole_rows ? rows.add(sdf + first, weight + first)
                                           : add_row_scalar(sdf + first, weight + first, x1 - x0, full, acc);
      if (!row_negative) continue;
      // Which low faces and edges this row's negative voxels touch: the row is on face y if
      // y == y0, on face z if z == z0; its first voxel is on face x.
      const bool first_negative = weight[first] != 0 && sdf[first] <= 0;
      const bool on_y = y == y0, on_z = z == z0;
      negative |= kWhole;
      if (first_negative) negative |= kFaceX;
      if (on_y) negative |= kFaceY;
      if (on_z) negative |= kFaceZ;
      if (first_negative && on_y) negative |= kEdgeXY;
      if (first_negative && on_z) negative |= kEdgeXZ;
      if (on_y && on_z) negative |= kEdgeYZ;
      if (first_negative && on_y && on_z) negative |= kCorner;
    }
  if (whole_rows) rows.finish(acc);
  BrickState state;
  state.observed = acc.seen != 0;
  state.min_sdf_raw = static_cast<std::int16_t>(acc.lowest);
  state.negative = static_cast<std::uint8_t>(negative);
  state.saturated_free = acc.saturated != 0 && full > 0;
  return state;
}

void BrickGrid::rebuild(const TsdfVolume& volume) {
  for (int bz = 0; bz < dims_.z(); ++bz)
    for (int by = 0; by < dims_.y(); ++by)
      for (int bx = 0; bx < dims_.x(); ++bx) set_brick(bx, by, bz, scan_brick(volume, bx, by, bz));
  refresh_skip(Eigen::Vector3i::Zero(), dims_ - Eigen::Vector3i::Ones());
}

void BrickGrid::refresh_skip(Eigen::Vector3i lo, Eigen::Vector3i hi) {
  lo = lo.cwiseMax(0);
  hi = hi.cwiseMin(dims_ - Eigen::Vector3i::Ones());
  // The part of neighbour (dx, dy, dz) that cells based in a brick reach.
  constexpr std::uint8_t kPartOf[2][2][2] = {{{kWhole, kFaceX}, {kFaceY, kEdgeXY}},
                                             {{kFaceZ, kEdgeXZ}, {kEdgeYZ, kCorner}}};
  for (int bz = lo.z(); bz <= hi.z(); ++bz)
    for (int by = lo.y(); by <= hi.y(); ++by)
      for (int bx = lo.x(); bx <= hi.x(); ++bx) {
        bool skip = true;
        for (int dz = 0; dz < 2; ++dz)
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx)
              if (contains(bx + dx, by + dy, bz + dz) &&
                  (negative_[index(bx + dx, by + dy, bz + dz)] & kPartOf[dz][dy][dx]))
                skip = false;
        skip_[index(bx, by, bz)] = skip ? 1 : 0;
      }
  const Eigen::Vector3i slo(lo.x() >> kSuperShift, lo.y() >> kSuperShift, lo.z() >> kSuperShift);
  const Eigen::Vector3i shi(hi.x() >> kSuperShift, hi.y() >> kSuperShift, hi.z() >> kSuperShift);
  constexpr int kS = 1 << kSuperShift;
  for (int sz = slo.z(); sz <= shi.z(); ++sz)
    for (int sy = slo.y(); sy <= shi.y(); ++sy)
      for (int sx = slo.x(); sx <= shi.x(); ++sx) {
        bool skip = true;
        for (int bz = sz * kS; bz < std::min((sz + 1) * kS, dims_.z()) && skip; ++bz)
          for (int by = sy * kS; by < std::min((sy + 1) * kS, dims_.y()) && skip; ++by)
            for (int bx = sx * kS; bx < std::min((sx + 1) * kS, dims_.x()) && skip; ++bx)
              skip = skip_[index(bx, by, bz)] != 0;
        super_skip_[(static_cast<std::size_t>(sz) * static_cast<std::size_t>(super_dims_.y()) +
                     static_cast<std::size_t>(sy)) *
                        static_cast<std::size_t>(super_dims_.x()) +
                    static_cast<std::size_t>(sx)] = skip ? 1 : 0;
      }
}

}  // namespace sf::pipe
