// Whole scans through the real binary on the other sources: a 7-Scenes style folder made from
// the shipped real clip, and the synthetic scene judged by ../shared/tools/ate.py. Also what a
// scan that reconstructs nothing does to its outputs.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "depth_png.hpp"
#include "hal/replay/depth_sensor_tum.hpp"
#include "hal/replay/png_depth.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"
#include "run_command.hpp"

namespace sf::testing {
namespace {

namespace fs = std::filesystem;
const fs::path kClip = fs::path(SF_SOURCE_DIR) / "data" / "tum_fr1_rpy_clip";
const fs::path kAteTool = fs::path(SF_SOURCE_DIR) / ".." / "shared" / "tools" / "ate.py";

void write_tum_pose(std::FILE* file, double timestamp_s, const pipe::Pose& T) {
  const Eigen::Vector3d t = T.translation();
  const Eigen::Quaterniond q(T.linear());
  std::fprintf(file, "%.6f %.6f %.6f %.6f %.7f %.7f %.7f %.7f\n", timestamp_s, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(),
               q.w());
}

// The clip's first `frames` frames as frame-XXXXXX.depth.png (millimetres), pose.txt files and
// camera-intrinsics.txt, with a band of 65535 ("no measurement" in 7-Scenes) across each
// frame. Writes the poses, stamped i / 30 s, to groundtruth.txt beside it.
fs::path make_folder_from_clip(const TempDir& dir, int frames) {
  const fs::path out = dir.path() / "folder";
  fs::create_directories(out);
  hal::replay::TumDepthSensor tum;
  EXPECT_TRUE(tum.open("tum:" + kClip.string()).is_ok());
  pipe::Intrinsics K;
  EXPECT_TRUE(tum.intrinsics(K).is_ok());
  std::ofstream(out / "camera-intrinsics.txt") << K.fx << " 0 " << K.cx << "\n0 " << K.fy << " " << K.cy << "\n0 0 1\n";
  hal::DepthFrame slot;
  slot.allocate(tum.mode());
  EXPECT_TRUE(tum.start().is_ok());
  std::FILE* truth = std::fopen((dir / "groundtruth.txt").c_str(), "w");
  for (int i = 0; i < frames && tum.read(slot).is_ok(); ++i) {
    EXPECT_TRUE(slot.has_ground_truth);
    for (int y = 200; y < 210; ++y)
      for (int x = 0; x < slot.depth_mm.width(); ++x) slot.depth_mm.at(x, y) = 65535;
    char name[64];
    std::snprintf(name, sizeof name, "frame-%06d", i);
    write_png16(out / (std::string(name) + ".depth.png"), slot.depth_mm);
    std::ofstream pose(out / (std::string(name) + ".pose.txt"));
    pose.precision(9);
    pose << slot.T_world_from_cam_truth.matrix() << "\n";
    write_tum_pose(truth, i / 30.0, slot.T_world_from_cam_truth);
  }
  std::fclose(truth);
  return out;
}

std::vector<double> timestamps(const fs::path& trajectory) {
  std::ifstream in(trajectory);
  std::vector<double> out;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out.push_back(std::stod(line));
  return out;
}

TEST(CliScan, FolderOfRealFramesInMillimetresTracksAndStampsFramesAtThirtyHertz) {
  if (!fs::exists(kAteTool)) GTEST_SKIP() << "no " << kAteTool;
  TempDir dir;
  constexpr int kFrames = 30;
  const fs::path folder = make_folder_from_clip(dir, kFrames);
  {
    // The folder holds what was written: millimetres, and 65535 where the band is.
    hal::replay::PngDepthDecoder decoder;
    decoder.reserve_rows(480);
    pipe::DepthImage back(640, 480);
    ASSERT_TRUE(decoder.decode((folder / "frame-000000.depth.png").c_str(), back.view()).is_ok());
    EXPECT_EQ(back.at(320, 205), 65535);
    EXPECT_GT(back.at(320, 100), 300);
    EXPECT_LT(back.at(320, 100), 6000);
  }
  const auto r = run_scanforge("scan --source folder:" + folder.string() + " --trajectory " + (dir / "t.txt") +
                                   " --mesh " + (dir / "m.ply") + " --stats " + (dir / "s.json"),
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<double> stamps = timestamps(dir / "t.txt");
  ASSERT_EQ(stamps.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) EXPECT_NEAR(stamps[static_cast<std::size_t>(i)], i / 30.0, 1e-6) << i;
  const double ate = ate_from_tool(dir / "groundtruth.txt", dir / "t.txt", dir);
  EXPECT_GE(ate, 0.0);
  std::printf("folder (clip's first %d frames) ATE RMSE %.4f m\n", kFrames, ate);
  EXPECT_LE(ate, 0.03) << "the same frames as the TUM clip's first second";
  const auto report = nlohmann::json::parse(read_text(dir / "s.json"));
  EXPECT_EQ(report["tracked"].get<int>(), kFrames);
  // Floats of the config go into the report as the decimals they were written as.
  EXPECT_EQ(report["volume"]["truncation_m"].get<double>(), 0.08);
  EXPECT_GT(fs::file_size(dir / "m.ply"), 10000u);
}

TEST(CliScan, SyntheticTabletopThroughTheBinaryIsWithin5mmAteByTheTumTool) {
  if (!fs::exists(kAteTool)) GTEST_SKIP() << "no " << kAteTool;
  TempDir dir;
  const std::string uri = "synthetic:tabletop?frames=40";
  // The ground truth, from the same scene the binary renders.
  hal::synthetic::SyntheticDepthSensor sensor;
  ASSERT_TRUE(sensor.open(uri).is_ok());
  hal::DepthFrame slot;
  slot.allocate(sensor.mode());
  ASSERT_TRUE(sensor.start().is_ok());
  std::FILE* truth = std::fopen((dir / "groundtruth.txt").c_str(), "w");
  while (sensor.read(slot).is_ok()) write_tum_pose(truth, slot.timestamp_s, slot.T_world_from_cam_truth);
  std::fclose(truth);

  const auto r = run_scanforge("scan --source '" + uri + "' --config " + SF_SOURCE_DIR + "/config/object.toml" +
                                   " --trajectory " + (dir / "t.txt") + " --mesh " + (dir / "m.stl"),
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_lines(read_text(dir / "t.txt")), 1 + 40);
  const double ate = ate_from_tool(dir / "groundtruth.txt", dir / "t.txt", dir);
  EXPECT_GE(ate, 0.0);
  std::printf("synthetic:tabletop through the binary: ATE RMSE %.4f m\n", ate);
  EXPECT_LE(ate, 0.005);
}

TEST(CliScan, ScanThatReconstructsNothingFailsAndLeavesTheEarlierMeshAlone) {
  TempDir dir;
  const fs::path folder = dir.path() / "blank";
  fs::create_directories(folder);
  std::ofstream(folder / "camera-intrinsics.txt") << "585 0 320\n0 585 240\n0 0 1\n";
  pipe::DepthImage blank(640, 480);
  for (int i = 0; i < 3; ++i) {
    std::fill(blank.data(), blank.data() + blank.size(), i == 1 ? 65535 : 0);  // both mean "no measurement"
    write_png16(folder / ("frame-00000" + std::to_string(i) + ".depth.png"), blank);
  }
  std::ofstream(dir / "m.ply") << "an earlier, complete scan";
  const auto r = run_scanforge(
      "scan --source folder:" + folder.string() + " --mesh " + (dir / "m.ply") + " --stats " + (dir / "s.json"), dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("no surface was reconstructed from 3 frames of folder:" + folder.string()), std::string::npos)
      << r.err;
  EXPECT_EQ(read_text(dir / "m.ply"), "an earlier, complete scan");
  EXPECT_FALSE(fs::exists(dir / "m.partial.ply")) << "an empty mesh is nothing to keep";
  const auto report = nlohmann::json::parse(read_text(dir / "s.partial.json"));
  EXPECT_EQ(report["frames"].get<int>(), 3);
  EXPECT_EQ(report["tracked"].get<int>(), 0);
}

}  // namespace
}  // namespace sf::testing
