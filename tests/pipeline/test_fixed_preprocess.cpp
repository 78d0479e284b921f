// The fixed engine's preprocessing (PreprocessorU16, reduce_depth_u16, bilateral_u16): every SIMD
// path against the scalar path bit for bit, around the vector widths and at the saturation
// inputs, and the scalar path against the float reference within stated tolerances.
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "analytic_scene.hpp"
#include "fixedpoint/lut.hpp"
#include "pipeline/fixed/preprocess_u16.hpp"
#include "pipeline/preprocess.hpp"

namespace sf::pipe {
namespace {

constexpr SimdPath kSimdPaths[] = {SimdPath::sse41, SimdPath::avx2, SimdPath::neon};

std::string unavailable(SimdPath path) {
  return std::string("SIMD path ") + to_string(path) + " is not in this build or not on this CPU";
}

// A corner-scene frame in millimetres at w x h: surfaces, a ball edge, Kinect-like noise that
// grows with z^2, 2% holes.
DepthImage scene_frame_mm(int w, int h, unsigned seed) {
  const testing::CornerScene scene;
  Image<float> depth_m;
  scene.render(testing::small_motion(4.0, {1, 2, 0}, {0.05, -0.02, 0.0}), testing::test_intrinsics(w, h), depth_m);
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  DepthImage out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float z = depth_m.at(x, y);
      if (!(z > 0.0f) || uniform(rng) < 0.02f) continue;
      const float sigma_m = 0.0012f + 0.0019f * (z - 0.4f) * (z - 0.4f);
      out.at(x, y) = static_cast<std::uint16_t>(std::lround(1000.0f * (z + sigma_m * noise(rng))));
    }
  return out;
}

// Random millimetre samples with the values that sit on a rule's edges.
DepthImage edge_case_frame_mm(int w, int h, const ReduceU16Params& p, unsigned seed) {
  std::mt19937 rng(seed);
  const std::uint16_t specials[] = {0,
                                    65535,
                                    static_cast<std::uint16_t>(p.min_mm - 1),
                                    p.min_mm,
                                    p.max_mm,
                                    static_cast<std::uint16_t>(p.max_mm + 1),
                                    1000,
                                    static_cast<std::uint16_t>(1000 + p.max_diff_mm),
                                    static_cast<std::uint16_t>(1000 + p.max_diff_mm + 1),
                                    static_cast<std::uint16_t>(1000 - p.max_diff_mm)};
  std::uniform_int_distribution<int> pick(0, 9 + 6);
  std::uniform_int_distribution<int> any(300, 4000);
  DepthImage out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int k = pick(rng);
      out.at(x, y) = k < 10 ? specials[k] : static_cast<std::uint16_t>(any(rng));
    }
  return out;
}

ReduceU16Params default_reduce_params(int w, int h) {
  ReduceU16Params p;
  std::string error;
  EXPECT_TRUE(reduce_u16_params(PreprocessConfig{}, 2 * w, 2 * h, w, h, p, &error)) << error;
  return p;
}

BilateralU16Tables default_tables() {
  const PreprocessConfig c;
  BilateralU16Tables t;
  std::string error;
  EXPECT_TRUE(
      init_bilateral_u16_tables(c.bilateral_radius, c.bilateral_sigma_space_px, c.bilateral_sigma_depth_m, t, &error))
      << error;
  return t;
}

// ---- parameters -----------------------------------------------------------------------------

TEST(FixedPreprocessParams, CropLimitsKeepExactlyTheMillimetresTheFloatCropKeeps) {
  PreprocessConfig config;
  config.min_depth_m = 0.3f;
  config.max_depth_m = 4.0f;
  ReduceU16Params p;
  ASSERT_TRUE(reduce_u16_params(config, 640, 480, 320, 240, p));
  EXPECT_EQ(p.min_mm, 300);
  EXPECT_EQ(p.max_mm, 4000);
  EXPECT_EQ(p.max_diff_mm, 90);  // 3 sigma of 0.03 m
  const CropParams crop = crop_params(config);
  DepthImage one(1, 1);
  for (int mm = 0; mm <= 65535; ++mm) {
    one.at(0, 0) = static_cast<std::uint16_t>(mm);
    const bool keep_u16 = crop_u16_at(std::as_const(one).view(), 0, 0, p) != 0;
    const bool keep_float = crop_at(std::as_const(one).view(), 0, 0, crop) > 0.0f;
    ASSERT_EQ(keep_u16, keep_float) << mm << " mm";
  }
}

