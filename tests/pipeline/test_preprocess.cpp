// Depth preprocessing (float reference): crop, block reduction, close/erode, bilateral, and the
// Preprocessor that chains them without allocating.
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <random>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "pipeline/preprocess.hpp"
#include "pipeline/pyramid.hpp"

// ---- allocation counter ---------------------------------------------------------------------
// Replaces global operator new/delete for this test binary. It only counts on the thread that
// armed it, inside an AllocationCounter's lifetime, so other tests in the binary are unaffected.
namespace {
std::atomic<long> g_allocations{0};
thread_local bool t_count_allocations = false;

void* counted_malloc(std::size_t size) noexcept {
  if (t_count_allocations) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
// Out of line, so that the compiler does not see free() meet a pointer from operator new and warn.
[[gnu::noinline]] void counted_free(void* p) noexcept { std::free(p); }

class AllocationCounter {
 public:
  AllocationCounter() {
    g_allocations.store(0);
    t_count_allocations = true;
  }
  ~AllocationCounter() { t_count_allocations = false; }
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  long count() const { return g_allocations.load(); }
};
}  // namespace

void* operator new(std::size_t size) {
  if (void* p = counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  if (void* p = counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return counted_malloc(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return counted_malloc(size); }
void operator delete(void* p) noexcept { counted_free(p); }
void operator delete[](void* p) noexcept { counted_free(p); }
void operator delete(void* p, std::size_t) noexcept { counted_free(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { counted_free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { counted_free(p); }

namespace sf::pipe {
namespace {

constexpr float kSigmaDepth = 0.03f;  // the config default; 3 sigma = 9 cm

Image<float> constant_image(int width, int height, float depth_m) { return Image<float>(width, height, depth_m); }

// A view with stride == width of a const image.
ImageView<const float> cview(const Image<float>& image) { return image.view(); }

// ---- a. crop ------------------------------------------------------------------------------

TEST(PreprocessCrop, KeepsSamplesInsideInclusiveRangeAndConvertsToMetres) {
  const std::uint16_t samples_mm[] = {0, 1, 299, 300, 301, 1234, 3999, 4000, 4001, 65535};
  const int n = static_cast<int>(std::size(samples_mm));
  DepthImage in(n, 1);
  for (int i = 0; i < n; ++i) in.at(i, 0) = samples_mm[i];
  Image<float> out(n, 1, -1.0f);
  CropParams params;
  params.min_depth_m = 0.3f;
  params.max_depth_m = 4.0f;
  ASSERT_TRUE(crop_depth_mm_to_m(std::as_const(in).view(), params, out.view()));
  for (int i = 0; i < n; ++i) {
    const double metres = samples_mm[i] / 1000.0;
    const bool keep = samples_mm[i] >= 300 && samples_mm[i] <= 4000;
    // The float nearest to mm / 1000, or 0.
    EXPECT_EQ(out.at(i, 0), keep ? static_cast<float>(metres) : 0.0f) << samples_mm[i] << " mm";
  }
  EXPECT_EQ(out.at(3, 0), 0.3f);  // the boundary sample survives the mm -> m rounding
}

TEST(PreprocessCrop, RoiBandsBecomeInvalidAndTheRestIsKept) {
  const int w = 11, h = 9;
  DepthImage in(w, h, 1500);
  CropParams params{0.3f, 4.0f, /*left*/ 2, /*top*/ 1, /*right*/ 3, /*bottom*/ 2};
  Image<float> out(w, h, -1.0f);
  ASSERT_TRUE(crop_depth_mm_to_m(std::as_const(in).view(), params, out.view()));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool inside = x >= 2 && x < w - 3 && y >= 1 && y < h - 2;
      EXPECT_EQ(out.at(x, y), inside ? 1.5f : 0.0f) << x << "," << y;
    }
}

TEST(PreprocessCrop, RespectsInputStride) {
  // A 3x2 window of a 5-wide buffer: the padding columns must not be read as pixels.
  const std::uint16_t buffer[] = {1000, 2000, 3000, 9, 9, 1100, 2100, 3100, 9, 9};
  const DepthView in{buffer, 3, 2, 5};
  Image<float> out(3, 2);
  ASSERT_TRUE(crop_depth_mm_to_m(in, CropParams{0.3f, 4.0f}, out.view()));
  EXPECT_EQ(out.at(0, 1), 1.1f);
  EXPECT_EQ(out.at(2, 1), 3.1f);
}

// ---- b. downsample ------------------------------------------------------------------------

TEST(PreprocessDownsample, ConstantIsExactForSeveralFactors) {
  const float depth = 1.2345f;
  const int factors[][2] = {{1, 1}, {2, 2}, {3, 2}, {1, 4}};
  for (const auto& f : factors) {
    const Image<float> in = constant_image(6 * f[0], 4 * f[1], depth);
    Image<float> out(6, 4, -1.0f);
    ASSERT_TRUE(downsample_depth(cview(in), kSigmaDepth, out.view()));
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 6; ++x) EXPECT_EQ(out.at(x, y), depth) << f[0] << "x" << f[1];
  }
}

TEST(PreprocessDownsample, LinearRampGivesTheRampAtTheBlockCentre) {
  // Dyadic slopes so every sum is exact in float; each block spans well under 3 sigma.
  const auto ramp = [](double x, double y) { return 1.0 + x / 64.0 + y / 128.0; };
  const int factors[][2] = {{2, 2}, {2, 3}, {4, 2}};
  const int w = 5, h = 4;
  for (const auto& [fx, fy] : factors) {
    Image<float> in(w * fx, h * fy);
    for (int y = 0; y < in.height(); ++y)
      for (int x = 0; x < in.width(); ++x) in.at(x, y) = static_cast<float>(ramp(x, y));
    Image<float> out(w, h);
    ASSERT_TRUE(downsample_depth(cview(in), kSigmaDepth, out.view()));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double centre_x = x * fx + (fx - 1) / 2.0;
        const double centre_y = y * fy + (fy - 1) / 2.0;
        EXPECT_EQ(out.at(x, y), static_cast<float>(ramp(centre_x, centre_y)))
            << fx << "x" << fy << " block " << x << "," << y;
      }
  }
}

TEST(PreprocessDownsample, DepthStepStaysAStep) {
  // A vertical step at an odd column (inside 2x2 blocks) and a diagonal one.
  const int w = 16, h = 12;
  for (int pattern = 0; pattern < 2; ++pattern) {
    Image<float> in(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool near_side = pattern == 0 ? x < 7 : x + y < 13;
        in.at(x, y) = near_side ? 0.5f : 1.5f;
      }
    Image<float> out(w / 2, h / 2);
    ASSERT_TRUE(downsample_depth(cview(in), kSigmaDepth, out.view()));
    for (int y = 0; y < h / 2; ++y)
      for (int x = 0; x < w / 2; ++x) {
        const float d = out.at(x, y);
        EXPECT_TRUE(d == 0.5f || d == 1.5f) << "pattern " << pattern << " at " << x << "," << y << ": " << d;
        // Blocks wholly on one side keep that side's value.
        const float a = in.at(2 * x, 2 * y), b = in.at(2 * x + 1, 2 * y + 1);
        const float c = in.at(2 * x + 1, 2 * y), e = in.at(2 * x, 2 * y + 1);
        if (a == b && a == c && a == e) {
          EXPECT_EQ(d, a);
        }
      }
  }
}

TEST(PreprocessDownsample, MajorityOfBlockWinsAndOutlierIsLeftOut) {
  Image<float> in(2, 2, 1.0f);
  in.at(1, 1) = 2.0f;  // a flying pixel, far beyond 3 sigma
  Image<float> out(1, 1);
  ASSERT_TRUE(downsample_depth(cview(in), kSigmaDepth, out.view()));
  EXPECT_EQ(out.at(0, 0), 1.0f);

  in.at(1, 1) = 1.08f;  // within 3 sigma: averaged in
  ASSERT_TRUE(downsample_depth(cview(in), kSigmaDepth, out.view()));
  EXPECT_FLOAT_EQ(out.at(0, 0), (3.0f + 1.08f) / 4.0f);
}

TEST(PreprocessDownsample, AveragesOnlyValidSamplesAndEmptyBlockIsInvalid) {
  Image<float> in(4, 2, 0.0f);
  in.at(0, 0) = 1.0f;
  in.at(1, 1) = 1.0625f;  // block 0: two valid samples
  Image<float> out(2, 1, -1.0f);
  ASSERT_TRUE(downsample_depth(cview(in), kSigmaDepth, out.view()));
  EXPECT_EQ(out.at(0, 0), 1.03125f);
  EXPECT_EQ(out.at(1, 0), 0.0f);
}

TEST(PreprocessDownsample, RefusesNonIntegerFactor) {
  const Image<float> in = constant_image(10, 6, 1.0f);
  Image<float> out(4, 3, -1.0f);
  EXPECT_FALSE(downsample_depth(cview(in), kSigmaDepth, out.view()));
  EXPECT_EQ(out.at(0, 0), -1.0f);  // nothing written
}

// ---- c. close / erode ---------------------------------------------------------------------

TEST(PreprocessClose, FillsOnePixelHoleWithTheMeanOfItsWindow) {
  const int w = 7, h = 7;
  Image<float> in(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) in.at(x, y) = 1.0f + 0.125f * static_cast<float>(x);
  in.at(3, 3) = 0.0f;
  Image<float> out(w, h);
  Image<std::uint8_t> mask(w, h);
  ASSERT_TRUE(morph_close(cview(in), 1, mask.view(), out.view()));
  EXPECT_EQ(out.at(3, 3), 1.0f + 0.125f * 3.0f);  // symmetric neighbours of a ramp
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (x != 3 || y != 3) {
        EXPECT_EQ(out.at(x, y), in.at(x, y)) << x << "," << y;
      }
}

TEST(PreprocessClose, LeavesHolesWiderThanTheWindow) {
  const int w = 9, h = 9;
  Image<float> in = constant_image(w, h, 2.0f);
  for (int y = 3; y <= 5; ++y)
    for (int x = 3; x <= 5; ++x) in.at(x, y) = 0.0f;  // a 3x3 hole
  Image<float> out(w, h);
  Image<std::uint8_t> mask(w, h);
  ASSERT_TRUE(morph_close(cview(in), 1, mask.view(), out.view()));  // 3x3 window: hole stays
  for (int y = 3; y <= 5; ++y)
    for (int x = 3; x <= 5; ++x) EXPECT_EQ(out.at(x, y), 0.0f) << x << "," << y;
  ASSERT_TRUE(morph_close(cview(in), 2, mask.view(), out.view()));  // 5x5 window: filled
  for (int y = 3; y <= 5; ++y)
    for (int x = 3; x <= 5; ++x) EXPECT_EQ(out.at(x, y), 2.0f) << x << "," << y;
}

TEST(PreprocessClose, DoesNotGrowTheImageOutline) {
  // Valid only in the left half: closing must not extend it into the empty right half.
  const int w = 8, h = 5;
  Image<float> in(w, h, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 4; ++x) in.at(x, y) = 1.0f;
  Image<float> out(w, h);
  Image<std::uint8_t> mask(w, h);
  ASSERT_TRUE(morph_close(cview(in), 1, mask.view(), out.view()));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) EXPECT_EQ(out.at(x, y), x < 4 ? 1.0f : 0.0f) << x << "," << y;
}

TEST(PreprocessClose, NeverFillsInFromTheImageBorder) {
  // A one-pixel band cut at the left border (an ROI band) stays cut at any radius.
  const int w = 9, h = 7;
  Image<float> in = constant_image(w, h, 1.0f);
  for (int y = 0; y < h; ++y) in.at(0, y) = 0.0f;
  Image<float> out(w, h);
  Image<std::uint8_t> mask(w, h);
  for (int r = 1; r <= 3; ++r) {
    ASSERT_TRUE(morph_close(cview(in), r, mask.view(), out.view()));
    for (int y = 0; y < h; ++y) {
      EXPECT_EQ(out.at(0, y), 0.0f) << "r " << r << " row " << y;
      EXPECT_EQ(out.at(1, y), 1.0f) << "r " << r << " row " << y;
    }
  }
}

TEST(PreprocessErode, RemovesTheRingAroundAHole) {
  const int w = 11, h = 11;
  Image<float> in = constant_image(w, h, 1.0f);
  in.at(5, 5) = 0.0f;
  Image<float> out(w, h);
  for (int r = 1; r <= 2; ++r) {
    ASSERT_TRUE(erode_invalid(cview(in), r, out.view()));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool near_hole = std::abs(x - 5) <= r && std::abs(y - 5) <= r;
        EXPECT_EQ(out.at(x, y), near_hole ? 0.0f : 1.0f) << "r " << r << " at " << x << "," << y;
      }
  }
}

TEST(PreprocessErode, ImageBorderIsNotAHole) {
  const Image<float> in = constant_image(6, 4, 1.0f);
  Image<float> out(6, 4);
  ASSERT_TRUE(erode_invalid(cview(in), 2, out.view()));
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x) EXPECT_EQ(out.at(x, y), 1.0f);
}

// ---- d. bilateral -------------------------------------------------------------------------

BilateralParams default_bilateral() { return bilateral_params(PreprocessConfig{}); }

TEST(PreprocessBilateral, ConstantImageIsExactAndHolesStayHoles) {
  const int w = 12, h = 10;
  Image<float> in = constant_image(w, h, 1.337f);
  in.at(4, 4) = 0.0f;
  in.at(0, 9) = 0.0f;
  in.at(7, 2) = 0.0f;
  Image<float> out(w, h, -1.0f);
  ASSERT_TRUE(bilateral_filter(cview(in), default_bilateral(), out.view()));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) EXPECT_EQ(out.at(x, y), in.at(x, y)) << x << "," << y;
}

TEST(PreprocessBilateral, KeepsADepthStep) {
  // The 0.5 m / 1.5 m step, and a 15 cm one (5 sigma_depth): each side within 1 mm.
  const int w = 16, h = 8;
  const float steps[][2] = {{0.5f, 1.5f}, {1.0f, 1.15f}};
  for (const auto& s : steps) {
    Image<float> in(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) in.at(x, y) = x < w / 2 ? s[0] : s[1];
    Image<float> out(w, h);
    ASSERT_TRUE(bilateral_filter(cview(in), default_bilateral(), out.view()));
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        EXPECT_NEAR(out.at(x, y), in.at(x, y), 0.001f) << s[0] << "/" << s[1] << " at " << x << "," << y;
  }
}

// A tilted plane plus Gaussian noise (sigma 3 mm, well below sigma_depth, so the range kernel is
// nearly 1), with every 17th pixel a hole.
struct NoisyPlane {
  static constexpr int kSize = 96;
  Image<float> clean{kSize, kSize};
  Image<float> noisy{kSize, kSize};
  NoisyPlane() {
    std::mt19937 rng(12345);
    std::normal_distribution<float> noise(0.0f, 0.003f);
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        clean.at(x, y) = 1.2f + 0.002f * static_cast<float>(x) + 0.001f * static_cast<float>(y);
        noisy.at(x, y) = (x + kSize * y) % 17 == 0 ? 0.0f : clean.at(x, y) + noise(rng);
      }
  }
  // RMS of (image - clean) over valid pixels at least `margin` from the border.
  double residual_rms(const Image<float>& image, int margin) const {
    double sum = 0;
    int n = 0;
    for (int y = margin; y < kSize - margin; ++y)
      for (int x = margin; x < kSize - margin; ++x)
        if (image.at(x, y) > 0.0f) {
          const double e = static_cast<double>(image.at(x, y)) - static_cast<double>(clean.at(x, y));
          sum += e * e;
          ++n;
        }
    return std::sqrt(sum / n);
  }
};

TEST(PreprocessBilateral, ReducesNoiseOfAPlaneAtLeastFivefold) {
  // Stated factor: >= 5x with the default 7x7 window and sigma_space 4.5 px; the spatial
  // weights alone predict sum(w) / sqrt(sum(w^2)) = 6.95 (fewer with the holes).
  const NoisyPlane plane;
  Image<float> out(NoisyPlane::kSize, NoisyPlane::kSize);
  const BilateralParams params = default_bilateral();
  ASSERT_TRUE(bilateral_filter(cview(plane.noisy), params, out.view()));
  const double before = plane.residual_rms(plane.noisy, params.radius);
  const double after = plane.residual_rms(out, params.radius);
  EXPECT_GT(before, 0.0025);
  EXPECT_GE(before / after, 5.0) << "before " << before << " after " << after;
}

TEST(PreprocessBilateral, InvalidPixelsStayInvalidAndValidOnesStayValid) {
  const NoisyPlane plane;
  Image<float> out(NoisyPlane::kSize, NoisyPlane::kSize);
  ASSERT_TRUE(bilateral_filter(cview(plane.noisy), default_bilateral(), out.view()));
  for (int y = 0; y < NoisyPlane::kSize; ++y)
    for (int x = 0; x < NoisyPlane::kSize; ++x) {
      if (plane.noisy.at(x, y) == 0.0f) {
        EXPECT_EQ(out.at(x, y), 0.0f) << x << "," << y;
      } else {
        EXPECT_GT(out.at(x, y), 0.0f) << x << "," << y;
      }
    }
}

TEST(PreprocessBilateral, InvalidNeighboursContributeNothing) {
  // A lone valid pixel among holes is its own only sample.
  Image<float> in(5, 5, 0.0f);
  in.at(2, 2) = 0.75f;
  Image<float> out(5, 5);
  ASSERT_TRUE(bilateral_filter(cview(in), default_bilateral(), out.view()));
  EXPECT_EQ(out.at(2, 2), 0.75f);
}

// ---- Preprocessor -------------------------------------------------------------------------

TEST(Preprocessor, InitRejectsNonIntegerFactorNamingTheField) {
  Preprocessor pre;
  std::string error;
  EXPECT_FALSE(pre.init(PreprocessConfig{}, 640, 480, 300, 240, &error));
  EXPECT_NE(error.find("compute.width"), std::string::npos) << error;
  EXPECT_FALSE(pre.init(PreprocessConfig{}, 640, 480, 320, 200, &error));
  EXPECT_NE(error.find("compute.height"), std::string::npos) << error;
  EXPECT_TRUE(pre.init(PreprocessConfig{}, 640, 480, 320, 240, &error)) << error;
  EXPECT_EQ(pre.compute_width(), 320);
  EXPECT_EQ(pre.compute_height(), 240);
}

TEST(Preprocessor, InitRejectsBadConfigNamingTheField) {
  struct Case {
    const char* field;
    void (*spoil)(PreprocessConfig&);
  };
  const Case cases[] = {
      {"max_depth_m", [](PreprocessConfig& c) { c.max_depth_m = c.min_depth_m; }},
      {"min_depth_m", [](PreprocessConfig& c) { c.min_depth_m = -0.1f; }},
      {"roi_left + roi_right", [](PreprocessConfig& c) { c.roi_left = c.roi_right = 320; }},
      {"roi_top + roi_bottom", [](PreprocessConfig& c) { c.roi_bottom = 480; }},
      {"morph_close_radius", [](PreprocessConfig& c) { c.morph_close_radius = -1; }},
      {"erode_radius", [](PreprocessConfig& c) { c.erode_radius = -2; }},
      {"bilateral_radius", [](PreprocessConfig& c) { c.bilateral_radius = -1; }},
      {"bilateral_sigma_space_px", [](PreprocessConfig& c) { c.bilateral_sigma_space_px = 0.0f; }},
      {"bilateral_sigma_depth_m", [](PreprocessConfig& c) { c.bilateral_sigma_depth_m = std::nanf(""); }},
  };
  for (const Case& c : cases) {
    PreprocessConfig config;
    c.spoil(config);
    Preprocessor pre;
    std::string error;
    EXPECT_FALSE(pre.init(config, 640, 480, 320, 240, &error)) << c.field;
    EXPECT_NE(error.find(c.field), std::string::npos) << c.field << ": " << error;
  }
}

// A small frame with a depth step, holes, out-of-range samples and noise.
DepthImage test_frame(int w, int h) {
  DepthImage frame(w, h);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> noise(-4, 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int mm = (x < w / 2 ? 900 : 1600) + noise(rng);
      if ((x * 7 + y * 3) % 23 == 0) mm = 0;  // scattered holes
      if (x == 5 && y > 4) mm = 5000;         // beyond max_depth
      frame.at(x, y) = static_cast<std::uint16_t>(mm);
    }
  return frame;
}

PreprocessConfig all_stages_config() {
  PreprocessConfig config;
  config.roi_left = 2;
  config.roi_bottom = 2;
  config.morph_close_radius = 1;
  config.erode_radius = 1;
  return config;
}

TEST(Preprocessor, RunEqualsTheStageFunctionsInOrder) {
  const int iw = 32, ih = 24, cw = 16, ch = 12;
  const PreprocessConfig config = all_stages_config();
  Preprocessor pre;
  std::string error;
  ASSERT_TRUE(pre.init(config, iw, ih, cw, ch, &error)) << error;
  const DepthImage frame = test_frame(iw, ih);
  ASSERT_TRUE(pre.run(frame.view()));

  Image<float> cropped(iw, ih), reduced(cw, ch), closed(cw, ch), eroded(cw, ch), filtered(cw, ch);
  Image<std::uint8_t> mask(cw, ch);
  ASSERT_TRUE(crop_depth_mm_to_m(frame.view(), crop_params(config), cropped.view()));
  ASSERT_TRUE(downsample_depth(cview(cropped), config.bilateral_sigma_depth_m, reduced.view()));
  ASSERT_TRUE(morph_close(cview(reduced), config.morph_close_radius, mask.view(), closed.view()));
  ASSERT_TRUE(erode_invalid(cview(closed), config.erode_radius, eroded.view()));
  ASSERT_TRUE(bilateral_filter(cview(eroded), bilateral_params(config), filtered.view()));

  int valid = 0;
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      EXPECT_EQ(pre.depth_m().at(x, y), eroded.at(x, y)) << x << "," << y;
      EXPECT_EQ(pre.filtered_m().at(x, y), filtered.at(x, y)) << x << "," << y;
      valid += eroded.at(x, y) > 0.0f ? 1 : 0;
    }
  EXPECT_GT(valid, cw * ch / 4);  // the frame is not trivially empty
  EXPECT_LT(valid, cw * ch);      // and the ROI and erosion did something
}

