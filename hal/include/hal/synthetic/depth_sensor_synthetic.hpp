#pragma once
// The synthetic depth source: a built-in procedural scene rendered along its known trajectory
// with the Kinect v1 noise model, so that a first run needs no hardware and tests can compare
// the reconstruction against ground truth.
//
// URI: synthetic:NAME[?key=value&...], NAME one of SyntheticScene::names(). Keys:
//   noise=on|off                   all four effects below at once (default on)
//   axial, quantise, grazing, edges=on|off   one effect each; overrides noise= in any order
//   seed=N                         RNG seed, 0..4294967295 (default 1)
//   frames=N                       stream length, 1..1000000 (default: the scene's own)
// e.g. "synthetic:tabletop?noise=off&frames=60". Range limits (0.4..4.5 m) always apply.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hal/depth_sensor.hpp"
#include "hal/synthetic/kinect_noise.hpp"
#include "hal/synthetic/synthetic_scene.hpp"

namespace sf::hal::synthetic {

inline constexpr std::string_view kScheme = "synthetic:";

struct SyntheticOptions {
  std::string scene;  // e.g. "tabletop"; not checked against the known scenes here
  NoiseOptions noise;
  std::uint32_t seed = 1;
  std::size_t frames = 0;  // 0 = the scene's default length
};

// Splits and validates a synthetic URI. Malformed URIs, unknown keys and bad values give
// invalid_argument naming the key or value.
Status parse_synthetic_uri(std::string_view uri, SyntheticOptions& out);

class SyntheticDepthSensor final : public DepthSensor {
 public:
  Status enumerate(std::vector<SensorInfo>& out) override;  // replaces out's contents
  // Builds the scene and sizes every buffer; reopening starts over.
  Status open(std::string_view uri) override;
  Status list_modes(std::vector<DepthMode>& out) const override;
  Status select_mode(const DepthMode& mode) override;
  DepthMode mode() const override { return kMode; }
  // Rewinds to frame 0 and reseeds, so every start() replays the same stream.
  Status start() override;
  Status stop() override;
  // Renders the next frame into slot, with its ground-truth pose. Never allocates.
  Status read(DepthFrame& slot) override;
  Status intrinsics(pipe::Intrinsics& out) const override;
  std::uint64_t stream_length() const override { return open_ ? scene_.frame_count() : 0; }

  // For tests and tools.
  const SyntheticScene& scene() const { return scene_; }
  const SyntheticOptions& options() const { return options_; }
  std::size_t frame_count() const { return scene_.frame_count(); }

  static constexpr DepthMode kMode{kWidth, kHeight, kFps};

 private:
  SyntheticOptions options_;
  SyntheticScene scene_;
  NoiseRng rng_;
  pipe::Image<SurfaceSample> exact_;  // per-frame scratch, sized in open()
  std::size_t next_frame_ = 0;
  bool open_ = false;
  bool started_ = false;
};

}  // namespace sf::hal::synthetic