TEST(FixedPreprocessParams, RefusesDepthsPastWhatQuarterMillimetresHold) {
  PreprocessConfig config;
  config.max_depth_m = 20.0f;
  PreprocessorU16 pre;
  std::string error;
  EXPECT_FALSE(pre.init(config, 640, 480, 320, 240, &error));
  EXPECT_NE(error.find("preprocess.max_depth_m"), std::string::npos) << error;
  config.max_depth_m = 16.0f;
  EXPECT_TRUE(pre.init(config, 640, 480, 320, 240, &error)) << error;
}

TEST(FixedBilateralTables, WideSigmasGetACoarserStepAndAWeightShiftThatKeepsSumsInInt32) {
  BilateralU16Tables t;
  ASSERT_TRUE(init_bilateral_u16_tables(10, 50.0f, 1.0f, t));
  EXPECT_GT(t.range_shift, 0);
  EXPECT_GT(t.weight_shift, 1);
  EXPECT_LE(t.range_shift, kMaxBilateralRangeShift);
  // Entries are the fixedpoint LUT helper's Q1_15 weights as Q0.8, rounded.
  const fx::RangeWeightLut<kBilateralRangeLutSize> lut(1.0 * 1000.0 * kFilteredUnitsPerMm,
                                                       std::ldexp(1.0, t.range_shift));
  for (const int d : {0, 1, 7, 100, 4000, 12345, 30000, 65535})
    EXPECT_EQ(t.range[static_cast<std::size_t>(bilateral_range_index(d, t))], (lut.weight_raw(d) * 255 + 16383) / 32767)
        << d;
  const BilateralU16Tables defaults = default_tables();
  EXPECT_EQ(defaults.range[0], 255);
  EXPECT_EQ(defaults.range_shift, 3);  // 64 steps of 2 mm reach 3.5 sigma of 30 mm
  EXPECT_EQ(defaults.weight_shift, 1);
  BilateralU16Tables bad;
  std::string error;
  EXPECT_FALSE(init_bilateral_u16_tables(11, 4.5f, 0.03f, bad, &error));
  EXPECT_NE(error.find("bilateral_radius"), std::string::npos) << error;
}

// ---- block reduction ------------------------------------------------------------------------

// Every available SIMD path's reduce_depth_u16 of `in` equals the scalar path's; how many output
// pixels are valid.
int expect_every_path_reduces_like_scalar(const DepthImage& in, const ReduceU16Params& p, int w, int h) {
  DepthImage scalar(w, h), simd(w, h);
  EXPECT_TRUE(reduce_depth_u16(in.view(), p, scalar.view(), SimdPath::scalar));
  for (const SimdPath path : kSimdPaths) {
    if (!simd_path_available(path)) continue;
    simd.fill(1);
    EXPECT_TRUE(reduce_depth_u16(in.view(), p, simd.view(), path));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        EXPECT_EQ(simd.at(x, y), scalar.at(x, y)) << to_string(path) << " w " << w << " at " << x << "," << y;
  }
  int valid = 0;
  for (std::size_t i = 0; i < scalar.size(); ++i) valid += scalar.data()[i] != 0 ? 1 : 0;
  return valid;
}

TEST(FixedReduce, EverySimdPathEqualsScalarAroundTheVectorWidthWithEdgeValues) {
  for (const int w : {1, 3, 4, 5, 7, 8, 9, 15, 16, 17, 33}) {
    const int h = 5;
    ReduceU16Params p = default_reduce_params(w, h);
    // An ROI band on some widths, so blocks half inside it take the scalar rule.
    if (w % 2 == 1) {
      p.x_begin = 3;
      p.x_end = 2 * w - 1;
      p.y_begin = 1;
    }
    const DepthImage in = edge_case_frame_mm(2 * w, 2 * h, p, static_cast<unsigned>(w));
    expect_every_path_reduces_like_scalar(in, p, w, h);
  }
}

