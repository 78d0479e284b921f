#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "hal/replay/depth_sensor_tum.hpp"
#include "hal/replay/replay_files.hpp"
#include "hal/test_replay_fixtures.hpp"

namespace sf::hal::replay {
namespace {

namespace fs = std::filesystem;
using testing::PngKind;
using testing::TempDir;

constexpr int kW = 6;
constexpr int kH = 4;
constexpr double kT0 = 1305031229.528784;
constexpr double kDt = 0.0333;

std::string stamp_text(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

bool contains(const Status& s, const std::string& text) { return s.message().find(text) != std::string::npos; }

class TumReplayTest : public ::testing::Test {
 protected:
  // DIR/depth/<t>.png and DIR/depth.txt (with TUM's three comment lines) for `frames` frames.
  fs::path make(const std::string& name, int frames = 3, int w = kW, int h = kH) {
    const fs::path dir = tmp_.path() / name;
    fs::create_directories(dir / "depth");
    std::ostringstream list;
    list << "# depth maps\n# file: 'test.bag'\n# timestamp filename\n";
    raw_.clear();
    stamps_.clear();
    files_.clear();
    for (int i = 0; i < frames; ++i) {
      const double t = kT0 + i * kDt;
      const std::string rel = "depth/" + stamp_text(t) + ".png";
      raw_.push_back(testing::pattern(w, h, static_cast<std::uint32_t>(100 + i)));
      EXPECT_TRUE(testing::write_png(dir / rel, w, h, raw_.back()));
      list << stamp_text(t) << " " << rel << "\n";
      stamps_.push_back(std::stod(stamp_text(t)));
      files_.push_back((dir / rel).string());
    }
    testing::write_text(dir / "depth.txt", list.str());
    return dir;
  }
  static std::string uri(const fs::path& dir) { return "tum:" + dir.string(); }
  static void expect_names(const Status& s, const std::string& what) {
    EXPECT_TRUE(contains(s, what)) << "'" << s.message() << "' does not name " << what;
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }
  // Opens, starts and allocates the slot; fails the test if any step does.
  void open_and_start(TumDepthSensor& sensor, const fs::path& dir) {
    ASSERT_TRUE(sensor.open(uri(dir)).is_ok());
    ASSERT_TRUE(sensor.start().is_ok());
    slot_.allocate(sensor.mode());
  }

  TempDir tmp_{"tum"};
  std::vector<std::vector<std::uint16_t>> raw_;
  std::vector<double> stamps_;
  std::vector<std::string> files_;
  DepthFrame slot_;
};

TEST_F(TumReplayTest, ReadsFramesInOrderAsRoundedMillimetres) {
  const fs::path dir = make("plain", 3);
  // Rounding cases at 5 raw units per mm: 2 -> 0.4 -> 0, 7 -> 1.4 -> 1, 8 -> 1.6 -> 2, and the top.
  raw_[0][1] = 2;
  raw_[0][2] = 7;
  raw_[0][3] = 8;
  raw_[0][4] = 65535;
  ASSERT_TRUE(testing::write_png(files_[0], kW, kH, raw_[0]));

  TumDepthSensor sensor;
  open_and_start(sensor, dir);
  EXPECT_EQ(sensor.mode(), (DepthMode{kW, kH, 30}));
  for (std::size_t i = 0; i < raw_.size(); ++i) {
    ASSERT_TRUE(sensor.read(slot_).is_ok()) << i;
    EXPECT_EQ(slot_.index, i);
    EXPECT_DOUBLE_EQ(slot_.timestamp_s, stamps_[i]);
    EXPECT_FALSE(slot_.has_ground_truth);
    for (std::size_t p = 0; p < raw_[i].size(); ++p) {
      ASSERT_EQ(slot_.depth_mm.data()[p], static_cast<std::uint16_t>(std::lround(raw_[i][p] / 5.0))) << "pixel " << p;
    }
  }
  EXPECT_EQ(slot_.depth_mm.data()[0], 0);  // pattern() puts a 0 there: no measurement stays 0
  EXPECT_EQ(sensor.read(slot_).code(), StatusCode::end_of_stream);
  EXPECT_EQ(sensor.read(slot_).code(), StatusCode::end_of_stream);
}

TEST_F(TumReplayTest, FirstFrameRoundingMatchesHandValues) {
  const fs::path dir = make("hand", 1);
  raw_[0][1] = 2;
  raw_[0][2] = 7;
  raw_[0][3] = 8;
  raw_[0][4] = 65535;
  ASSERT_TRUE(testing::write_png(files_[0], kW, kH, raw_[0]));
  TumDepthSensor sensor;
  open_and_start(sensor, dir);
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  EXPECT_EQ(slot_.depth_mm.data()[1], 0);
  EXPECT_EQ(slot_.depth_mm.data()[2], 1);
  EXPECT_EQ(slot_.depth_mm.data()[3], 2);
  EXPECT_EQ(slot_.depth_mm.data()[4], 13107);
}

TEST_F(TumReplayTest, RawPerMetreSetsTheScale) {
  const fs::path dir = make("scale", 1);
  TumDepthSensor mm_sensor(1000.0);
  open_and_start(mm_sensor, dir);
  ASSERT_TRUE(mm_sensor.read(slot_).is_ok());
  EXPECT_TRUE(std::equal(raw_[0].begin(), raw_[0].end(), slot_.depth_mm.data()));

  TumDepthSensor half(2000.0);
  open_and_start(half, dir);
  ASSERT_TRUE(half.read(slot_).is_ok());
  for (std::size_t p = 0; p < raw_[0].size(); ++p) {
    ASSERT_EQ(slot_.depth_mm.data()[p], static_cast<std::uint16_t>(std::floor(raw_[0][p] / 2.0 + 0.5)));
  }
}

TEST_F(TumReplayTest, NonPositiveScaleIsInvalidArgument) {
  const fs::path dir = make("badscale", 1);
  TumDepthSensor zero(0.0);
  EXPECT_EQ(zero.open(uri(dir)).code(), StatusCode::invalid_argument);
  TumDepthSensor negative(-5000.0);
  EXPECT_EQ(negative.open(uri(dir)).code(), StatusCode::invalid_argument);
}

TEST_F(TumReplayTest, CallsBeforeOpenOrStartAreNotStarted) {
  const fs::path dir = make("early", 1);
  TumDepthSensor sensor;
  std::vector<DepthMode> modes;
  pipe::Intrinsics K;
  EXPECT_EQ(sensor.start().code(), StatusCode::not_started);
  EXPECT_EQ(sensor.list_modes(modes).code(), StatusCode::not_started);
  EXPECT_EQ(sensor.intrinsics(K).code(), StatusCode::not_started);
  ASSERT_TRUE(sensor.open(uri(dir)).is_ok());
  slot_.allocate(sensor.mode());
  EXPECT_EQ(sensor.read(slot_).code(), StatusCode::not_started);
  ASSERT_TRUE(sensor.start().is_ok());
  EXPECT_TRUE(sensor.read(slot_).is_ok());
  ASSERT_TRUE(sensor.stop().is_ok());
  EXPECT_EQ(sensor.read(slot_).code(), StatusCode::not_started);
}

TEST_F(TumReplayTest, OtherSchemesAreInvalidArgument) {
  const fs::path dir = make("scheme", 1);
  TumDepthSensor sensor;
  for (const std::string& bad : {"folder:" + dir.string(), dir.string(), std::string("tum:"), std::string("TUM:x")}) {
    const Status s = sensor.open(bad);
    EXPECT_EQ(s.code(), StatusCode::invalid_argument) << bad;
    EXPECT_FALSE(sensor.is_open());
  }
}

TEST_F(TumReplayTest, MissingDirectoryIsNotFound) {
  const fs::path dir = tmp_.path() / "does_not_exist";
  TumDepthSensor sensor;
  const Status s = sensor.open(uri(dir));
  EXPECT_EQ(s.code(), StatusCode::not_found);
  expect_names(s, dir.string());
}

TEST_F(TumReplayTest, MissingDepthListIsNotFound) {
  const fs::path dir = make("nolist", 1);
  fs::remove(dir / "depth.txt");
  TumDepthSensor sensor;
  const Status s = sensor.open(uri(dir));
  EXPECT_EQ(s.code(), StatusCode::not_found);
  expect_names(s, (dir / "depth.txt").string());
}

TEST_F(TumReplayTest, MalformedDepthLinesNameFileAndLine) {
  const fs::path dir = make("badline", 1);
  const std::string first = stamp_text(kT0) + " " + fs::relative(files_[0], dir).string() + "\n";
  const std::string header = "# depth maps\n# file\n# timestamp filename\n";
  TumDepthSensor sensor;
  for (const std::string& bad : {std::string("just-one-token"), "abc " + fs::relative(files_[0], dir).string(),
                                 stamp_text(kT0 + 1) + " a.png extra"}) {
    testing::write_text(dir / "depth.txt", header + first + bad + "\n");
    const Status s = sensor.open(uri(dir));
    EXPECT_EQ(s.code(), StatusCode::corrupt_data) << bad;
    expect_names(s, (dir / "depth.txt").string() + ":5");
  }
}

TEST_F(TumReplayTest, TimestampsThatDoNotIncreaseAreCorrupt) {
  const fs::path dir = make("backwards", 2);
  const std::string a = fs::relative(files_[0], dir).string();
  const std::string b = fs::relative(files_[1], dir).string();
  testing::write_text(dir / "depth.txt", stamp_text(kT0 + 1) + " " + a + "\n" + stamp_text(kT0) + " " + b + "\n");
  TumDepthSensor sensor;
  const Status s = sensor.open(uri(dir));
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  expect_names(s, "depth.txt:2");
}

TEST_F(TumReplayTest, ListedPngThatIsMissingIsNotFound) {
  const fs::path dir = make("gone", 3);
  fs::remove(files_[1]);
  TumDepthSensor sensor;
  const Status s = sensor.open(uri(dir));
  EXPECT_EQ(s.code(), StatusCode::not_found);
  expect_names(s, files_[1]);
  expect_names(s, "depth.txt:5");
}

TEST_F(TumReplayTest, EmptyDepthListIsCorrupt) {
  const fs::path dir = make("empty", 1);
  testing::write_text(dir / "depth.txt", "# depth maps\n");
  TumDepthSensor sensor;
  const Status s = sensor.open(uri(dir));
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  expect_names(s, "depth.txt");
}

TEST_F(TumReplayTest, BadFirstFrameFailsOpen) {
  const fs::path dir = make("badfirst", 2);
  ASSERT_TRUE(testing::write_png(files_[0], kW, kH, raw_[0], PngKind::grey8));
  TumDepthSensor sensor;
  const Status s = sensor.open(uri(dir));
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  expect_names(s, files_[0]);
  EXPECT_TRUE(contains(s, "8-bit grey"));
  EXPECT_FALSE(sensor.is_open());
}

TEST_F(TumReplayTest, BadFrameLeavesSlotUntouchedAndStreamMovesOn) {
  const fs::path dir = make("badlater", 6);
  // Frame 1 has a wrong IDAT CRC, 2 is truncated, 3 is RGB, 4 is 8-bit; 5 is good.
  std::vector<std::uint8_t> bytes = testing::read_bytes(files_[1]);
  bytes[testing::chunk_crc_offset(bytes, "IDAT")] ^= 0x10;
  testing::write_bytes(files_[1], bytes);
  bytes = testing::read_bytes(files_[2]);
  bytes.resize(bytes.size() / 2);
  testing::write_bytes(files_[2], bytes);
  ASSERT_TRUE(testing::write_png(files_[3], kW, kH, raw_[3], PngKind::rgb16));
  ASSERT_TRUE(testing::write_png(files_[4], kW, kH, raw_[4], PngKind::grey8));

  TumDepthSensor sensor;
  open_and_start(sensor, dir);
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  const std::vector<std::uint16_t> before(slot_.depth_mm.data(), slot_.depth_mm.data() + slot_.depth_mm.size());
  const double stamp_before = slot_.timestamp_s;

  const char* why[] = {"CRC", "truncated", "16-bit RGB", "8-bit grey"};
  for (int i = 1; i <= 4; ++i) {
    const Status s = sensor.read(slot_);
    EXPECT_EQ(s.code(), StatusCode::corrupt_data) << i;
    expect_names(s, files_[static_cast<std::size_t>(i)]);
    EXPECT_TRUE(contains(s, why[i - 1])) << s.message();
    EXPECT_TRUE(std::equal(before.begin(), before.end(), slot_.depth_mm.data())) << "slot changed by frame " << i;
    EXPECT_EQ(slot_.index, 0u);
    EXPECT_EQ(slot_.timestamp_s, stamp_before);
  }
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  EXPECT_EQ(slot_.index, 5u);
  EXPECT_DOUBLE_EQ(slot_.timestamp_s, stamps_[5]);
  EXPECT_EQ(sensor.read(slot_).code(), StatusCode::end_of_stream);
}

TEST_F(TumReplayTest, FrameOfAnotherSizeNamesBothSizes) {
  const fs::path dir = make("sizes", 2);
  ASSERT_TRUE(testing::write_png(files_[1], 3, 2, testing::pattern(3, 2, 7)));
  TumDepthSensor sensor;
  open_and_start(sensor, dir);
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  const Status s = sensor.read(slot_);
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  expect_names(s, files_[1] + " is 3x2, expected 6x4");
}

TEST_F(TumReplayTest, FileVanishedAfterOpenIsNotFoundAtRead) {
  const fs::path dir = make("vanish", 2);
  TumDepthSensor sensor;
  open_and_start(sensor, dir);
  fs::remove(files_[1]);
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  const Status s = sensor.read(slot_);
  EXPECT_EQ(s.code(), StatusCode::not_found);
  expect_names(s, files_[1]);
}

struct NamedIntrinsics {
  const char* dir_name;
  float fx, fy, cx, cy;
  float k1, k3;  // of the published distortion; 0 for undistorted sequences
};

class TumIntrinsicsByName : public TumReplayTest, public ::testing::WithParamInterface<NamedIntrinsics> {};

TEST_P(TumIntrinsicsByName, FollowTheSequenceName) {
  const NamedIntrinsics& p = GetParam();
  const fs::path dir = make(p.dir_name, 1);
  TumDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri(dir) + "/").is_ok());  // a trailing slash must not hide the name
  pipe::Intrinsics K;
  ASSERT_TRUE(sensor.intrinsics(K).is_ok());
  EXPECT_FLOAT_EQ(K.fx, p.fx);
  EXPECT_FLOAT_EQ(K.fy, p.fy);
  EXPECT_FLOAT_EQ(K.cx, p.cx);
  EXPECT_FLOAT_EQ(K.cy, p.cy);
  EXPECT_FLOAT_EQ(K.distortion[0], p.k1);
  EXPECT_FLOAT_EQ(K.distortion[4], p.k3);
  EXPECT_EQ(K.distorted(), p.k1 != 0.0f);
  EXPECT_EQ(K.width, kW);
  EXPECT_EQ(K.height, kH);
}

INSTANTIATE_TEST_SUITE_P(
    Sequences, TumIntrinsicsByName,
    ::testing::Values(NamedIntrinsics{"rgbd_dataset_freiburg1_rpy", 517.3f, 516.5f, 318.6f, 255.3f, 0.2624f, 1.1633f},
                      NamedIntrinsics{"tum_fr1_desk", 517.3f, 516.5f, 318.6f, 255.3f, 0.2624f, 1.1633f},
                      NamedIntrinsics{"rgbd_dataset_freiburg2_xyz", 520.9f, 521.0f, 325.1f, 249.7f, 0.2312f, 0.9172f},
                      NamedIntrinsics{"FR3_office", 535.4f, 539.2f, 320.1f, 247.6f, 0.0f, 0.0f},
                      NamedIntrinsics{"my_scan", 525.0f, 525.0f, 319.5f, 239.5f, 0.0f, 0.0f}),
    [](const ::testing::TestParamInfo<NamedIntrinsics>& p) { return std::string(p.param.dir_name); });

TEST_F(TumReplayTest, IntrinsicsFileOverridesTheName) {
  const fs::path dir = make("tum_fr1_override", 1);
  testing::write_text(dir / "camera-intrinsics.txt", "600 0 310.5\n0 601 242\n0 0 1\n");
  TumDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri(dir)).is_ok());
  pipe::Intrinsics K;
  ASSERT_TRUE(sensor.intrinsics(K).is_ok());
  EXPECT_FLOAT_EQ(K.fx, 600.0f);
  EXPECT_FLOAT_EQ(K.fy, 601.0f);
  EXPECT_FLOAT_EQ(K.cx, 310.5f);
  EXPECT_FLOAT_EQ(K.cy, 242.0f);
  EXPECT_FALSE(K.distorted()) << "a 3x3 matrix has no distortion; the name's must not leak in";
  EXPECT_NE(sensor.intrinsics_source().find("camera-intrinsics.txt"), std::string::npos);
}

