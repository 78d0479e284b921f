// The replay sources on real Kinect data: the shared TUM freiburg1_rpy copy (skipped, with the
// reason, when ../shared/data is absent) and the clip the project ships (never skipped).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "hal/replay/depth_sensor_tum.hpp"
#include "hal/test_replay_fixtures.hpp"

namespace sf::hal::replay {
namespace {

namespace fs = std::filesystem;

const fs::path kSharedSequence = fs::path(SF_SHARED_DATA_DIR) / "tum_fr1_rpy";
const fs::path kClip = fs::path(SF_SOURCE_DIR) / "data" / "tum_fr1_rpy_clip";

struct Line {
  double t;
  std::vector<std::string> fields;
};

// A plain reading of a TUM text file, independent of the code under test.
std::vector<Line> read_tum_lines(const fs::path& file) {
  std::vector<Line> out;
  std::ifstream in(file);
  std::string text;
  while (std::getline(in, text)) {
    if (text.empty() || text[0] == '#') continue;
    std::istringstream fields(text);
    Line line;
    std::string field;
    while (fields >> field) line.fields.push_back(field);
    line.t = std::stod(line.fields.at(0));
    out.push_back(line);
  }
  return out;
}

void expect_fr1_intrinsics(const TumDepthSensor& sensor) {
  pipe::Intrinsics K;
  ASSERT_TRUE(sensor.intrinsics(K).is_ok());
  EXPECT_FLOAT_EQ(K.fx, 517.3f);
  EXPECT_FLOAT_EQ(K.fy, 516.5f);
  EXPECT_FLOAT_EQ(K.cx, 318.6f);
  EXPECT_FLOAT_EQ(K.cy, 255.3f);
  EXPECT_EQ(K.width, 640);
  EXPECT_EQ(K.height, 480);
}

// Frame `index` of an open sensor must be the PNG's raw values / 5, rounded, at every pixel.
void expect_frame_is_raw_over_five(TumDepthSensor& sensor, std::size_t index) {
  ASSERT_TRUE(sensor.start().is_ok());
  ASSERT_TRUE(sensor.seek(index).is_ok());
  DepthFrame slot;
  slot.allocate(sensor.mode());
  const Status s = sensor.read(slot);
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_EQ(slot.index, index);

  int w = 0, h = 0;
  std::vector<std::uint16_t> raw;
  ASSERT_TRUE(testing::read_png_grey16(sensor.frames()[index].path, w, h, raw));
  ASSERT_EQ(w, 640);
  ASSERT_EQ(h, 480);
  std::size_t valid = 0;
  for (std::size_t p = 0; p < raw.size(); ++p) {
    ASSERT_EQ(slot.depth_mm.data()[p], static_cast<std::uint16_t>(std::lround(raw[p] / 5.0))) << "pixel " << p;
    valid += raw[p] != 0;
  }
  EXPECT_GT(valid, raw.size() / 2);  // a real Kinect frame, not an empty one
  // A sampled pixel near the centre: a desk scene 0.5 to 4 m away, in millimetres.
  const std::uint16_t centre_raw = raw[static_cast<std::size_t>(240 * 640 + 320)];
  if (centre_raw != 0) {
    EXPECT_EQ(slot.depth_mm.at(320, 240), static_cast<std::uint16_t>(std::lround(centre_raw / 5.0)));
    EXPECT_GT(slot.depth_mm.at(320, 240), 500);
    EXPECT_LT(slot.depth_mm.at(320, 240), 4000);
  }
  EXPECT_EQ(sensor.decoder_heap_fallbacks(), 0u);
  ASSERT_TRUE(sensor.stop().is_ok());
}

// Every frame's truth must be the pose of groundtruth.txt nearest in time, within 20 ms.
void expect_truth_is_nearest_pose(const TumDepthSensor& sensor, const fs::path& dir) {
  const std::vector<Line> truth = read_tum_lines(dir / "groundtruth.txt");
  ASSERT_FALSE(truth.empty());
  std::size_t with_truth = 0;
  for (const ReplayFrame& frame : sensor.frames()) {
    const Line* best = nullptr;
    for (const Line& line : truth) {
      if (best == nullptr || std::abs(line.t - frame.timestamp_s) < std::abs(best->t - frame.timestamp_s)) best = &line;
    }
    const bool near = std::abs(best->t - frame.timestamp_s) <= 0.020;
    ASSERT_EQ(frame.has_ground_truth, near) << frame.path;
    if (!near) continue;
    ++with_truth;
    const Eigen::Vector3d t(std::stod(best->fields[1]), std::stod(best->fields[2]), std::stod(best->fields[3]));
    EXPECT_TRUE(frame.T_world_from_cam_truth.translation().isApprox(t, 1e-12)) << frame.path;
  }
  EXPECT_EQ(with_truth, sensor.frames().size());  // the mocap covers the whole depth span
}

TEST(TumReplayRealData, SharedFr1RpyOpensWith360VgaFramesInTimeOrder) {
  if (!fs::exists(kSharedSequence / "depth.txt")) GTEST_SKIP() << "no shared TUM data at " << kSharedSequence;
  TumDepthSensor sensor;
  const Status s = sensor.open("tum:" + kSharedSequence.string());
  ASSERT_TRUE(s.is_ok()) << s.message();
  ASSERT_EQ(sensor.frames().size(), 360u);
  EXPECT_EQ(sensor.mode(), (DepthMode{640, 480, 30}));
  expect_fr1_intrinsics(sensor);
  const std::vector<Line> listed = read_tum_lines(kSharedSequence / "depth.txt");
  ASSERT_EQ(listed.size(), 360u);
  for (std::size_t i = 0; i < sensor.frames().size(); ++i) {
    EXPECT_EQ(sensor.frames()[i].timestamp_s, listed[i].t);
    if (i > 0) {
      EXPECT_GT(sensor.frames()[i].timestamp_s, sensor.frames()[i - 1].timestamp_s) << i;
    }
  }
  // 360 frames at 30 fps: about 12 s.
  EXPECT_NEAR(sensor.frames().back().timestamp_s - sensor.frames().front().timestamp_s, 12.0, 0.5);
}

TEST(TumReplayRealData, SharedFr1RpyDepthIsRawOverFiveInMillimetres) {
  if (!fs::exists(kSharedSequence / "depth.txt")) GTEST_SKIP() << "no shared TUM data at " << kSharedSequence;
  TumDepthSensor sensor;
  ASSERT_TRUE(sensor.open("tum:" + kSharedSequence.string()).is_ok());
  expect_frame_is_raw_over_five(sensor, 0);
  expect_frame_is_raw_over_five(sensor, 200);
  expect_frame_is_raw_over_five(sensor, 359);
}

TEST(TumReplayRealData, SharedFr1RpyFramesCarryNearestGroundTruth) {
  if (!fs::exists(kSharedSequence / "groundtruth.txt")) GTEST_SKIP() << "no shared TUM data at " << kSharedSequence;
  TumDepthSensor sensor;
  ASSERT_TRUE(sensor.open("tum:" + kSharedSequence.string()).is_ok());
  expect_truth_is_nearest_pose(sensor, kSharedSequence);
}

// The shipped clip: this one must run everywhere the repository is checked out.
TEST(TumReplayClip, ShippedClipOpensWithFramesSizeAndGroundTruth) {
  ASSERT_TRUE(fs::exists(kClip / "depth.txt")) << "the shipped clip is missing: " << kClip;
  TumDepthSensor sensor;
  const Status s = sensor.open("tum:" + kClip.string());
  ASSERT_TRUE(s.is_ok()) << s.message();
  const std::vector<Line> listed = read_tum_lines(kClip / "depth.txt");
  EXPECT_EQ(sensor.frames().size(), listed.size());
  EXPECT_EQ(sensor.frames().size(), 85u);
  EXPECT_EQ(sensor.mode(), (DepthMode{640, 480, 30}));
  expect_fr1_intrinsics(sensor);
  expect_truth_is_nearest_pose(sensor, kClip);
}

TEST(TumReplayClip, ShippedClipPlaysToTheEndAsMillimetres) {
  TumDepthSensor sensor;
  ASSERT_TRUE(sensor.open("tum:" + kClip.string()).is_ok());
  const std::size_t last = sensor.frames().size() - 1;
  expect_frame_is_raw_over_five(sensor, 0);
  expect_frame_is_raw_over_five(sensor, last);

  ASSERT_TRUE(sensor.start().is_ok());
  ASSERT_TRUE(sensor.seek(last).is_ok());
  DepthFrame slot;
  slot.allocate(sensor.mode());
  ASSERT_TRUE(sensor.read(slot).is_ok());
  EXPECT_TRUE(slot.has_ground_truth);
  EXPECT_EQ(slot.timestamp_s, read_tum_lines(kClip / "depth.txt").back().t);
  EXPECT_EQ(sensor.read(slot).code(), StatusCode::end_of_stream);
}

}  // namespace
}  // namespace sf::hal::replay
