// The fakenect dump as fakenect 0.5.3 reads it: INDEX.txt naming d-TIME-TICKS files, each a
// one-line PGM header and 640x480 little-endian 11-bit disparities from the shared model.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hal/freenect/depth_sensor_freenect.hpp"
#include "hal/freenect/fakenect_recorder.hpp"
#include "hal/kinect_disparity.hpp"

namespace sf::hal::freenect {
namespace {

namespace fs = std::filesystem;

// A source that only states its mode: the recorder looks at nothing else.
class ModeOnlySensor final : public DepthSensor {
 public:
  explicit ModeOnlySensor(DepthMode mode) : mode_(mode) {}
  Status enumerate(std::vector<SensorInfo>& out) override {
    out.clear();
    return Status::ok();
  }
  Status open(std::string_view) override { return Status::ok(); }
  Status list_modes(std::vector<DepthMode>& out) const override {
    out = {mode_};
    return Status::ok();
  }
  Status select_mode(const DepthMode&) override { return Status::ok(); }
  DepthMode mode() const override { return mode_; }
  Status start() override { return Status::ok(); }
  Status stop() override { return Status::ok(); }
  Status read(DepthFrame&) override { return {StatusCode::end_of_stream, "none"}; }
  Status intrinsics(pipe::Intrinsics&) const override { return Status::ok(); }

 private:
  DepthMode mode_;
};

class FakenectRecorderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("scanforge-fakenect-recorder-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static DepthFrame frame(double t, std::uint16_t base_mm) {
    DepthFrame f;
    f.allocate({kWidth, kHeight, kFps, PixelFormat::depth_mm});
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) f.depth_mm.at(x, y) = static_cast<std::uint16_t>(base_mm + x + y);
    f.depth_mm.at(0, 0) = 0;    // no measurement
    f.depth_mm.at(1, 0) = 150;  // nearer than the Kinect sees
    f.timestamp_s = t;
    return f;
  }

  static std::vector<std::string> index_lines(const fs::path& dir) {
    std::ifstream in(dir / "INDEX.txt");
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }

  fs::path dir_;
  ModeOnlySensor vga_{{kWidth, kHeight, kFps, PixelFormat::depth_mm}};
};

TEST_F(FakenectRecorderTest, WritesIndexAndDepthFilesInFakenectsFormat) {
  FakenectRecorder rec;
  ASSERT_TRUE(rec.open(dir_.string(), vga_).is_ok());
  const DepthFrame f0 = frame(1305031102.175304, 800);
  const DepthFrame f1 = frame(1305031102.211317, 2500);
  ASSERT_TRUE(rec.write(f0).is_ok());
  ASSERT_TRUE(rec.write(f1).is_ok());
  ASSERT_TRUE(rec.close().is_ok());
  EXPECT_EQ(rec.frames_written(), 2u);

  const std::vector<std::string> lines = index_lines(dir_);
  ASSERT_EQ(lines.size(), 2u);
  double times[2];
  unsigned ticks[2];
  for (int i = 0; i < 2; ++i) {
    char type = 0;
    // fakenect.c's own pattern.
    ASSERT_EQ(std::sscanf(lines[i].c_str(), "%c-%lf-%u-%*s", &type, &times[i], &ticks[i]), 3) << lines[i];
    EXPECT_EQ(type, 'd');
    EXPECT_EQ(lines[i].substr(lines[i].size() - 4), ".pgm");
  }
  EXPECT_NEAR(times[0], 1305031102.175304, 1e-6);
  EXPECT_NEAR(times[1] - times[0], 0.036013, 1e-6);  // spacing kept for fakenect's pacing
  EXPECT_EQ(ticks[0], 0u);
  EXPECT_NEAR(static_cast<double>(ticks[1]), 0.036013 * kClockHz, 200.0);  // 60 MHz ticks

  const DepthFrame* frames[2] = {&f0, &f1};
  for (int i = 0; i < 2; ++i) {
    std::ifstream in(dir_ / lines[i], std::ios::binary);
    std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string header = "P5 640 480 65535\n";
    ASSERT_EQ(data.size(), header.size() + 640u * 480u * 2u);
    EXPECT_EQ(data.substr(0, header.size()), header);
    const auto* px = reinterpret_cast<const unsigned char*>(data.data() + header.size());
    const auto& lut = kinect_mm_from_disparity_lut();
    for (int y = 0; y < kHeight; y += 37) {
      for (int x = 0; x < kWidth; x += 13) {
        const std::size_t k = static_cast<std::size_t>(y) * kWidth + x;
        const unsigned d = px[2 * k] | (px[2 * k + 1] << 8);  // little-endian
        const std::uint16_t mm = frames[i]->depth_mm.at(x, y);
        ASSERT_EQ(d, kinect_disparity_from_depth_mm(mm)) << x << "," << y;
        if (mm >= lut[0]) {
          EXPECT_LE(std::abs(lut[d] - mm), 30) << x << "," << y;
        }
      }
    }
    EXPECT_EQ(px[0] | (px[1] << 8), kKinectDisparityInvalid);  // 0 mm
    EXPECT_EQ(px[2] | (px[3] << 8), kKinectDisparityInvalid);  // 150 mm: out of the model
  }
}