TEST_F(TumReplayTest, MalformedIntrinsicsFileIsCorrupt) {
  const fs::path dir = make("badk", 1);
  const fs::path file = dir / "camera-intrinsics.txt";
  TumDepthSensor sensor;
  for (const char* bad : {"600 0 310\n0 601 242\n0 0\n", "600 0 310\n0 six 242\n0 0 1\n",
                          "-600 0 310\n0 601 242\n0 0 1\n", "600 0 310\n0 601 242\n0 0 2\n"}) {
    testing::write_text(file, bad);
    const Status s = sensor.open(uri(dir));
    EXPECT_EQ(s.code(), StatusCode::corrupt_data) << bad;
    expect_names(s, file.string());
  }
}

TEST_F(TumReplayTest, GroundTruthIsTheNearestPoseWithin20ms) {
  const fs::path dir = make("truth", 3);
  // Frame 0: poses 10 ms before and 4 ms after, the later is nearer. Frame 1: nearest is
  // 25 ms away, so none. Frame 2: an exact match.
  std::ostringstream gt;
  gt << "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  gt << stamp_text(stamps_[0] - 0.010) << " 1 0 0 0 0 0 1\n";
  gt << stamp_text(stamps_[0] + 0.004) << " 2 0 0 0 0 0.7071068 0.7071068\n";
  gt << stamp_text(stamps_[1] + 0.025) << " 3 0 0 0 0 0 1\n";
  gt << stamp_text(stamps_[2]) << " 4 5 6 0 0 0 1\n";
  testing::write_text(dir / "groundtruth.txt", gt.str());

  TumDepthSensor sensor;
  open_and_start(sensor, dir);
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  ASSERT_TRUE(slot_.has_ground_truth);
  EXPECT_NEAR(slot_.T_world_from_cam_truth.translation().x(), 2.0, 1e-12);
  // qz = qw = sqrt(1/2): 90 degrees about z maps camera x onto world y.
  EXPECT_NEAR((slot_.T_world_from_cam_truth.linear() * Eigen::Vector3d::UnitX()).y(), 1.0, 1e-6);
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  EXPECT_FALSE(slot_.has_ground_truth);
  EXPECT_TRUE(slot_.T_world_from_cam_truth.isApprox(pipe::Pose::Identity()));
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  ASSERT_TRUE(slot_.has_ground_truth);
  EXPECT_TRUE(slot_.T_world_from_cam_truth.translation().isApprox(Eigen::Vector3d(4, 5, 6)));
}

