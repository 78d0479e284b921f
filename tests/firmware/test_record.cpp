// `scanforge record` without OpenNI2: the format dispatch, folder recordings of real TUM frames
// read back exactly, and what a refused or failed recording leaves behind. The .oni path runs
// through the real libOpenNI2 in tests/e2e/test_openni2_sim.cpp.
#include "firmware/record.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "hal/replay/depth_sensor_folder.hpp"
#include "hal/replay/depth_sensor_tum.hpp"

namespace sf::fw {
namespace {

namespace fs = std::filesystem;
const fs::path kClip = fs::path(SF_SOURCE_DIR) / "data" / "tum_fr1_rpy_clip";

class RecordTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("scanforge-record-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  int entries() const {
    return static_cast<int>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }

  fs::path dir_;
};

TEST(RecordFormats, DefaultIsOniForOpenNI2SourcesAndFolderOtherwise) {
  EXPECT_EQ(default_record_format("openni2"), "oni");
  EXPECT_EQ(default_record_format("openni2:1d27/0601@1/5"), "oni");
  EXPECT_EQ(default_record_format("oni:/data/take.oni"), "oni");
  EXPECT_EQ(default_record_format("tum:/data/fr1"), "folder");
  EXPECT_EQ(default_record_format("synthetic:tabletop"), "folder");
}

TEST(RecordFormats, DispatchMakesOniAndFolderRecordersAndNamesUnknownFormats) {
  std::unique_ptr<hal::FrameRecorder> recorder;
  if (const Status oni = make_recorder("oni", recorder); oni.code() == StatusCode::unsupported) {
    EXPECT_EQ(oni.message(),
              "record --format oni: this scanforge was built without the openni2 backend "
              "(configure with -DSCANFORGE_WITH_OPENNI2=ON)");
  } else {
    EXPECT_TRUE(oni.is_ok()) << oni.message();
    EXPECT_NE(recorder, nullptr);
  }
  EXPECT_TRUE(make_recorder("folder", recorder).is_ok());
  EXPECT_NE(recorder, nullptr);
  const Status s = make_recorder("avi", recorder);
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_EQ(s.message(), "record --format 'avi': unknown format (use oni, fakenect or folder)");
  EXPECT_EQ(recorder, nullptr);
}

TEST_F(RecordTest, FolderRecordingOfTumFramesReadsBackAsTheSameMillimetres) {
  RecordOptions options{"tum:" + kClip.string(), path("take"), "", 4, 0.0};
  ASSERT_EQ(run_record(options), 0);
  EXPECT_EQ(entries(), 1);  // the folder only: no temporary left beside it
  hal::replay::TumDepthSensor tum;
  hal::replay::FolderDepthSensor folder;
  ASSERT_TRUE(tum.open("tum:" + kClip.string()).is_ok());
  ASSERT_TRUE(folder.open("folder:" + path("take")).is_ok());
  ASSERT_EQ(folder.frames().size(), 4u);
  pipe::Intrinsics a, b;
  ASSERT_TRUE(tum.intrinsics(a).is_ok());
  ASSERT_TRUE(folder.intrinsics(b).is_ok());
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.fy, b.fy);
  EXPECT_EQ(a.cx, b.cx);
  EXPECT_EQ(a.cy, b.cy);
  hal::DepthFrame want, got;
  want.allocate(tum.mode());
  got.allocate(folder.mode());
  ASSERT_TRUE(tum.start().is_ok());
  ASSERT_TRUE(folder.start().is_ok());
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(tum.read(want).is_ok());
    ASSERT_TRUE(folder.read(got).is_ok());
    EXPECT_TRUE(std::equal(want.depth_mm.data(), want.depth_mm.data() + want.depth_mm.size(), got.depth_mm.data()))
        << "frame " << i;
    ASSERT_EQ(got.has_ground_truth, want.has_ground_truth);
    if (want.has_ground_truth) {
      EXPECT_TRUE(got.T_world_from_cam_truth.isApprox(want.T_world_from_cam_truth, 1e-9));
    }
  }
}

TEST_F(RecordTest, OniFromANonOpenNI2SourceIsRefusedBeforeAnythingIsWritten) {
  RecordOptions options{"tum:" + kClip.string(), path("take.oni"), "oni", 2, 0.0};
  EXPECT_EQ(run_record(options), 1);
  EXPECT_EQ(entries(), 0);
}

TEST_F(RecordTest, ANonEmptyFolderIsRefusedAndLeftAlone) {
  fs::create_directories(path("take"));
  std::ofstream(path("take/keep.txt")) << "mine";
  RecordOptions options{"synthetic:tabletop?frames=2", path("take"), "folder", 0, 0.0};
  EXPECT_EQ(run_record(options), 1);
  EXPECT_EQ(entries(), 1);
  EXPECT_EQ(std::distance(fs::directory_iterator(path("take")), fs::directory_iterator()), 1);
}

TEST_F(RecordTest, ASourceThatFailsPartWayLeavesAPartialRecordingNotTheRequestedOne) {
  // A TUM sequence of three frames whose third PNG is cut short.
  const fs::path seq = dir_ / "seq";
  fs::create_directories(seq / "depth");
  std::ifstream list(kClip / "depth.txt");
  std::ofstream out(seq / "depth.txt");
  std::string line;
  int copied = 0;
  while (copied < 3 && std::getline(list, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::string file = line.substr(line.find(' ') + 1);
    fs::copy_file(kClip / file, seq / file);
    out << line << "\n";
    ++copied;
  }
  out.close();
  std::string last;
  for (const auto& entry : fs::directory_iterator(seq / "depth")) last = std::max(last, entry.path().string());
  fs::resize_file(last, fs::file_size(last) / 2);

  RecordOptions options{"tum:" + seq.string(), path("take"), "folder", 0, 0.0};
  EXPECT_EQ(run_record(options), 1);
  EXPECT_FALSE(fs::exists(path("take")));
  hal::replay::FolderDepthSensor partial;
  ASSERT_TRUE(partial.open("folder:" + path("take.partial")).is_ok());
  EXPECT_EQ(partial.frames().size(), 2u);
}

}  // namespace
}  // namespace sf::fw
