// Instructions per frame of Pipeline::process() on aarch64, for tests/insn/count-aarch64.sh.
// Loads frames of a TUM sequence into memory first (no I/O between frames, one thread), then
// processes them with a qemu-insn marker after each frame: `syscall(0x1c0de, frame)` makes
// ../shared/tools/qemu-insn/libinsncount.so print the instructions since the previous marker.
// On a real board the same call returns ENOSYS and costs nothing measurable.
//
// usage: sf_insn_per_frame TUM_DIR FRAMES [fixed|float-ref]   (SCANFORGE_FORCE_SCALAR=1: scalar;
// SCANFORGE_INSN_STAGES=1: a mark after each stage too, see kStageMarkBase)
#include <sys/syscall.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "hal/replay/depth_sensor_tum.hpp"
#include "pipeline/pipeline.hpp"

namespace {

constexpr long kMarkerSyscall = 0x1c0de;  // the plugin's default marker number
// Stage marks: frame marks count 1, 2, ...; a stage's mark is kStageMarkBase + its index, so
// the plugin prints each stage's instructions since the previous mark (the previous stage).
constexpr long kStageMarkBase = 1000000;

void mark_stage(sf::pipe::Stage ended) { syscall(kMarkerSyscall, kStageMarkBase + static_cast<long>(ended)); }

int fail(const std::string& message) {
  std::fprintf(stderr, "sf_insn_per_frame: %s\n", message.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) return fail("usage: sf_insn_per_frame TUM_DIR FRAMES [fixed|float-ref]");
  const std::string dir = argv[1];
  const int frames = std::atoi(argv[2]);
  const std::string_view engine = argc > 3 ? argv[3] : "fixed";
  if (frames < 1) return fail("FRAMES must be a positive number");

  sf::hal::replay::TumDepthSensor sensor(sf::hal::replay::TumDepthSensor::kDefaultRawPerMetre);
  if (auto s = sensor.open("tum:" + dir); !s) return fail(s.message());
  sf::pipe::Intrinsics K;
  if (auto s = sensor.intrinsics(K); !s) return fail(s.message());
  if (auto s = sensor.start(); !s) return fail(s.message());
  std::vector<sf::hal::DepthFrame> loaded(static_cast<std::size_t>(frames));
  for (auto& frame : loaded) {
    frame.allocate(sensor.mode());
    if (auto s = sensor.read(frame); !s) return fail(s.message());
  }

  sf::pipe::PipelineConfig config;
  config.kernels = engine == "float-ref" ? sf::pipe::KernelEngine::float_ref : sf::pipe::KernelEngine::fixed;
  const char* scalar = std::getenv("SCANFORGE_FORCE_SCALAR");
  config.force_scalar = scalar != nullptr && *scalar != '\0' && std::string_view(scalar) != "0";
  sf::pipe::Pipeline pipeline;
  std::string error;
  if (!pipeline.init(config, K, &error)) return fail(error);

  const char* stages = std::getenv("SCANFORGE_INSN_STAGES");
  if (stages != nullptr && *stages == '1') pipeline.set_stage_probe(&mark_stage);

  int tracked = 0;
  // Where the emulated time of frames 2.. goes, by stage: a rough split only, since qemu spends
  // more time on a NEON instruction than on a scalar one (the exact counts are per frame).
  double preprocess = 0, track = 0, integrate = 0, raycast = 0;
  syscall(kMarkerSyscall, 0L);  // start: everything before is set-up
  for (int i = 0; i < frames; ++i) {
    const sf::pipe::FrameResult r = pipeline.process(loaded[static_cast<std::size_t>(i)].depth_mm.view());
    syscall(kMarkerSyscall, static_cast<long>(i + 1));  // mark i+1: the cost of frame i
    tracked += r.track.state == sf::pipe::TrackingState::ok;
    if (i < 2) continue;
    preprocess += r.times.preprocess_ms;
    track += r.times.track_ms;
    integrate += r.times.integrate_ms;
    raycast += r.times.raycast_ms;
  }
  const double total = preprocess + track + integrate + raycast;
  std::printf("kernels %s, frames %d, tracked %d\n", pipeline.kernels_name(), frames, tracked);
  if (total > 0)
    std::fprintf(stderr, "shares: preprocess %.3f track %.3f integrate %.3f raycast %.3f\n", preprocess / total,
                 track / total, integrate / total, raycast / total);
  return 0;
}
