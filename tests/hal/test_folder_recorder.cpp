// The 7-Scenes folder writer against the folder reader: what is written reads back exactly.
#include "hal/replay/folder_recorder.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>

#include "hal/replay/depth_sensor_folder.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"

namespace sf::hal::replay {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const char* name) {
  const fs::path dir =
      fs::temp_directory_path() / (std::string("scanforge-folder-rec-") + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(FolderRecorder, SyntheticFramesPosesAndIntrinsicsReadBackExactly) {
  const fs::path dir = fresh_dir("roundtrip");
  synthetic::SyntheticDepthSensor source;
  ASSERT_TRUE(source.open("synthetic:tabletop?frames=3").is_ok());
  FolderFrameRecorder recorder;
  ASSERT_TRUE(recorder.open(dir.string(), source).is_ok());
  std::vector<DepthFrame> sent(3);
  ASSERT_TRUE(source.start().is_ok());
  for (auto& frame : sent) {
    frame.allocate(source.mode());
    ASSERT_TRUE(source.read(frame).is_ok());
    frame.depth_mm.at(0, 0) = 65534;  // the largest depth 7-Scenes can hold
    ASSERT_TRUE(recorder.write(frame).is_ok());
  }
  ASSERT_TRUE(recorder.close().is_ok());

  FolderDepthSensor folder;
  ASSERT_TRUE(folder.open("folder:" + dir.string()).is_ok());
  pipe::Intrinsics a, b;
  ASSERT_TRUE(source.intrinsics(a).is_ok());
  ASSERT_TRUE(folder.intrinsics(b).is_ok());
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.cx, b.cx);
  EXPECT_EQ(a.cy, b.cy);
  DepthFrame got;
  got.allocate(folder.mode());
  ASSERT_TRUE(folder.start().is_ok());
  for (const DepthFrame& want : sent) {
    ASSERT_TRUE(folder.read(got).is_ok());
    EXPECT_TRUE(std::equal(want.depth_mm.data(), want.depth_mm.data() + want.depth_mm.size(), got.depth_mm.data()));
    ASSERT_TRUE(got.has_ground_truth);
    EXPECT_TRUE(got.T_world_from_cam_truth.isApprox(want.T_world_from_cam_truth, 1e-12));
  }
  EXPECT_EQ(folder.read(got).code(), StatusCode::end_of_stream);
  fs::remove_all(dir);
}

TEST(FolderRecorder, RefusesAFrameOfAnotherSize) {
  const fs::path dir = fresh_dir("size");
  synthetic::SyntheticDepthSensor source;
  ASSERT_TRUE(source.open("synthetic:tabletop?frames=1").is_ok());
  FolderFrameRecorder recorder;
  ASSERT_TRUE(recorder.open(dir.string(), source).is_ok());
  DepthFrame small;
  small.allocate({320, 240, 30});
  const Status s = recorder.write(small);
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_EQ(s.message(), "folder: frame 0 is 320x240, the recording is 640x480");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sf::hal::replay