TEST_F(TumReplayTest, MalformedGroundTruthNamesFileAndLine) {
  const fs::path dir = make("badtruth", 1);
  const fs::path file = dir / "groundtruth.txt";
  TumDepthSensor sensor;
  for (const char* bad : {"1 2 3 4 0 0 0\n", "1 2 3 4 0 0 x 1\n", "1 2 3 4 0 0 0 0\n"}) {
    testing::write_text(file, std::string("# ground truth\n") + stamp_text(kT0) + " 0 0 0 0 0 0 1\n" + bad);
    const Status s = sensor.open(uri(dir));
    EXPECT_EQ(s.code(), StatusCode::corrupt_data) << bad;
    expect_names(s, file.string() + ":3");
  }
}

TEST_F(TumReplayTest, OffersExactlyOneModeAtThirtyFps) {
  const fs::path dir = make("modes", 1);
  TumDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri(dir)).is_ok());
  std::vector<DepthMode> modes;
  ASSERT_TRUE(sensor.list_modes(modes).is_ok());
  ASSERT_EQ(modes.size(), 1u);
  EXPECT_EQ(modes[0], (DepthMode{kW, kH, 30}));
  EXPECT_TRUE(sensor.select_mode(modes[0]).is_ok());
  const Status s = sensor.select_mode({640, 480, 30});
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_TRUE(contains(s, "640x480")) << s.message();
  std::vector<SensorInfo> found{SensorInfo{}};
  EXPECT_TRUE(sensor.enumerate(found).is_ok());
  EXPECT_TRUE(found.empty());
}

