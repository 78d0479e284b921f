#include <gtest/gtest.h>

#include <cstdio>

#include "hal/replay/depth_sensor_folder.hpp"
#include "hal/test_replay_fixtures.hpp"

namespace sf::hal::replay {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

constexpr int kW = 5;
constexpr int kH = 4;

std::string frame_name(int number, const char* suffix) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "frame-%06d.%s", number, suffix);
  return buf;
}

class FolderReplayTest : public ::testing::Test {
 protected:
  void SetUp() override { fs::create_directories(dir_); }
  std::vector<std::uint16_t> add_frame(int number, std::uint32_t seed) {
    std::vector<std::uint16_t> raw = testing::pattern(kW, kH, seed);
    EXPECT_TRUE(testing::write_png(dir_ / frame_name(number, "depth.png"), kW, kH, raw));
    return raw;
  }
  std::string uri() const { return "folder:" + dir_.string(); }
  static void expect_names(const Status& s, const std::string& what) {
    EXPECT_NE(s.message().find(what), std::string::npos) << "'" << s.message() << "' does not name " << what;
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }

  TempDir tmp_{"folder"};
  fs::path dir_ = tmp_.path() / "seq-01";
  DepthFrame slot_;
};

TEST_F(FolderReplayTest, PlaysFramesInNumberOrderWithGapsAsTime) {
  // Written out of order, with gaps; a colour image and a stray file must be ignored.
  std::vector<std::uint16_t> f10 = add_frame(10, 3);
  std::vector<std::uint16_t> f0 = add_frame(0, 1);
  std::vector<std::uint16_t> f2 = add_frame(2, 2);
  testing::write_text(dir_ / frame_name(1, "color.png"), "not read");
  testing::write_text(dir_ / "README.txt", "notes");

  FolderDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri()).is_ok());
  ASSERT_EQ(sensor.frames().size(), 3u);
  ASSERT_TRUE(sensor.start().is_ok());
  slot_.allocate(sensor.mode());
  const std::vector<std::uint16_t>* expected[] = {&f0, &f2, &f10};
  const int numbers[] = {0, 2, 10};
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(sensor.read(slot_).is_ok());
    EXPECT_EQ(slot_.index, static_cast<std::uint64_t>(i));
    EXPECT_DOUBLE_EQ(slot_.timestamp_s, numbers[i] / 30.0);
    const std::vector<std::uint16_t>& raw = *expected[i];
    for (std::size_t p = 0; p < raw.size(); ++p) {
      const std::uint16_t want = raw[p] == 65535 ? 0 : raw[p];
      ASSERT_EQ(slot_.depth_mm.data()[p], want);
    }
  }
  EXPECT_EQ(sensor.read(slot_).code(), StatusCode::end_of_stream);
}

TEST_F(FolderReplayTest, BothZeroAndMaximumMeanNoMeasurement) {
  std::vector<std::uint16_t> raw(kW * kH, 1234);
  raw[0] = 0;
  raw[1] = 65535;
  raw[2] = 65534;
  ASSERT_TRUE(testing::write_png(dir_ / frame_name(0, "depth.png"), kW, kH, raw));
  FolderDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri()).is_ok());
  ASSERT_TRUE(sensor.start().is_ok());
  slot_.allocate(sensor.mode());
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  EXPECT_EQ(slot_.depth_mm.data()[0], 0);
  EXPECT_EQ(slot_.depth_mm.data()[1], 0);
  EXPECT_EQ(slot_.depth_mm.data()[2], 65534);
  EXPECT_EQ(slot_.depth_mm.data()[3], 1234);
}

TEST_F(FolderReplayTest, PoseFileBecomesGroundTruth) {
  add_frame(0, 1);
  add_frame(1, 2);
  // 90 degrees about z, then a translation; 7-Scenes writes tabs and e-notation.
  testing::write_text(dir_ / frame_name(0, "pose.txt"),
                      "0\t-1\t0\t1.5e+000\n1\t0\t0\t-2.0e-001\n0\t0\t1\t3\n0\t0\t0\t1\n");
  FolderDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri()).is_ok());
  ASSERT_TRUE(sensor.start().is_ok());
  slot_.allocate(sensor.mode());
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  ASSERT_TRUE(slot_.has_ground_truth);
  EXPECT_TRUE(slot_.T_world_from_cam_truth.translation().isApprox(Eigen::Vector3d(1.5, -0.2, 3.0)));
  EXPECT_TRUE((slot_.T_world_from_cam_truth.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  EXPECT_FALSE(slot_.has_ground_truth);  // frame 1 has no pose file
}

TEST_F(FolderReplayTest, NonFinitePoseMeansNoGroundTruth) {
  add_frame(0, 1);
  testing::write_text(dir_ / frame_name(0, "pose.txt"),
                      "-inf -inf -inf -inf\n-inf -inf -inf -inf\n"
                      "-inf -inf -inf -inf\n-inf -inf -inf -inf\n");
  FolderDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri()).is_ok());
  EXPECT_FALSE(sensor.frames()[0].has_ground_truth);
}