TEST(FixedReduce, EverySimdPathEqualsScalarForOneByOneBlocks) {
  // Compute size equal to the input's: the SIMD paths copy the cropped samples in a loop of
  // their own; with an ROI on some widths, and the range's edge values.
  for (const int w : {1, 7, 8, 9, 16, 17, 33}) {
    const int h = 5;
    ReduceU16Params p;
    std::string error;
    ASSERT_TRUE(reduce_u16_params(PreprocessConfig{}, w, h, w, h, p, &error)) << error;
    if (w % 2 == 1) {
      p.x_begin = 1;
      p.x_end = w - 1;
      p.y_begin = 1;
      p.y_end = h - 1;
    }
    const DepthImage in = edge_case_frame_mm(w, h, p, static_cast<unsigned>(w));
    const int valid = expect_every_path_reduces_like_scalar(in, p, w, h);
    if (w >= 8) {
      EXPECT_GT(valid, 0) << w;
    }
  }
}

TEST(FixedUndistort, EverySimdPathEqualsTheSharedLoopAroundTheVectorWidth) {
  // Maps with sources anywhere in the input (row 0 and the last row, column 0 and the last one)
  // and a quarter without a source; inputs with a row stride wider than the image; the extremes
  // of the depth range. And the refusals: another size, or the output as the input.
  for (const int w : {1, 7, 8, 9, 15, 16, 17, 33}) {
    const int h = 5, stride = w + 3;
    std::mt19937 rng(static_cast<unsigned>(w));
    std::vector<std::uint16_t> in_pixels(static_cast<std::size_t>(stride) * h);
    const std::uint16_t specials[] = {0, 1, 65535, 1000};
    for (std::uint16_t& d : in_pixels) d = specials[rng() % 4];
    const DepthView in{in_pixels.data(), w, h, stride};
    Image<SourcePixel> map(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (rng() % 4 != 0)
          map.at(x, y) = {static_cast<std::int16_t>(rng() % static_cast<unsigned>(w)),
                          static_cast<std::int16_t>(rng() % static_cast<unsigned>(h))};
    Image<std::uint16_t> want(w, h), got(w, h);
    ASSERT_TRUE(undistort_depth(in, std::as_const(map).view(), want.view()));
    for (const SimdPath path : kSimdPaths) {
      if (!simd_path_available(path)) continue;
      got.fill(7);
      ASSERT_TRUE(undistort_depth_u16(in, std::as_const(map).view(), got.view(), path)) << to_string(path);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          ASSERT_EQ(got.at(x, y), want.at(x, y)) << to_string(path) << " w " << w << " " << x << "," << y;
      Image<std::uint16_t> other(w + 1, h);
      EXPECT_FALSE(undistort_depth_u16(in, std::as_const(map).view(), other.view(), path));
      const ImageView<std::uint16_t> aliased{in_pixels.data(), w, h, stride};
      EXPECT_FALSE(undistort_depth_u16(in, std::as_const(map).view(), aliased, path));
    }
  }
}

TEST(FixedReduce, AllSaturatedOrAllEmptyBlocksAreInvalid) {
  for (const std::uint16_t value : {std::uint16_t{0}, std::uint16_t{65535}}) {
    const DepthImage in(34, 4, value);
    const ReduceU16Params p = default_reduce_params(17, 2);
    for (const SimdPath path : {SimdPath::scalar, SimdPath::sse41, SimdPath::avx2, SimdPath::neon}) {
      if (!simd_path_available(path)) continue;
      DepthImage out(17, 2, 7);
      ASSERT_TRUE(reduce_depth_u16(in.view(), p, out.view(), path));
      for (int x = 0; x < 17; ++x) EXPECT_EQ(out.at(x, 1), 0) << to_string(path) << " " << value;
    }
  }
}

TEST(FixedReduce, ScalarIsTheFloatReferenceToAQuarterMillimetre) {
  // Equal validity and |fixed - float| <= half a quarter millimetre, but for samples exactly on
  // the 3 sigma threshold, which the float comparison of metres may put either side.
  const int w = 64, h = 48;
  const PreprocessConfig config;
  ReduceU16Params p = default_reduce_params(w, h);
  const DepthImage in = edge_case_frame_mm(2 * w, 2 * h, p, 11);
  DepthImage fixed(w, h);
  ASSERT_TRUE(reduce_depth_u16(in.view(), p, fixed.view(), SimdPath::scalar));
  Image<float> cropped(2 * w, 2 * h), reference(w, h);
  ASSERT_TRUE(crop_depth_mm_to_m(in.view(), crop_params(config), cropped.view()));
  ASSERT_TRUE(downsample_depth(std::as_const(cropped).view(), config.bilateral_sigma_depth_m, reference.view()));
  int on_threshold = 0, checked = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      bool threshold_block = false;
      for (int v = 2 * y; v < 2 * y + 2; ++v)
        for (int u = 2 * x; u < 2 * x + 2; ++u)
          for (int vv = 2 * y; vv < 2 * y + 2; ++vv)
            for (int uu = 2 * x; uu < 2 * x + 2; ++uu)
              threshold_block |= std::abs(in.at(u, v) - in.at(uu, vv)) == p.max_diff_mm;
      if (threshold_block) {
        ++on_threshold;
        continue;
      }
      ++checked;
      const double ref_q = reference.at(x, y) * 1000.0 * kFilteredUnitsPerMm;
      ASSERT_EQ(fixed.at(x, y) == 0, reference.at(x, y) == 0.0f) << x << "," << y;
      ASSERT_NEAR(fixed.at(x, y), ref_q, 0.5 + 1e-3 * ref_q / 4000.0) << x << "," << y;
    }
  EXPECT_GT(checked, w * h / 2) << on_threshold << " blocks had a pair on the threshold";
}

