// Google Benchmark of the image kernels, side by side: float reference, fixed scalar, fixed with
// the best SIMD path of this CPU (its name is the label). 640x480 input, 320x240 compute, the
// synthetic "tabletop" scene with the Kinect v1 noise model; frames rendered once, before any
// timed loop, and cycled through.
//
// BM_ImageFilteredUnitNormalError is not a timing: it reports (as counters) the mean angle
// between the float reference's level-0 normals and the fixed engine's, with filtered() in
// quarter millimetres and the same rounded to whole millimetres, which is why filtered() is in
// quarter millimetres.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "hal/synthetic/depth_sensor_synthetic.hpp"
#include "pipeline/config.hpp"
#include "pipeline/fixed/maps_fast.hpp"
#include "pipeline/fixed/preprocess_u16.hpp"
#include "pipeline/fixed/pyramid_u16.hpp"
#include "pipeline/kernels/maps_shared.hpp"
#include "pipeline/maps.hpp"
#include "pipeline/preprocess.hpp"
#include "pipeline/pyramid.hpp"

namespace sf::bench {
namespace {

enum class Engine { float_ref, fixed_scalar, fixed_simd };

constexpr std::size_t kFrames = 12;

struct Frames {
  std::string error;
  pipe::PipelineConfig config;
  pipe::Intrinsics K_input, K_compute;
  std::vector<pipe::DepthImage> depth_mm;           // raw input
  std::vector<pipe::Image<float>> depth_m;          // Preprocessor::depth_m()
  std::vector<pipe::Image<float>> filtered_m;       // Preprocessor::filtered_m()
  std::vector<pipe::Image<std::uint16_t>> depth_q;  // the fixed preprocessor's bilateral input
  std::vector<pipe::Image<std::uint16_t>> filtered_q;
};

const Frames& frames() {
  static const std::unique_ptr<Frames> f = [] {
    auto s = std::make_unique<Frames>();
    hal::synthetic::SyntheticDepthSensor sensor;
    const char* uri = "synthetic:tabletop";
    if (Status st = sensor.open(uri); !st) {
      s->error = std::string(uri) + ": " + st.message();
      return s;
    }
    if (Status st = sensor.intrinsics(s->K_input); !st) {
      s->error = st.message();
      return s;
    }
    // As Pipeline::init derives it (a Pipeline would also allocate a volume this does not need).
    const float sx = static_cast<float>(s->config.compute_width) / static_cast<float>(s->K_input.width);
    const float sy = static_cast<float>(s->config.compute_height) / static_cast<float>(s->K_input.height);
    const pipe::Intrinsics& in = s->K_input;
    s->K_compute = {in.fx * sx,
                    in.fy * sy,
                    in.cx * sx + 0.5f * (sx - 1.0f),
                    in.cy * sy + 0.5f * (sy - 1.0f),
                    s->config.compute_width,
                    s->config.compute_height};
    pipe::Preprocessor pre;
    pipe::PreprocessorU16 fixed;
    const pipe::PreprocessConfig& pc = s->config.preprocess;
    if (!pre.init(pc, s->K_input.width, s->K_input.height, s->config.compute_width, s->config.compute_height,
                  &s->error) ||
        !fixed.init(pc, s->K_input.width, s->K_input.height, s->config.compute_width, s->config.compute_height,
                    &s->error))
      return s;
    pipe::ReduceU16Params reduce;
    (void)pipe::reduce_u16_params(pc, s->K_input.width, s->K_input.height, s->config.compute_width,
                                  s->config.compute_height, reduce);
    hal::DepthFrame slot;
    slot.allocate(sensor.mode());
    if (Status st = sensor.start(); !st) {
      s->error = st.message();
      return s;
    }
    for (std::size_t i = 0; i < kFrames; ++i) {
      if (Status st = sensor.read(slot); !st) {
        s->error = st.message();
        return s;
      }
      (void)pre.run(slot.depth_mm.view());
      (void)fixed.run(slot.depth_mm.view(), pipe::SimdPath::scalar);
      s->depth_mm.push_back(slot.depth_mm);
      s->depth_m.push_back(pre.depth_m());
      s->filtered_m.push_back(pre.filtered_m());
      pipe::Image<std::uint16_t> q(s->config.compute_width, s->config.compute_height);
      (void)pipe::reduce_depth_u16(slot.depth_mm.view(), reduce, q.view(), pipe::SimdPath::scalar);
      s->depth_q.push_back(q);
      s->filtered_q.push_back(fixed.filtered());
    }
    (void)sensor.stop();
    return s;
  }();
  return *f;
}

bool skip(benchmark::State& state, const Frames& f) {
  if (f.error.empty()) return false;
  state.SkipWithError(f.error.c_str());
  return true;
}

pipe::SimdPath path_of(Engine e) {
  return e == Engine::fixed_simd ? pipe::best_simd_path(false) : pipe::SimdPath::scalar;
}

void label(benchmark::State& state, Engine e) {
  state.SetLabel(e == Engine::float_ref ? "float-ref" : std::string("fixed-") + pipe::to_string(path_of(e)));
}

// The fixed engine's live maps: pyramid, vertex and normal maps at every level.
struct FixedMaps {
  pipe::DepthPyramidU16 pyramid;
  std::array<pipe::VertexLut, pipe::MapPyramid::kLevels> luts;
  pipe::MapPyramid maps;
  void init(const Frames& f) {
    (void)pyramid.init(f.K_compute.width, f.K_compute.height);
    for (int l = 0; l < pipe::MapPyramid::kLevels; ++l)
      luts[static_cast<std::size_t>(l)].init(pipe::level_intrinsics(f.K_compute, l));
    maps.init(f.K_compute.width, f.K_compute.height);
  }
  void run_maps(pipe::SimdPath path) {
    for (std::size_t l = 0; l < pipe::MapPyramid::kLevels; ++l) {
      pipe::compute_vertex_map_u16(std::as_const(pyramid.levels[l]).view(), pipe::kFilteredMetresPerUnit, luts[l],
                                   maps.levels[l].vertices.view(), path);
      pipe::compute_normal_map_fast(std::as_const(maps.levels[l].vertices).view(), maps.levels[l].normals.view(), path);
    }
  }
};

struct FloatMaps {
  pipe::DepthPyramid pyramid;
  pipe::MapPyramid maps;
  void init(const Frames& f) {
    (void)pyramid.init(f.K_compute.width, f.K_compute.height);
    maps.init(f.K_compute.width, f.K_compute.height);
  }
  void run_maps(const Frames& f) {
    for (std::size_t l = 0; l < pipe::MapPyramid::kLevels; ++l) {
      pipe::compute_vertex_map(std::as_const(pyramid.levels[l]).view(),
                               pipe::level_intrinsics(f.K_compute, static_cast<int>(l)),
                               maps.levels[l].vertices.view());
      pipe::compute_normal_map(std::as_const(maps.levels[l].vertices).view(), maps.levels[l].normals.view());
    }
  }
};

// ---- preprocess -----------------------------------------------------------------------------

void BM_ImagePreprocess(benchmark::State& state, Engine e) {
  const Frames& f = frames();
  if (skip(state, f)) return;
  const pipe::PreprocessConfig& pc = f.config.preprocess;
  pipe::Preprocessor ref;
  pipe::PreprocessorU16 fixed;
  (void)ref.init(pc, f.K_input.width, f.K_input.height, f.config.compute_width, f.config.compute_height);
  (void)fixed.init(pc, f.K_input.width, f.K_input.height, f.config.compute_width, f.config.compute_height);
  const pipe::SimdPath path = path_of(e);
  std::size_t i = 0;
  for (auto _ : state) {
    const pipe::DepthView in = f.depth_mm[i++ % kFrames].view();
    const bool ok = e == Engine::float_ref ? ref.run(in) : fixed.run(in, path);
    benchmark::DoNotOptimize(ok);
    benchmark::ClobberMemory();
  }
  label(state, e);
}
BENCHMARK_CAPTURE(BM_ImagePreprocess, float_ref, Engine::float_ref)->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImagePreprocess, fixed_scalar, Engine::fixed_scalar)->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImagePreprocess, fixed_simd, Engine::fixed_simd)->Unit(benchmark::kMillisecond)->MinTime(0.3);