TEST_F(TumReplayTest, SlotOfAnotherSizeIsInvalidArgument) {
  const fs::path dir = make("slot", 1);
  TumDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri(dir)).is_ok());
  ASSERT_TRUE(sensor.start().is_ok());
  DepthFrame wrong;
  wrong.allocate({kW + 1, kH, 30});
  EXPECT_EQ(sensor.read(wrong).code(), StatusCode::invalid_argument);
  DepthFrame none;
  EXPECT_EQ(sensor.read(none).code(), StatusCode::invalid_argument);
}

TEST_F(TumReplayTest, StartRewindsAndSeekJumps) {
  const fs::path dir = make("rewind", 3);
  TumDepthSensor sensor;
  open_and_start(sensor, dir);
  ASSERT_TRUE(sensor.seek(2).is_ok());
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  EXPECT_EQ(slot_.index, 2u);
  EXPECT_EQ(sensor.read(slot_).code(), StatusCode::end_of_stream);
  EXPECT_EQ(sensor.seek(4).code(), StatusCode::invalid_argument);
  ASSERT_TRUE(sensor.stop().is_ok());
  ASSERT_TRUE(sensor.start().is_ok());
  ASSERT_TRUE(sensor.read(slot_).is_ok());
  EXPECT_EQ(slot_.index, 0u);
  EXPECT_DOUBLE_EQ(slot_.timestamp_s, stamps_[0]);
}