// ---- bilateral_u16 --------------------------------------------------------------------------

// Quarter-millimetre input with the range table's edges: steps of exactly the last non-zero
// entry, one past the table, saturation, holes.
Image<std::uint16_t> bilateral_edge_input(int w, int h, const BilateralU16Tables& t, unsigned seed) {
  std::mt19937 rng(seed);
  const int edge = kBilateralRangeLutSize << t.range_shift;
  std::uniform_int_distribution<int> pick(0, 11);
  std::uniform_int_distribution<int> wiggle(-200, 200);
  Image<std::uint16_t> in(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int base = 8000;
      int v = base + wiggle(rng);
      switch (pick(rng)) {
        case 0: v = 0; break;
        case 1: v = 65535; break;
        case 2: v = base + edge - 1; break;
        case 3: v = base + edge; break;
        case 4: v = base + edge + 1; break;
        case 5: v = 1; break;
        case 6: v = 4 * 4000; break;  // max_depth
        default: break;
      }
      in.at(x, y) = static_cast<std::uint16_t>(v);
    }
  return in;
}

// The same integer formula with int64 sums: what bilateral_u16_at must give if nothing wraps.
std::uint16_t bilateral_wide(ImageView<const std::uint16_t> in, int x, int y, const BilateralU16Tables& t) {
  const std::int64_t c = in.at(x, y);
  if (c == 0) return 0;
  std::int64_t sw = 0, swd = 0;
  const int r = t.radius;
  for (int v = std::max(0, y - r); v <= std::min(in.height - 1, y + r); ++v)
    for (int u = std::max(0, x - r); u <= std::min(in.width - 1, x + r); ++u) {
      const std::int64_t d = in.at(u, v);
      if (d == 0) continue;
      const std::int64_t w =
          (static_cast<std::int64_t>(t.space[static_cast<std::size_t>((v - y + r) * (2 * r + 1) + (u - x + r))]) *
           t.range[static_cast<std::size_t>(bilateral_range_index(static_cast<std::int32_t>(d - c), t))]) >>
          t.weight_shift;
      sw += w;
      swd += w * (d - c);
    }
  const double q = std::nearbyint(static_cast<double>(swd) / static_cast<double>(sw));
  return static_cast<std::uint16_t>(std::clamp<double>(static_cast<double>(c) + q, 0, 65535));
}