// Crop + block reduction alone (640x480 mm -> 320x240).
void BM_ImageReduce(benchmark::State& state, Engine e) {
  const Frames& f = frames();
  if (skip(state, f)) return;
  const pipe::PreprocessConfig& pc = f.config.preprocess;
  pipe::Image<float> cropped(f.K_input.width, f.K_input.height), reduced(f.K_compute.width, f.K_compute.height);
  pipe::Image<std::uint16_t> q(f.K_compute.width, f.K_compute.height);
  pipe::ReduceU16Params p;
  (void)pipe::reduce_u16_params(pc, f.K_input.width, f.K_input.height, f.K_compute.width, f.K_compute.height, p);
  const pipe::SimdPath path = path_of(e);
  std::size_t i = 0;
  for (auto _ : state) {
    const pipe::DepthView in = f.depth_mm[i++ % kFrames].view();
    if (e == Engine::float_ref) {
      (void)pipe::crop_depth_mm_to_m(in, pipe::crop_params(pc), cropped.view());
      (void)pipe::downsample_depth(std::as_const(cropped).view(), pc.bilateral_sigma_depth_m, reduced.view());
    } else {
      (void)pipe::reduce_depth_u16(in, p, q.view(), path);
    }
    benchmark::ClobberMemory();
  }
  label(state, e);
}
BENCHMARK_CAPTURE(BM_ImageReduce, float_ref, Engine::float_ref)->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImageReduce, fixed_scalar, Engine::fixed_scalar)->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImageReduce, fixed_simd, Engine::fixed_simd)->Unit(benchmark::kMillisecond)->MinTime(0.3);

