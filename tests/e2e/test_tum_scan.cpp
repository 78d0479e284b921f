// End to end on real Kinect v1 data through the real binary, judged by the TUM benchmark's
// own metric (../shared/tools/ate.py).
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_command.hpp"

namespace sf::testing {
namespace {

namespace fs = std::filesystem;

void check_report(const std::string& path, int frames) {
  std::ifstream in(path);
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["frames"].get<int>(), frames);
  EXPECT_EQ(report["tracked"].get<int>() + report["lost"].get<int>(), frames);
  EXPECT_EQ(report["allocations_after_init"].get<int>(), 0);
  EXPECT_EQ(report["compute_width"].get<int>(), 320);
  for (const char* stage : {"preprocess", "track", "integrate", "raycast"})
    EXPECT_GT(report["stage_ms"][stage]["median"].get<double>(), 0.0) << stage;
  EXPECT_GT(report["peak_rss_mib"].get<double>(), 0.0);
  EXPECT_EQ(report["kernels"].get<std::string>().rfind("fixed-", 0), 0u) << "the fixed engine is the default";
}

// The acceptance run, on the default (fixed) engine: every frame tracked, ATE within 5 cm and
// within 10% of the float reference's on the same frames (docs/performance.md records both figures).
TEST(TumScan, Fr1RpyAll360FramesTrackedWithin5cmAte) {
  const fs::path seq = fs::path(SF_SHARED_DATA_DIR) / "tum_fr1_rpy";
  if (!fs::exists(seq / "depth.txt")) GTEST_SKIP() << "no shared TUM data at " << seq;
  TempDir dir;
  const auto r = run_scanforge("scan --source tum:" + seq.string() + " --trajectory " + (dir / "t.txt") + " --mesh " +
                                   (dir / "m.ply") + " --stats " + (dir / "s.json"),
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_lines(read_text(dir / "t.txt")), 1 + 360);
  const double ate = ate_from_tool((seq / "groundtruth.txt").string(), dir / "t.txt", dir);
  std::printf("fr1/rpy ATE RMSE %.4f m\n", ate);
  EXPECT_GE(ate, 0.0);
  EXPECT_LE(ate, 0.05) << "the acceptance gate";
  EXPECT_LE(ate, 0.03) << "measured 0.025 since depth is undistorted with fr1's lens model";
  check_report(dir / "s.json", 360);
  std::ifstream in(dir / "s.json");
  EXPECT_EQ(nlohmann::json::parse(in)["tracked"].get<int>(), 360);
  EXPECT_GT(fs::file_size(dir / "m.ply"), 10000u);

  { std::ofstream(dir / "float.toml") << "[pipeline]\nkernels = \"float-ref\"\n"; }
  const auto reference = run_scanforge("scan --source tum:" + seq.string() + " --config float.toml --trajectory " +
                                           (dir / "ref.txt") + " --mesh " + (dir / "ref.ply"),
                                       dir);
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  const double ate_ref = ate_from_tool((seq / "groundtruth.txt").string(), dir / "ref.txt", dir);
  std::printf("fr1/rpy ATE RMSE %.4f m on the float reference\n", ate_ref);
  EXPECT_LE(ate, 1.10 * ate_ref) << "the fixed engine within 10% of the float reference";
}

// The clip is the sequence's hardest 2.8 s (a 95 degree turn and back); docs/performance.md has the figure.
TEST(TumScan, ShippedClipTracksEveryFrameWithin5cmAte) {
  const fs::path seq = fs::path(SF_SOURCE_DIR) / "data" / "tum_fr1_rpy_clip";
  TempDir dir;
  const auto r = run_scanforge("scan --source tum:" + seq.string() + " --trajectory " + (dir / "t.txt") + " --mesh " +
                                   (dir / "m.obj") + " --stats " + (dir / "s.json"),
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double ate = ate_from_tool((seq / "groundtruth.txt").string(), dir / "t.txt", dir);
  std::printf("clip ATE RMSE %.4f m\n", ate);
  EXPECT_GE(ate, 0.0);
  EXPECT_LE(ate, 0.05) << "measured 0.041 with undistortion, 0.054 without";
  check_report(dir / "s.json", 85);
  std::ifstream in(dir / "s.json");
  EXPECT_EQ(nlohmann::json::parse(in)["tracked"].get<int>(), 85);
  EXPECT_NE(read_text(dir / "m.obj").find("\nf "), std::string::npos);
}

TEST(TumScan, DefaultRunScansTheSyntheticSceneAndSaysWhereTheMeshIs) {
  TempDir dir;
  const auto r = run_scanforge("scan --frames 10 --mesh " + (dir / "first.stl"), dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("mesh written to " + (dir / "first.stl")), std::string::npos) << r.out;
  EXPECT_GT(fs::file_size(dir / "first.stl"), 84u);
}

}  // namespace
}  // namespace sf::testing