TEST_F(TumReplayTest, OpenWhileStartedIsRefused) {
  const fs::path dir = make("reopen", 1);
  TumDepthSensor sensor;
  open_and_start(sensor, dir);
  EXPECT_EQ(sensor.open(uri(dir)).code(), StatusCode::invalid_argument);
  ASSERT_TRUE(sensor.stop().is_ok());
  EXPECT_TRUE(sensor.open(uri(dir)).is_ok());
}

TEST_F(TumReplayTest, ControlCharactersInPathsAndLinesAreEscapedOnOneLine) {
  // A directory name may hold a newline; the message must still be one line.
  const Status missing = TumDepthSensor().open("tum:" + (tmp_.path() / "no\nsuch").string());
  EXPECT_EQ(missing.code(), StatusCode::not_found);
  expect_names(missing, (tmp_.path() / "no\\nsuch").string());

  const fs::path dir = make("ctrl\x1b", 1);
  testing::write_text(dir / "depth.txt", stamp_text(kT0) + " depth/\x01missing.png\n");
  const Status s = TumDepthSensor().open(uri(dir));
  EXPECT_EQ(s.code(), StatusCode::not_found);
  expect_names(s, "ctrl\\x1b/depth.txt:1: ");
  expect_names(s, "depth/\\x01missing.png: no such file");
}