TEST(Preprocessor, RunRefusesAFrameOfTheWrongSize) {
  Preprocessor pre;
  ASSERT_TRUE(pre.init(PreprocessConfig{}, 16, 12, 8, 6));
  const DepthImage good(16, 12, 1000);
  ASSERT_TRUE(pre.run(good.view()));
  EXPECT_EQ(pre.filtered_m().at(3, 3), 1.0f);
  const DepthImage wrong(18, 12, 1000);
  EXPECT_FALSE(pre.run(wrong.view()));
  EXPECT_EQ(pre.depth_m().at(3, 3), 0.0f);  // no stale data left behind
  EXPECT_EQ(pre.filtered_m().at(3, 3), 0.0f);
}

TEST(Preprocessor, RunAndPyramidDoNotAllocate) {
  const int iw = 32, ih = 24, cw = 16, ch = 12;
  Preprocessor pre;
  ASSERT_TRUE(pre.init(all_stages_config(), iw, ih, cw, ch));
  DepthPyramid pyramid;
  ASSERT_TRUE(pyramid.init(cw, ch));
  const DepthImage frame = test_frame(iw, ih);
  long allocations = -1;
  bool ok = true;
  {
    const AllocationCounter counter;
    for (int i = 0; i < 3; ++i) {
      ok = ok && pre.run(frame.view());
      ok = ok && build_pyramid(pre.filtered_m().view(), kSigmaDepth, pyramid);
    }
    allocations = counter.count();
  }
  EXPECT_TRUE(ok);
  EXPECT_EQ(allocations, 0);
  // The counter itself works: an allocation inside an armed scope is seen.
  {
    const AllocationCounter counter;
    void* probe = ::operator new(8);  // a direct call: the compiler may not elide it
    allocations = counter.count();
    ::operator delete(probe);
  }
  EXPECT_EQ(allocations, 1);
}

}  // namespace
}  // namespace sf::pipe