TEST(FixedBilateral, EverySimdPathEqualsScalarAroundTheVectorWidthWithEdgeValues) {
  const BilateralU16Tables t = default_tables();
  const int r = t.radius;
  // Interior widths (width - 2r) around the NEON (4) and AVX2 (8) widths, and narrower than a window.
  for (const int interior : {-2, 0, 1, 3, 4, 5, 7, 8, 9, 16, 17}) {
    const int w = std::max(1, interior + 2 * r), h = 2 * r + 3;
    const Image<std::uint16_t> in = bilateral_edge_input(w, h, t, static_cast<unsigned>(w));
    Image<std::uint16_t> scalar(w, h), simd(w, h);
    ASSERT_TRUE(bilateral_u16(in.view(), t, scalar.view(), SimdPath::scalar));
    for (const SimdPath path : kSimdPaths) {
      if (!simd_path_available(path)) continue;
      simd.fill(1);
      ASSERT_TRUE(bilateral_u16(in.view(), t, simd.view(), path));
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          ASSERT_EQ(simd.at(x, y), scalar.at(x, y)) << to_string(path) << " w " << w << " at " << x << "," << y;
    }
  }
}

TEST(FixedBilateral, EverySimdPathEqualsScalarAtEveryRadiusAndBorder) {
  // Every radius (NEON unrolls some and loops for the others), widths around its 16-pixel step
  // (the last step overlaps), images lower than a window (rows clipped at the top and bottom),
  // and two inputs: the edge values (with samples of 1, near enough to 0 that a hole would get
  // a weight unless tested) and deep samples only (where NEON leaves the hole test out).
  int ran = 0;
  for (int r = 0; r <= kMaxBilateralRadius; ++r) {
    BilateralU16Tables t;
    ASSERT_TRUE(init_bilateral_u16_tables(r, 4.5f, 0.03f, t));
    for (const int w : {15, 16, 17, 31, 32, 33, 47}) {
      for (const int h : {1, 2 * r + 2}) {
        for (const bool deep : {false, true}) {
          Image<std::uint16_t> in = bilateral_edge_input(w, h, t, static_cast<unsigned>(w * 31 + r));
          if (deep)
            for (std::size_t i = 0; i < in.size(); ++i)
              if (in.data()[i] != 0 && in.data()[i] < 4000) in.data()[i] = 0;
          Image<std::uint16_t> scalar(w, h), simd(w, h);
          ASSERT_TRUE(bilateral_u16(in.view(), t, scalar.view(), SimdPath::scalar));
          for (const SimdPath path : kSimdPaths) {
            if (!simd_path_available(path)) continue;
            ++ran;
            simd.fill(1);
            ASSERT_TRUE(bilateral_u16(in.view(), t, simd.view(), path));
            for (int y = 0; y < h; ++y)
              for (int x = 0; x < w; ++x)
                ASSERT_EQ(simd.at(x, y), scalar.at(x, y)) << to_string(path) << " r " << r << " w " << w << " h " << h
                                                          << (deep ? " deep" : "") << " at " << x << "," << y;
          }
        }
      }
    }
  }
  if (ran == 0) GTEST_SKIP() << unavailable(SimdPath::avx2) << "; neither is " << to_string(SimdPath::neon);
}

TEST(FixedBilateral, EveryPathAvailableOrSkippedSayingWhy) {
  const BilateralU16Tables t = default_tables();
  const Image<std::uint16_t> in = bilateral_edge_input(40, 12, t, 3);
  Image<std::uint16_t> scalar(40, 12), simd(40, 12);
  ASSERT_TRUE(bilateral_u16(in.view(), t, scalar.view(), SimdPath::scalar));
  int ran = 0;
  for (const SimdPath path : kSimdPaths) {
    if (!simd_path_available(path)) continue;
    ASSERT_TRUE(bilateral_u16(in.view(), t, simd.view(), path));
    for (std::size_t i = 0; i < simd.size(); ++i) ASSERT_EQ(simd.data()[i], scalar.data()[i]) << to_string(path);
    ++ran;
  }
  if (ran == 0) GTEST_SKIP() << unavailable(SimdPath::avx2) << "; neither is " << to_string(SimdPath::neon);
}