TEST_F(FakenectRecorderTest, IndexAppearsOnlyWhenClosed) {
  FakenectRecorder rec;
  ASSERT_TRUE(rec.open(dir_.string(), vga_).is_ok());
  ASSERT_TRUE(rec.write(frame(0.0, 1000)).is_ok());
  EXPECT_FALSE(fs::exists(dir_ / "INDEX.txt"));
  ASSERT_TRUE(rec.close().is_ok());
  EXPECT_TRUE(fs::exists(dir_ / "INDEX.txt"));
  EXPECT_FALSE(fs::exists(dir_ / "INDEX.txt.partial"));
}

TEST_F(FakenectRecorderTest, StreamStartingAtZeroGetsNonZeroTimes) {
  // fakenect takes a time of 0 for "no previous frame" and would not pace the next one.
  FakenectRecorder rec;
  ASSERT_TRUE(rec.open(dir_.string(), vga_).is_ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(rec.write(frame(i / 30.0, 1000)).is_ok());
  ASSERT_TRUE(rec.close().is_ok());
  const std::vector<std::string> lines = index_lines(dir_);
  ASSERT_EQ(lines.size(), 3u);
  double previous = 0.0;
  for (const std::string& line : lines) {
    char type = 0;
    double t = 0;
    unsigned ticks = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%c-%lf-%u-%*s", &type, &t, &ticks), 3);
    EXPECT_GT(t, 0.0);
    EXPECT_GT(t, previous);
    previous = t;
  }
}

TEST_F(FakenectRecorderTest, RefusesSourceThatIsNot640x480) {
  ModeOnlySensor small({320, 240, 30, PixelFormat::depth_mm});
  FakenectRecorder rec;
  const Status status = rec.open(dir_.string(), small);
  EXPECT_EQ(status.code(), StatusCode::invalid_argument);
  EXPECT_NE(status.message().find("320x240"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("640x480"), std::string::npos) << status.message();
}

TEST_F(FakenectRecorderTest, RefusesDirectoryHoldingADump) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "INDEX.txt") << "d-1.0-0-000000.pgm\n";
  FakenectRecorder rec;
  const Status status = rec.open(dir_.string(), vga_);
  EXPECT_EQ(status.code(), StatusCode::invalid_argument);
  EXPECT_NE(status.message().find("INDEX.txt"), std::string::npos) << status.message();
}

TEST_F(FakenectRecorderTest, FrameOfAnotherSizeIsRefused) {
  FakenectRecorder rec;
  ASSERT_TRUE(rec.open(dir_.string(), vga_).is_ok());
  DepthFrame small;
  small.allocate({320, 240, 30, PixelFormat::depth_mm});
  EXPECT_EQ(rec.write(small).code(), StatusCode::invalid_argument);
}

}  // namespace
}  // namespace sf::hal::freenect
