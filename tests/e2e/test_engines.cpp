// The two engines through the real binary on the shipped real clip: the fixed engine (the
// default) against the float reference it is checked against, its scalar path, and a replay
// paced like a live sensor.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_command.hpp"

namespace sf::testing {
namespace {

namespace fs = std::filesystem;

const fs::path kClip = fs::path(SF_SOURCE_DIR) / "data" / "tum_fr1_rpy_clip";

nlohmann::json report(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

struct Scan {
  CommandResult result;
  nlohmann::json report;
  double ate = -1;
};

Scan scan_clip(const TempDir& dir, const std::string& name, const std::string& extra, const std::string& prefix = "") {
  Scan s;
  s.result =
      run_scanforge("scan --source tum:" + kClip.string() + " --trajectory " + (dir / (name + ".txt")) + " --mesh " +
                        (dir / (name + ".ply")) + " --stats " + (dir / (name + ".json")) + " " + extra,
                    dir, prefix);
  if (s.result.exit_code != 0) return s;
  s.report = report(dir / (name + ".json"));
  s.ate = ate_from_tool((kClip / "groundtruth.txt").string(), dir / (name + ".txt"), dir);
  return s;
}

TEST(Engines, FixedEngineTracksTheClipWithin10PercentOfTheFloatReference) {
  TempDir dir;
  std::ofstream(dir / "float.toml") << "[pipeline]\nkernels = \"float-ref\"\n";
  const Scan fixed = scan_clip(dir, "fixed", "");
  const Scan reference = scan_clip(dir, "float", "--config float.toml");
  ASSERT_EQ(fixed.result.exit_code, 0) << fixed.result.err;
  ASSERT_EQ(reference.result.exit_code, 0) << reference.result.err;
  std::printf("clip ATE RMSE: fixed %.4f m (%s), float reference %.4f m\n", fixed.ate,
              fixed.report["kernels"].get<std::string>().c_str(), reference.ate);
  EXPECT_EQ(reference.report["kernels"], "float-ref");
  EXPECT_EQ(fixed.report["kernels"].get<std::string>().rfind("fixed-", 0), 0u) << fixed.report["kernels"];
  for (const Scan* s : {&fixed, &reference}) {
    EXPECT_EQ(s->report["frames"], 85);
    EXPECT_EQ(s->report["tracked"], 85);
    EXPECT_EQ(s->report["allocations_after_init"], 0);
    EXPECT_EQ(s->report["dropped"], 0) << "a replay is lossless by default";
  }
  EXPECT_GE(fixed.ate, 0.0);
  EXPECT_LE(fixed.ate, 1.10 * reference.ate);
  EXPECT_LE(fixed.report["peak_rss_mib"].get<double>(), 96.0) << "the memory target at 256^3 and 320x240";
}

// Positions (tx ty tz) of a TUM trajectory file, one per pose.
std::vector<Eigen::Vector3d> positions(const std::string& text) {
  std::vector<Eigen::Vector3d> out;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t = 0;
    Eigen::Vector3d p;
    fields >> t >> p.x() >> p.y() >> p.z();
    out.push_back(p);
  }
  return out;
}

// The SIMD bodies compute what the scalar ones do: bit for bit in the image and volume
// kernels, and up to the order of ICP's float partial sums (one per lane, combined in double).
// That moves each frame's pose by micrometres, but tracking compounds it (0.1 to 1 mm after 30
// frames, measured): the two paths must follow the same trajectory within a few millimetres and
// be equally accurate.
TEST(Engines, ForcedScalarPathFollowsTheSameTrajectory) {
  TempDir dir;
  const Scan simd = scan_clip(dir, "simd", "--frames 30");
  const Scan scalar = scan_clip(dir, "scalar", "--frames 30", "export SCANFORGE_FORCE_SCALAR=1; ");
  ASSERT_EQ(simd.result.exit_code, 0) << simd.result.err;
  ASSERT_EQ(scalar.result.exit_code, 0) << scalar.result.err;
  EXPECT_EQ(scalar.report["kernels"], "fixed-scalar");
  EXPECT_EQ(scalar.report["allocations_after_init"], 0);
  const auto a = positions(read_text(dir / "scalar.txt"));
  const auto b = positions(read_text(dir / "simd.txt"));
  ASSERT_EQ(a.size(), 30u);
  ASSERT_EQ(b.size(), 30u);
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i] - b[i]).norm());
  std::printf("scalar vs SIMD: largest position difference %.3f mm over 30 frames; ATE %.4f vs %.4f m\n",
              worst * 1000.0, scalar.ate, simd.ate);
  EXPECT_LT(worst, 0.005);
  EXPECT_NEAR(scalar.ate, simd.ate, 0.1 * simd.ate + 0.0005);
}

// Paced at 30 Hz, the replay behaves like a live sensor: the deadline policy is on, and every
// frame read is either scanned or counted as dropped.
TEST(Engines, RealtimeReplayAccountsForEveryFrame) {
  TempDir dir;
  const Scan s = scan_clip(dir, "rt", "--realtime");
  ASSERT_EQ(s.result.exit_code, 0) << s.result.err;
  EXPECT_EQ(s.report["deadline"]["enabled"], true);
  EXPECT_EQ(s.report["frames"].get<int>() + s.report["dropped"].get<int>(), 85);
  EXPECT_EQ(s.report["allocations_after_init"], 0);
  EXPECT_GT(s.report["tracked"].get<int>(), 0);
  EXPECT_EQ(count_lines(read_text(dir / "rt.txt")), 1 + s.report["frames"].get<int>());
}

}  // namespace
}  // namespace sf::testing