void BM_ImageBilateral(benchmark::State& state, Engine e) {
  const Frames& f = frames();
  if (skip(state, f)) return;
  const pipe::PreprocessConfig& pc = f.config.preprocess;
  pipe::BilateralU16Tables tables;
  (void)pipe::init_bilateral_u16_tables(pc.bilateral_radius, pc.bilateral_sigma_space_px, pc.bilateral_sigma_depth_m,
                                        tables);
  pipe::Image<float> out_m(f.K_compute.width, f.K_compute.height);
  pipe::Image<std::uint16_t> out_q(f.K_compute.width, f.K_compute.height);
  const pipe::SimdPath path = path_of(e);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kFrames;
    if (e == Engine::float_ref)
      (void)pipe::bilateral_filter(f.depth_m[k].view(), pipe::bilateral_params(pc), out_m.view());
    else (void)pipe::bilateral_u16(f.depth_q[k].view(), tables, out_q.view(), path);
    benchmark::ClobberMemory();
  }
  label(state, e);
}
BENCHMARK_CAPTURE(BM_ImageBilateral, float_ref, Engine::float_ref)->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImageBilateral, fixed_scalar, Engine::fixed_scalar)->Unit(benchmark::kMillisecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImageBilateral, fixed_simd, Engine::fixed_simd)->Unit(benchmark::kMillisecond)->MinTime(0.3);

// ---- pyramid and maps -----------------------------------------------------------------------

void BM_ImagePyramid(benchmark::State& state, Engine e) {
  const Frames& f = frames();
  if (skip(state, f)) return;
  FloatMaps fm;
  FixedMaps xm;
  fm.init(f);
  xm.init(f);
  const float sigma = f.config.preprocess.bilateral_sigma_depth_m;
  const pipe::SimdPath path = path_of(e);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kFrames;
    if (e == Engine::float_ref) (void)pipe::build_pyramid(f.filtered_m[k].view(), sigma, fm.pyramid);
    else (void)pipe::build_pyramid_u16(f.filtered_q[k].view(), sigma, xm.pyramid, path);
    benchmark::ClobberMemory();
  }
  label(state, e);
}
BENCHMARK_CAPTURE(BM_ImagePyramid, float_ref, Engine::float_ref)->Unit(benchmark::kMicrosecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImagePyramid, fixed_scalar, Engine::fixed_scalar)->Unit(benchmark::kMicrosecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImagePyramid, fixed_simd, Engine::fixed_simd)->Unit(benchmark::kMicrosecond)->MinTime(0.3);

// Vertex and normal maps at all three levels, from a built pyramid.
void BM_ImageMaps(benchmark::State& state, Engine e) {
  const Frames& f = frames();
  if (skip(state, f)) return;
  FloatMaps fm;
  FixedMaps xm;
  fm.init(f);
  xm.init(f);
  const float sigma = f.config.preprocess.bilateral_sigma_depth_m;
  (void)pipe::build_pyramid(f.filtered_m[0].view(), sigma, fm.pyramid);
  (void)pipe::build_pyramid_u16(f.filtered_q[0].view(), sigma, xm.pyramid, pipe::SimdPath::scalar);
  const pipe::SimdPath path = path_of(e);
  for (auto _ : state) {
    if (e == Engine::float_ref) fm.run_maps(f);
    else xm.run_maps(path);
    benchmark::ClobberMemory();
  }
  label(state, e);
}
BENCHMARK_CAPTURE(BM_ImageMaps, float_ref, Engine::float_ref)->Unit(benchmark::kMicrosecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImageMaps, fixed_scalar, Engine::fixed_scalar)->Unit(benchmark::kMicrosecond)->MinTime(0.3);
BENCHMARK_CAPTURE(BM_ImageMaps, fixed_simd, Engine::fixed_simd)->Unit(benchmark::kMicrosecond)->MinTime(0.3);