// parse_double is every replay text file's number reader.
TEST(ReplayFiles, ParseDoubleRefusesASecondSignAfterThePlus) {
  for (const char* bad : {"+-1", "+-0", "+-inf", "+-", "++1", "+", "-+1", ""}) {
    double v = 42;
    EXPECT_FALSE(parse_double(bad, v)) << bad;
    EXPECT_EQ(v, 42) << bad;
  }
  double v = 0;
  ASSERT_TRUE(parse_double("+1.5", v));
  EXPECT_EQ(v, 1.5);
  ASSERT_TRUE(parse_double("-2e3", v));
  EXPECT_EQ(v, -2000.0);
  ASSERT_TRUE(parse_double("+inf", v));
  EXPECT_TRUE(std::isinf(v) && v > 0);
}

class ReplayFilesTest : public ::testing::Test {
 protected:
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path file = tmp_.path() / name;
    testing::write_text(file, text);
    return file;
  }
  static void expect_one_line_naming(const Status& s, const std::string& file, const std::string& what) {
    EXPECT_EQ(s.code(), StatusCode::corrupt_data) << s.message();
    EXPECT_EQ(s.message().rfind(file, 0), 0u) << "'" << s.message() << "' does not start with " << file;
    EXPECT_TRUE(contains(s, what)) << "'" << s.message() << "' does not name " << what;
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }
  TempDir tmp_{"files"};
};