TEST(FixedBilateral, Int32SumsEqualInt64SumsAtTheWidestSettings) {
  // Radius 10, 1 m range sigma, a 65535 / 4 checkerboard with a ramp: the largest weights times
  // the largest differences the tables let through.
  BilateralU16Tables t;
  ASSERT_TRUE(init_bilateral_u16_tables(10, 50.0f, 1.0f, t));
  const int w = 45, h = 25;
  Image<std::uint16_t> in(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      in.at(x, y) = static_cast<std::uint16_t>((x + y) % 2 == 0 ? 65535 - 97 * x : 4 + 1499 * y);
  for (const SimdPath path : {SimdPath::scalar, SimdPath::sse41, SimdPath::avx2, SimdPath::neon}) {
    if (!simd_path_available(path)) continue;
    Image<std::uint16_t> out(w, h);
    ASSERT_TRUE(bilateral_u16(in.view(), t, out.view(), path));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        ASSERT_NEAR(out.at(x, y), bilateral_wide(in.view(), x, y, t), 1) << to_string(path) << " " << x << "," << y;
  }
}

TEST(FixedBilateral, WithinOneQuarterMillimetreOfTheFloatFilterForNearlyAllPixels) {
  // The reference filter on the same depths in metres. Differences come from the Q0.8 weights,
  // the 2 mm range step and the rounded output; they are largest where neighbours sit on the
  // range weight's slope (edges). Measured on this frame: 98.9% within one unit, worst 2.03
  // units (0.51 mm), against a Kinect noise of 2 mm at 1 m.
  const int w = 160, h = 120;
  const DepthImage frame = scene_frame_mm(2 * w, 2 * h, 5);
  ReduceU16Params p = default_reduce_params(w, h);
  Image<std::uint16_t> depth_q(w, h), fixed(w, h);
  ASSERT_TRUE(reduce_depth_u16(frame.view(), p, depth_q.view(), SimdPath::scalar));
  const BilateralU16Tables t = default_tables();
  ASSERT_TRUE(bilateral_u16(std::as_const(depth_q).view(), t, fixed.view(), SimdPath::scalar));
  Image<float> depth_m(w, h), reference(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) depth_m.at(x, y) = static_cast<float>(depth_q.at(x, y)) * kFilteredMetresPerUnit;
  ASSERT_TRUE(bilateral_filter(std::as_const(depth_m).view(), bilateral_params(PreprocessConfig{}), reference.view()));
  int valid = 0, within_one = 0;
  double worst = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      ASSERT_EQ(fixed.at(x, y) == 0, reference.at(x, y) == 0.0f);
      if (fixed.at(x, y) == 0) continue;
      ++valid;
      const double diff = std::abs(fixed.at(x, y) - reference.at(x, y) / kFilteredMetresPerUnit);
      within_one += diff <= 1.0 ? 1 : 0;
      worst = std::max(worst, diff);
    }
  ASSERT_GT(valid, w * h / 2);
  EXPECT_GE(within_one, valid * 98 / 100) << "worst " << worst << " units";
  EXPECT_LE(worst, 3.0);
}

// ---- PreprocessorU16 ------------------------------------------------------------------------

struct Both {
  Preprocessor reference;
  PreprocessorU16 fixed;
};

void init_both(Both& both, const PreprocessConfig& config, const Intrinsics* lens = nullptr) {
  std::string error;
  ASSERT_TRUE(both.reference.init(config, 640, 480, 320, 240, &error)) << error;
  ASSERT_TRUE(both.fixed.init(config, 640, 480, 320, 240, &error)) << error;
  if (lens != nullptr) {
    ASSERT_TRUE(both.reference.set_lens(*lens, &error)) << error;
    ASSERT_TRUE(both.fixed.set_lens(*lens, &error)) << error;
  }
}

// depth_mm() to the float depth_m() within half a millimetre, filtered() to filtered_m() within a
// quarter millimetre for 98% of pixels (see the bilateral test above); validity equal but for blocks with a pair on the
// 3 sigma threshold (a few in a thousand).
void expect_like_reference(const Both& both, const char* what) {
  const Image<float>& ref_depth = both.reference.depth_m();
  const Image<float>& ref_filtered = both.reference.filtered_m();
  const Image<std::uint16_t>& depth_mm = both.fixed.depth_mm();
  const Image<std::uint16_t>& filtered = both.fixed.filtered();
  int valid = 0, validity_differs = 0, depth_off = 0, filtered_within_one = 0;
  for (std::size_t i = 0; i < depth_mm.size(); ++i) {
    const bool fixed_valid = depth_mm.data()[i] != 0;
    if (fixed_valid != (ref_depth.data()[i] > 0.0f)) {
      ++validity_differs;
      continue;
    }
    if (!fixed_valid) continue;
    ++valid;
    depth_off += std::abs(depth_mm.data()[i] - ref_depth.data()[i] * 1000.0) > 0.5 + 1e-3 ? 1 : 0;
    filtered_within_one +=
        std::abs(filtered.data()[i] - ref_filtered.data()[i] / kFilteredMetresPerUnit) <= 1.0 ? 1 : 0;
  }
  EXPECT_GT(valid, static_cast<int>(depth_mm.size()) / 2) << what;
  EXPECT_LE(validity_differs, valid / 200) << what;
  EXPECT_LE(depth_off, valid / 200) << what;
  EXPECT_GE(filtered_within_one, valid * 98 / 100) << what;
}