// The reference's model-map halving (raycast level 0 -> levels 1, 2), to see whether it needs a
// fast version: here on the live maps, which have the same size and validity pattern.
void BM_ImageDownsampleMapsFloat(benchmark::State& state) {
  const Frames& f = frames();
  if (skip(state, f)) return;
  FloatMaps fm;
  fm.init(f);
  (void)pipe::build_pyramid(f.filtered_m[0].view(), f.config.preprocess.bilateral_sigma_depth_m, fm.pyramid);
  fm.run_maps(f);
  for (auto _ : state) {
    for (std::size_t l = 1; l < pipe::MapPyramid::kLevels; ++l)
      pipe::downsample_maps(fm.maps.levels[l - 1], fm.maps.levels[l]);
    benchmark::ClobberMemory();
  }
  state.SetLabel("float-ref");
}
BENCHMARK(BM_ImageDownsampleMapsFloat)->Unit(benchmark::kMicrosecond)->MinTime(0.3);

// ---- all of it: preprocess + pyramid + maps --------------------------------------------------

void BM_ImageAll(benchmark::State& state, Engine e) {
  const Frames& f = frames();
  if (skip(state, f)) return;
  const pipe::PreprocessConfig& pc = f.config.preprocess;
  pipe::Preprocessor ref;
  pipe::PreprocessorU16 fixed;
  (void)ref.init(pc, f.K_input.width, f.K_input.height, f.config.compute_width, f.config.compute_height);
  (void)fixed.init(pc, f.K_input.width, f.K_input.height, f.config.compute_width, f.config.compute_height);
  FloatMaps fm;
  FixedMaps xm;
  fm.init(f);
  xm.init(f);
  const pipe::SimdPath path = path_of(e);
  std::size_t i = 0;
  for (auto _ : state) {
    const pipe::DepthView in = f.depth_mm[i++ % kFrames].view();
    if (e == Engine::float_ref) {
      (void)ref.run(in);
      (void)pipe::build_pyramid(ref.filtered_m().view(), pc.bilateral_sigma_depth_m, fm.pyramid);
      fm.run_maps(f);
    } else {
      (void)fixed.run(in, path);
      (void)pipe::build_pyramid_u16(fixed.filtered().view(), pc.bilateral_sigma_depth_m, xm.pyramid, path);
      xm.run_maps(path);
    }
    benchmark::ClobberMemory();
  }
  label(state, e);
}
BENCHMARK_CAPTURE(BM_ImageAll, float_ref, Engine::float_ref)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK_CAPTURE(BM_ImageAll, fixed_scalar, Engine::fixed_scalar)->Unit(benchmark::kMillisecond)->MinTime(0.5);
BENCHMARK_CAPTURE(BM_ImageAll, fixed_simd, Engine::fixed_simd)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// ---- why quarter millimetres ----------------------------------------------------------------

// Mean angle (degrees) between valid level-0 normals of the float reference and of the fixed
// engine, over all frames, with filtered() as it is and rounded to whole millimetres.
void BM_ImageFilteredUnitNormalError(benchmark::State& state) {
  const Frames& f = frames();
  if (skip(state, f)) return;
  FloatMaps fm;
  FixedMaps xm;
  fm.init(f);
  xm.init(f);
  double sum_q = 0, sum_mm = 0;
  long n_q = 0, n_mm = 0;
  for (auto _ : state) {
    sum_q = sum_mm = 0;
    n_q = n_mm = 0;
    for (std::size_t k = 0; k < kFrames; ++k) {
      (void)pipe::build_pyramid(f.filtered_m[k].view(), f.config.preprocess.bilateral_sigma_depth_m, fm.pyramid);
      fm.run_maps(f);
      for (const bool whole_mm : {false, true}) {
        pipe::Image<std::uint16_t> q = f.filtered_q[k];
        if (whole_mm)
          for (std::size_t p = 0; p < q.size(); ++p)
            q.data()[p] = static_cast<std::uint16_t>((q.data()[p] + 2) / 4 * 4);
        (void)pipe::build_pyramid_u16(std::as_const(q).view(), f.config.preprocess.bilateral_sigma_depth_m, xm.pyramid,
                                      pipe::SimdPath::scalar);
        xm.run_maps(pipe::SimdPath::scalar);
        const auto& a = fm.maps.levels[0].normals;
        const auto& b = xm.maps.levels[0].normals;
        for (std::size_t p = 0; p < a.size(); ++p) {
          if (!pipe::is_valid(a.data()[p]) || !pipe::is_valid(b.data()[p])) continue;
          const double c = std::min(1.0, static_cast<double>(a.data()[p].dot(b.data()[p])));
          const double deg = std::acos(c) * 180.0 / M_PI;
          (whole_mm ? sum_mm : sum_q) += deg;
          ++(whole_mm ? n_mm : n_q);
        }
      }
    }
  }
  state.counters["deg_quarter_mm"] = n_q > 0 ? sum_q / static_cast<double>(n_q) : 0.0;
  state.counters["deg_whole_mm"] = n_mm > 0 ? sum_mm / static_cast<double>(n_mm) : 0.0;
}
BENCHMARK(BM_ImageFilteredUnitNormalError)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sf::bench