TEST_F(ReplayFilesTest, FocalLengthOrCentreThatDoesNotFitAFloatIsRefusedByField) {
  struct Case {
    const char* text;
    const char* field;
  };
  // Each passes the checks in double; as a float it would be inf, 0 or subnormal (1/f = inf).
  for (const Case c : {Case{"585 0 320\n0 5e+85 240\n0 0 1\n", "fy (entry 5) = 5e+85"},
                       Case{"1e-300 0 320\n0 585 240\n0 0 1\n", "fx (entry 1) = 1e-300"},
                       Case{"1e-40 0 320\n0 585 240\n0 0 1\n", "fx (entry 1) = 1e-40"},
                       Case{"585 0 1e39\n0 585 240\n0 0 1\n", "cx (entry 3) = 1e+39"},
                       Case{"585 0 320\n0 585 -1e300\n0 0 1\n", "cy (entry 6) = -1e+300"}}) {
    const fs::path file = write("camera-intrinsics.txt", c.text);
    CameraMatrix m{-1, -2, -3, -4};
    const Status s = read_camera_intrinsics(file, m);
    expect_one_line_naming(s, file.string(), c.field);
    EXPECT_TRUE(m.fx == -1 && m.fy == -2 && m.cx == -3 && m.cy == -4) << "output changed for " << c.field;
  }
  // Small but normal focal lengths and a centre that rounds to 0 are floats like any other.
  const fs::path file = write("camera-intrinsics.txt", "1e-3 0 1e-300\n0 3e38 -240\n0 0 1\n");
  CameraMatrix m;
  ASSERT_TRUE(read_camera_intrinsics(file, m).is_ok());
  EXPECT_FLOAT_EQ(m.fx, 1e-3f);
  EXPECT_FLOAT_EQ(m.fy, 3e38f);
  EXPECT_EQ(m.cx, 0.0f);
  EXPECT_FLOAT_EQ(m.cy, -240.0f);
}

TEST_F(ReplayFilesTest, HugeQuaternionComponentIsItsRotationNotTheIdentity) {
  // qy = 1e200: its square overflows, but the quaternion is a half turn about y.
  const fs::path file = write("groundtruth.txt", "1.0 1 2 3 0 1e200 0 1\n");
  std::vector<TimedPose> poses;
  ASSERT_TRUE(read_tum_trajectory(file, poses).is_ok());
  ASSERT_EQ(poses.size(), 1u);
  const Eigen::Matrix3d half_turn_y = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_LT((poses[0].T_world_from_cam.linear() - half_turn_y).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(poses[0].T_world_from_cam.translation(), Eigen::Vector3d(1, 2, 3));
}

TEST_F(ReplayFilesTest, QuaternionWhoseLengthOverflowsOrVanishesIsCorruptNamingTheLine) {
  // The first overflows even when scaled; the others are shorter than 1e-6 (squares underflow).
  for (const char* q : {"1.5e308 1.5e308 0 0", "0 0 0 1e-7", "1e-200 0 0 1e-200", "0 0 0 0"}) {
    const fs::path file = write("groundtruth.txt", std::string("# tx ty tz qx qy qz qw\n1.0 0 0 0 ") + q + "\n");
    std::vector<TimedPose> poses;
    const Status s = read_tum_trajectory(file, poses);
    expect_one_line_naming(s, file.string() + ":2", "quaternion");
  }
}

}  // namespace
}  // namespace sf::hal::replay