TEST(PreprocessorU16, MatchesTheFloatPreprocessorOnASceneFrame) {
  Both both;
  init_both(both, PreprocessConfig{});
  const DepthImage frame = scene_frame_mm(640, 480, 1);
  ASSERT_TRUE(both.reference.run(frame.view()));
  ASSERT_TRUE(both.fixed.run(frame.view(), SimdPath::scalar));
  expect_like_reference(both, "default config");
}

TEST(PreprocessorU16, MatchesTheFloatPreprocessorWithLensRoiCloseAndErode) {
  PreprocessConfig config;
  config.roi_left = 6;
  config.roi_top = 3;
  config.roi_right = 9;
  config.roi_bottom = 4;
  config.morph_close_radius = 1;
  config.erode_radius = 1;
  Intrinsics lens = testing::test_intrinsics(640, 480);
  lens.distortion = {0.26f, -0.95f, -0.005f, 0.003f, 1.16f};  // TUM fr1
  Both both;
  init_both(both, config, &lens);
  ASSERT_TRUE(both.fixed.undistorting());
  const DepthImage frame = scene_frame_mm(640, 480, 2);
  ASSERT_TRUE(both.reference.run(frame.view()));
  ASSERT_TRUE(both.fixed.run(frame.view(), SimdPath::scalar));
  expect_like_reference(both, "lens, ROI, close, erode");
}

TEST(PreprocessorU16, EverySimdPathGivesTheScalarPathsOutputs) {
  PreprocessConfig config;
  config.roi_left = 5;  // odd: a block column half in the ROI
  PreprocessorU16 scalar, simd;
  ASSERT_TRUE(scalar.init(config, 640, 480, 320, 240));
  ASSERT_TRUE(simd.init(config, 640, 480, 320, 240));
  const DepthImage frame = scene_frame_mm(640, 480, 3);
  ASSERT_TRUE(scalar.run(frame.view(), SimdPath::scalar));
  int ran = 0;
  for (const SimdPath path : kSimdPaths) {
    if (!simd_path_available(path)) continue;
    ++ran;
    ASSERT_TRUE(simd.run(frame.view(), path));
    for (std::size_t i = 0; i < scalar.depth_mm().size(); ++i) {
      ASSERT_EQ(simd.depth_mm().data()[i], scalar.depth_mm().data()[i]) << to_string(path) << " " << i;
      ASSERT_EQ(simd.filtered().data()[i], scalar.filtered().data()[i]) << to_string(path) << " " << i;
    }
  }
  if (ran == 0) GTEST_SKIP() << "no SIMD path: " << unavailable(SimdPath::avx2);
}

TEST(PreprocessorU16, AFrameOfTheWrongSizeLeavesBothOutputsInvalid) {
  PreprocessorU16 pre;
  ASSERT_TRUE(pre.init(PreprocessConfig{}, 640, 480, 320, 240));
  const DepthImage good = scene_frame_mm(640, 480, 4);
  ASSERT_TRUE(pre.run(good.view(), SimdPath::scalar));
  const DepthImage wrong(320, 240, 1000);
  EXPECT_FALSE(pre.run(wrong.view(), SimdPath::scalar));
  for (std::size_t i = 0; i < pre.depth_mm().size(); ++i) {
    ASSERT_EQ(pre.depth_mm().data()[i], 0);
    ASSERT_EQ(pre.filtered().data()[i], 0);
  }
  EXPECT_GT(pre.memory_bytes(), 3u * 320u * 240u * sizeof(std::uint16_t));
}

}  // namespace
}  // namespace sf::pipe
