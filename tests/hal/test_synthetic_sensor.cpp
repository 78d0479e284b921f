// The synthetic DepthSensor backend: URI parsing, the open/start/read/stop life cycle, ground
// truth on every frame and reproducible streams. Streams are kept to a frame or two.
#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "base/quote.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"

namespace sf::hal::synthetic {
namespace {

DepthFrame vga_slot() {
  DepthFrame slot;
  slot.allocate(SyntheticDepthSensor::kMode);
  return slot;
}

bool contains(const std::string& text, std::string_view part) { return text.find(part) != std::string::npos; }

TEST(SyntheticUri, DefaultsAreFullNoiseSeedOneAndTheScenesLength) {
  SyntheticOptions o;
  ASSERT_TRUE(parse_synthetic_uri("synthetic:tabletop", o).is_ok());
  EXPECT_EQ(o.scene, "tabletop");
  EXPECT_TRUE(o.noise.axial && o.noise.quantise && o.noise.grazing_dropout && o.noise.edge_dropout);
  EXPECT_EQ(o.seed, 1u);
  EXPECT_EQ(o.frames, 0u);
}

TEST(SyntheticUri, ParsesEveryKeyAndSpecificSwitchesOverrideNoiseInAnyOrder) {
  SyntheticOptions o;
  ASSERT_TRUE(parse_synthetic_uri("synthetic:turntable?noise=off&seed=7&frames=60", o).is_ok());
  EXPECT_EQ(o.scene, "turntable");
  EXPECT_FALSE(o.noise.axial || o.noise.quantise || o.noise.grazing_dropout || o.noise.edge_dropout);
  EXPECT_TRUE(o.noise.range_limits);
  EXPECT_EQ(o.seed, 7u);
  EXPECT_EQ(o.frames, 60u);

  for (const char* uri : {"synthetic:tabletop?axial=on&noise=off", "synthetic:tabletop?noise=off&axial=on"}) {
    ASSERT_TRUE(parse_synthetic_uri(uri, o).is_ok()) << uri;
    EXPECT_TRUE(o.noise.axial) << uri;
    EXPECT_FALSE(o.noise.quantise || o.noise.grazing_dropout || o.noise.edge_dropout) << uri;
  }
  ASSERT_TRUE(parse_synthetic_uri("synthetic:tabletop?quantise=off&grazing=off&edges=off&seed=4294967295", o).is_ok());
  EXPECT_TRUE(o.noise.axial);
  EXPECT_FALSE(o.noise.quantise || o.noise.grazing_dropout || o.noise.edge_dropout);
  EXPECT_EQ(o.seed, 4294967295u);
}

TEST(SyntheticUri, RejectsMalformedQueriesNamingTheKeyOrValue) {
  struct Case {
    const char* uri;
    const char* named;
  };
  const std::vector<Case> cases = {
      {"synthetic:tabletop?colour=red", "colour"},
      {"synthetic:tabletop?noise=maybe", "maybe"},
      {"synthetic:tabletop?noise=", "noise"},
      {"synthetic:tabletop?frames=0", "frames"},
      {"synthetic:tabletop?frames=12x", "12x"},
      {"synthetic:tabletop?frames=-3", "-3"},
      {"synthetic:tabletop?seed=4294967296", "4294967296"},
      {"synthetic:tabletop?seed", "seed"},
      {"synthetic:tabletop?=3", "=3"},
      {"synthetic:tabletop?seed=1&seed=2", "seed"},
      {"synthetic:tabletop?seed=1&", "seed=1&"},
      {"synthetic:tabletop?seed=1&&frames=2", "''"},
      {"replay:tabletop", "replay:tabletop"},
      {"synthetic:", "tabletop"},  // the message lists the known scenes
  };
  for (const Case& c : cases) {
    SyntheticOptions o;
    const Status s = parse_synthetic_uri(c.uri, o);
    EXPECT_EQ(s.code(), StatusCode::invalid_argument) << c.uri;
    EXPECT_TRUE(contains(s.message(), c.named)) << c.uri << " -> " << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << c.uri;
  }
}

TEST(SyntheticUri, ControlCharactersInTheUriAreEscapedInEveryMessage) {
  struct Case {
    std::string uri;
    const char* named;
  };
  const std::vector<Case> cases = {
      {"synthetic:tabletop?seed=1\nframes=2", "'1\\nframes=2'"},  // the fuzzers' reproducer
      {"synthetic:tabletop?noise=o\x1b[2Jn", "'o\\x1b[2Jn'"},
      {"synthetic:tabletop?\tframes=2", "'\\tframes'"},
      {"synthetic:tabletop?seed=1&seed=1\r", "'synthetic:tabletop?seed=1&seed=1\\r'"},
      {"synthetic:tabletop?frames=1&\n", "'\\n'"},
      {"synthetic:\ntabletop", "'\\ntabletop'"},
      {"\nsynthetic:tabletop", "'\\nsynthetic:tabletop'"},
  };
  for (const Case& c : cases) {
    SyntheticOptions o;
    o.seed = 99;
    const Status s = parse_synthetic_uri(c.uri, o);
    EXPECT_EQ(s.code(), StatusCode::invalid_argument) << quote_text(c.uri);
    EXPECT_TRUE(contains(s.message(), c.named)) << quote_text(c.uri) << " -> " << quote_text(s.message());
    EXPECT_EQ(s.message().find_first_of("\n\r"), std::string::npos) << quote_text(s.message());
    EXPECT_EQ(o.seed, 99u) << "a failed parse changed its output";
  }
  // A scene name with a control character is refused before it reaches the scene's own message.
  const Status s = SyntheticDepthSensor().open("synthetic:table\ntop");
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_EQ(s.message().find('\n'), std::string::npos) << quote_text(s.message());
}

TEST(SyntheticSensor, EnumerateListsEveryBuiltInSceneAsAnOpenableUri) {
  SyntheticDepthSensor sensor;
  std::vector<SensorInfo> infos;
  ASSERT_TRUE(sensor.enumerate(infos).is_ok());
  ASSERT_EQ(infos.size(), SyntheticScene::names().size());
  for (std::size_t i = 0; i < infos.size(); ++i) {
    EXPECT_EQ(infos[i].uri, "synthetic:" + std::string(SyntheticScene::names()[i]));
    EXPECT_FALSE(infos[i].model.empty());
    ASSERT_EQ(infos[i].modes.size(), 1u);
    EXPECT_EQ(infos[i].modes[0], (DepthMode{640, 480, 30}));
    EXPECT_TRUE(sensor.open(infos[i].uri).is_ok()) << infos[i].uri;
    EXPECT_EQ(sensor.scene().name(), SyntheticScene::names()[i]);
  }
}

TEST(SyntheticSensor, UnknownSceneIsNotFoundAndListsTheKnownScenes) {
  SyntheticDepthSensor sensor;
  const Status s = sensor.open("synthetic:garden?noise=off");
  EXPECT_EQ(s.code(), StatusCode::not_found);
  EXPECT_TRUE(contains(s.message(), "garden")) << s.message();
  EXPECT_TRUE(contains(s.message(), "tabletop") && contains(s.message(), "turntable")) << s.message();
  EXPECT_FALSE(sensor.start().is_ok());  // a failed open leaves nothing to start
}

TEST(SyntheticSensor, OffersOneVgaModeWithKinectIntrinsics) {
  SyntheticDepthSensor sensor;
  ASSERT_TRUE(sensor.open("synthetic:tabletop").is_ok());
  std::vector<DepthMode> modes;
  ASSERT_TRUE(sensor.list_modes(modes).is_ok());
  ASSERT_EQ(modes.size(), 1u);
  EXPECT_EQ(modes[0], (DepthMode{640, 480, 30}));
  EXPECT_TRUE(sensor.select_mode(modes[0]).is_ok());
  const Status s = sensor.select_mode({320, 240, 30});
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_TRUE(contains(s.message(), "320x240@30")) << s.message();
  EXPECT_EQ(sensor.mode(), modes[0]);
  pipe::Intrinsics K;
  ASSERT_TRUE(sensor.intrinsics(K).is_ok());
  EXPECT_EQ(K.fx, 525.0f);
  EXPECT_EQ(K.fy, 525.0f);
  EXPECT_EQ(K.cx, 319.5f);
  EXPECT_EQ(K.cy, 239.5f);
  EXPECT_EQ(K.width, 640);
  EXPECT_EQ(K.height, 480);
}

TEST(SyntheticSensor, ReadBeforeStartOrAfterStopIsNotStarted) {
  SyntheticDepthSensor sensor;
  DepthFrame slot = vga_slot();
  EXPECT_EQ(sensor.read(slot).code(), StatusCode::not_started);
  EXPECT_EQ(sensor.start().code(), StatusCode::invalid_argument);  // not opened
  ASSERT_TRUE(sensor.open("synthetic:turntable?frames=3").is_ok());
  EXPECT_EQ(sensor.read(slot).code(), StatusCode::not_started);
  ASSERT_TRUE(sensor.start().is_ok());
  ASSERT_TRUE(sensor.stop().is_ok());
  EXPECT_EQ(sensor.read(slot).code(), StatusCode::not_started);
}

TEST(SyntheticSensor, StreamsFramesWithGroundTruthThenEndOfStream) {
  SyntheticDepthSensor sensor;
  ASSERT_TRUE(sensor.open("synthetic:tabletop?frames=2&noise=off").is_ok());
  EXPECT_EQ(sensor.frame_count(), 2u);
  ASSERT_TRUE(sensor.start().is_ok());
  DepthFrame slot = vga_slot();
  for (std::uint64_t i = 0; i < 2; ++i) {
    const Status s = sensor.read(slot);
    ASSERT_TRUE(s.is_ok()) << s.message();
    EXPECT_EQ(slot.index, i);
    EXPECT_DOUBLE_EQ(slot.timestamp_s, static_cast<double>(i) / 30.0);
    EXPECT_TRUE(slot.has_ground_truth);
    EXPECT_TRUE(slot.T_world_from_cam_truth.isApprox(sensor.scene().T_world_from_cam(i)));
    std::size_t valid = 0;
    for (std::size_t p = 0; p < slot.depth_mm.size(); ++p) valid += slot.depth_mm.data()[p] > 0;
    EXPECT_GT(valid, slot.depth_mm.size() / 2) << "frame " << i;
  }
  EXPECT_FALSE(slot.T_world_from_cam_truth.isApprox(pipe::Pose::Identity()));  // the camera moved
  EXPECT_EQ(sensor.read(slot).code(), StatusCode::end_of_stream);
  EXPECT_EQ(sensor.read(slot).code(), StatusCode::end_of_stream);
}

TEST(SyntheticSensor, SameSeedReplaysTheSameFramesAndRestartRewinds) {
  SyntheticDepthSensor a, b, c;
  ASSERT_TRUE(a.open("synthetic:turntable?seed=7&frames=1").is_ok());
  ASSERT_TRUE(b.open("synthetic:turntable?seed=7&frames=1").is_ok());
  ASSERT_TRUE(c.open("synthetic:turntable?seed=8&frames=1").is_ok());
  DepthFrame fa = vga_slot(), fb = vga_slot(), fc = vga_slot();
  for (SyntheticDepthSensor* s : {&a, &b, &c}) ASSERT_TRUE(s->start().is_ok());
  ASSERT_TRUE(a.read(fa).is_ok());
  ASSERT_TRUE(b.read(fb).is_ok());
  ASSERT_TRUE(c.read(fc).is_ok());
  std::size_t differ = 0;
  for (std::size_t p = 0; p < fa.depth_mm.size(); ++p) {
    ASSERT_EQ(fa.depth_mm.data()[p], fb.depth_mm.data()[p]) << p;
    differ += fa.depth_mm.data()[p] != fc.depth_mm.data()[p];
  }
  EXPECT_GT(differ, 1000u);
  // start() again rewinds to frame 0 with the same noise.
  ASSERT_TRUE(b.start().is_ok());
  ASSERT_TRUE(b.read(fb).is_ok());
  EXPECT_EQ(fb.index, 0u);
  EXPECT_TRUE(std::equal(fa.depth_mm.data(), fa.depth_mm.data() + fa.depth_mm.size(), fb.depth_mm.data()));
}

TEST(SyntheticSensor, RejectsASlotNotSizedForTheMode) {
  SyntheticDepthSensor sensor;
  ASSERT_TRUE(sensor.open("synthetic:tabletop?frames=1").is_ok());
  ASSERT_TRUE(sensor.start().is_ok());
  DepthFrame slot;
  slot.allocate({320, 240, 30});
  const Status s = sensor.read(slot);
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_TRUE(contains(s.message(), "320x240")) << s.message();
}

}  // namespace
}  // namespace sf::hal::synthetic