TEST_F(FolderReplayTest, MalformedPoseFileIsCorruptAndNamed) {
  add_frame(0, 1);
  const fs::path file = dir_ / frame_name(0, "pose.txt");
  FolderDepthSensor sensor;
  for (const char* bad : {"1 0 0 0\n0 1 0 0\n0 0 1 0\n",              // 12 numbers
                          "1 0 0 0\n0 1 0 0\n0 0 1 zero\n0 0 0 1\n",  // not a number
                          "1 0 0 0\n0 1 0 0\n0 0 1 0\n1 0 0 1\n",     // bottom row
                          "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"}) {  // not a rotation
    testing::write_text(file, bad);
    const Status s = sensor.open(uri());
    EXPECT_EQ(s.code(), StatusCode::corrupt_data) << bad;
    expect_names(s, file.string());
  }
}

TEST_F(FolderReplayTest, IntrinsicsDefaultToSevenScenesWithoutAFile) {
  add_frame(0, 1);
  FolderDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri()).is_ok());
  pipe::Intrinsics K;
  ASSERT_TRUE(sensor.intrinsics(K).is_ok());
  EXPECT_FLOAT_EQ(K.fx, 585.0f);
  EXPECT_FLOAT_EQ(K.fy, 585.0f);
  EXPECT_FLOAT_EQ(K.cx, 320.0f);
  EXPECT_FLOAT_EQ(K.cy, 240.0f);
  EXPECT_EQ(K.width, kW);
  EXPECT_EQ(K.height, kH);
}

TEST_F(FolderReplayTest, IntrinsicsComeFromCameraIntrinsicsFile) {
  add_frame(0, 1);
  testing::write_text(dir_ / "camera-intrinsics.txt", "5.2e2 0 3.1e2\n0 5.3e2 2.4e2\n0 0 1\n");
  FolderDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri()).is_ok());
  pipe::Intrinsics K;
  ASSERT_TRUE(sensor.intrinsics(K).is_ok());
  EXPECT_FLOAT_EQ(K.fx, 520.0f);
  EXPECT_FLOAT_EQ(K.fy, 530.0f);
  EXPECT_FLOAT_EQ(K.cx, 310.0f);
  EXPECT_FLOAT_EQ(K.cy, 240.0f);
}

TEST_F(FolderReplayTest, MalformedIntrinsicsFileIsCorruptAndNamed) {
  add_frame(0, 1);
  const fs::path file = dir_ / "camera-intrinsics.txt";
  testing::write_text(file, "585 0 320 0 585 240 0 0 1 7\n");
  FolderDepthSensor sensor;
  const Status s = sensor.open(uri());
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  expect_names(s, file.string());
  EXPECT_NE(s.message().find("found 10"), std::string::npos) << s.message();
}

TEST_F(FolderReplayTest, FolderWithoutFramesIsNotFound) {
  testing::write_text(dir_ / "frame-000000.color.png", "x");
  FolderDepthSensor sensor;
  const Status s = sensor.open(uri());
  EXPECT_EQ(s.code(), StatusCode::not_found);
  expect_names(s, dir_.string());
}

TEST_F(FolderReplayTest, MissingFolderIsNotFoundAndOtherSchemeInvalid) {
  FolderDepthSensor sensor;
  const fs::path missing = tmp_.path() / "nowhere";
  const Status s = sensor.open("folder:" + missing.string());
  EXPECT_EQ(s.code(), StatusCode::not_found);
  expect_names(s, missing.string());
  EXPECT_EQ(sensor.open("tum:" + dir_.string()).code(), StatusCode::invalid_argument);
}

TEST_F(FolderReplayTest, SameNumberWrittenTwiceIsCorrupt) {
  add_frame(1, 1);
  ASSERT_TRUE(testing::write_png(dir_ / "frame-1.depth.png", kW, kH, testing::pattern(kW, kH, 2)));
  FolderDepthSensor sensor;
  const Status s = sensor.open(uri());
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  expect_names(s, "frame-1.depth.png");
}

TEST_F(FolderReplayTest, FrameOfAnotherSizeFailsWithBothSizes) {
  add_frame(0, 1);
  const fs::path small = dir_ / frame_name(1, "depth.png");
  ASSERT_TRUE(testing::write_png(small, 2, 2, testing::pattern(2, 2, 5)));
  FolderDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri()).is_ok());
  ASSERT_TRUE(sensor.start().is_ok());
  slot_.allocate(sensor.mode());
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  const Status s = sensor.read(slot_);
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  expect_names(s, small.string() + " is 2x2, expected 5x4");
}

}  // namespace
}  // namespace sf::hal::replay
