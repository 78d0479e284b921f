// Bad input through the real binary: each case gives one line on stderr that names the file,
// key or value, and a non-zero exit code.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "depth_png.hpp"
#include "run_command.hpp"

namespace sf::testing {
namespace {

namespace fs = std::filesystem;
const fs::path kClip = fs::path(SF_SOURCE_DIR) / "data" / "tum_fr1_rpy_clip";

// A TUM folder with the clip's first `frames` frames, to damage one of them.
fs::path copy_clip(const TempDir& dir, int frames) {
  const fs::path out = dir.path() / "seq";
  fs::create_directories(out / "depth");
  std::ifstream in(kClip / "depth.txt");
  std::ofstream list(out / "depth.txt");
  std::string line;
  int copied = 0;
  while (std::getline(in, line) && copied < frames) {
    list << line << "\n";
    if (line.empty() || line[0] == '#') continue;
    const std::string file = line.substr(line.find(' ') + 1);
    fs::copy_file(kClip / file, out / file);
    ++copied;
  }
  return out;
}

// The n-th (0-based) depth PNG listed in a TUM folder.
fs::path nth_frame(const fs::path& seq, int n) {
  std::ifstream in(seq / "depth.txt");
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#' && n-- == 0) return seq / line.substr(line.find(' ') + 1);
  return {};
}

void expect_one_line_error(const CommandResult& r, const std::string& needle) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
}

TEST(CliErrors, MissingDirectoryNamesIt) {
  TempDir dir;
  for (const char* scheme : {"tum:", "folder:"}) {
    const auto r = run_scanforge("scan --source " + std::string(scheme) + (dir / "no-such-dir"), dir);
    expect_one_line_error(r, (dir / "no-such-dir") + ": no such directory");
  }
}

TEST(CliErrors, CorruptPngNamesTheFileAndKeepsTheFramesBeforeAsPartialOutputs) {
  TempDir dir;
  const fs::path seq = copy_clip(dir, 4);
  const fs::path bad = nth_frame(seq, 2);
  std::ofstream(bad, std::ios::binary | std::ios::trunc) << "this is not a PNG file at all";
  std::ofstream(dir / "m.ply") << "an earlier, complete scan";
  const auto r = run_scanforge("scan --source tum:" + seq.string() + " --mesh " + (dir / "m.ply") + " --trajectory " +
                                   (dir / "t.txt") + " --stats " + (dir / "s.json"),
                               dir);
  expect_one_line_error(r, bad.filename().string());
  // What was reconstructed before the bad frame is not lost, nor taken for a complete scan,
  // nor written over the earlier one.
  EXPECT_EQ(read_text(dir / "m.ply"), "an earlier, complete scan");
  EXPECT_GT(fs::file_size(dir / "m.partial.ply"), 1000u);
  EXPECT_EQ(count_lines(read_text(dir / "t.partial.txt")), 1 + 2);  // header + the two good frames
  EXPECT_EQ(nlohmann::json::parse(read_text(dir / "s.partial.json"))["frames"].get<int>(), 2);
  EXPECT_FALSE(fs::exists(dir / "t.txt"));
  EXPECT_FALSE(fs::exists(dir / "s.json"));
  EXPECT_NE(r.out.find("partial mesh written to " + (dir / "m.partial.ply")), std::string::npos) << r.out;
}

TEST(CliErrors, SkipBadFramesDropsAndCountsACorruptPngAndTheScanCompletes) {
  TempDir dir;
  const fs::path seq = copy_clip(dir, 5);
  const fs::path bad = nth_frame(seq, 2);
  fs::resize_file(bad, fs::file_size(bad) / 2);  // truncated mid-scan, as a copy cut short
  const auto r = run_scanforge("scan --skip-bad-frames --source tum:" + seq.string() + " --mesh " + (dir / "m.ply") +
                                   " --trajectory " + (dir / "t.txt") + " --stats " + (dir / "s.json"),
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("corrupt frames skipped: 1 (--skip-bad-frames)"), std::string::npos) << r.out;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("scanforge: corrupt frame dropped: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(bad.filename().string()), std::string::npos) << "the line names the bad file: " << r.err;
  EXPECT_EQ(count_lines(read_text(dir / "t.txt")), 1 + 4) << "the bad frame has no pose";
  const auto report = nlohmann::json::parse(read_text(dir / "s.json"));
  EXPECT_EQ(report["frames"].get<int>(), 4);
  EXPECT_EQ(report["sensor"]["corrupt_dropped"].get<int>(), 1);
  EXPECT_FALSE(report.value("partial", false));
  EXPECT_GT(fs::file_size(dir / "m.ply"), 1000u);
  EXPECT_FALSE(fs::exists(dir / "m.partial.ply"));
}

TEST(CliErrors, MeshThatCannotBeWrittenMakesTheTrajectoryAndReportPartial) {
  TempDir dir;
  const fs::path seq = copy_clip(dir, 3);
  // Files over 8 KiB fail with EFBIG (SIGXFSZ ignored): the mesh does, the other two fit.
  const auto r = run_scanforge("scan --source tum:" + seq.string() + " --mesh " + (dir / "m.ply") + " --trajectory " +
                                   (dir / "t.txt") + " --stats " + (dir / "s.json"),
                               dir, "trap '' XFSZ; ulimit -f 16; ");
  expect_one_line_error(r, "cannot write mesh " + (dir / "m.ply"));
  EXPECT_FALSE(fs::exists(dir / "m.ply"));
  EXPECT_FALSE(fs::exists(dir / "t.txt")) << "a trajectory beside no mesh";
  EXPECT_EQ(count_lines(read_text(dir / "t.partial.txt")), 1 + 3);
  const auto report = nlohmann::json::parse(read_text(dir / "s.partial.json"));
  EXPECT_EQ(report["partial"].get<bool>(), true);
  EXPECT_EQ(report["frames"].get<int>(), 3);
}

TEST(CliErrors, TruncatedPngNamesTheFile) {
  TempDir dir;
  const fs::path seq = copy_clip(dir, 3);
  const fs::path bad = nth_frame(seq, 1);
  fs::resize_file(bad, fs::file_size(bad) / 2);
  const auto r = run_scanforge("scan --source tum:" + seq.string() + " --mesh " + (dir / "m.ply"), dir);
  expect_one_line_error(r, bad.filename().string());
}

TEST(CliErrors, FrameOfAnotherSizeNamesTheFileAndBothSizes) {
  TempDir dir;
  const fs::path seq = copy_clip(dir, 3);
  const fs::path bad = nth_frame(seq, 1);
  write_png16(bad, pipe::DepthImage(320, 240, 5000));
  const auto r = run_scanforge("scan --source tum:" + seq.string() + " --mesh " + (dir / "m.ply"), dir);
  expect_one_line_error(r, bad.filename().string());
  EXPECT_NE(r.err.find("320x240"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("640x480"), std::string::npos) << r.err;
}

TEST(CliErrors, UnknownConfigKeyIsNamed) {
  TempDir dir;
  std::ofstream(dir / "bad.toml") << "[icp]\nbogus_threshold = 3\n";
  const auto r = run_scanforge("scan --frames 1 --config " + (dir / "bad.toml") + " --mesh " + (dir / "m.ply"), dir);
  expect_one_line_error(r, "unknown key 'icp.bogus_threshold'");
  EXPECT_NE(r.err.find("bad.toml"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "m.ply"));
}

TEST(CliErrors, OutOfRangeConfigValueIsNamedWithItsRange) {
  TempDir dir;
  std::ofstream(dir / "bad.toml") << "[volume]\nresolution = 5000\n";
  const auto r = run_scanforge("scan --frames 1 --config " + (dir / "bad.toml") + " --mesh " + (dir / "m.ply"), dir);
  expect_one_line_error(r, "volume.resolution = 5000 is out of range");
}

TEST(CliErrors, UnknownSourceSchemeAndBadIntrinsicsAreNamed) {
  TempDir dir;
  expect_one_line_error(run_scanforge("scan --source kinect2:0", dir), "kinect2:0");
  expect_one_line_error(run_scanforge("scan --frames 1 --intrinsics 1,2,3", dir), "--intrinsics '1,2,3'");
  // A subnormal focal length is positive, but 1/f is infinite.
  expect_one_line_error(run_scanforge("scan --frames 1 --intrinsics 1e-45,525,319.5,239.5", dir),
                        "--intrinsics '1e-45,525,319.5,239.5': expected");
  expect_one_line_error(run_scanforge("scan --frames '1\n2'", dir), "got '1\\n2'");
  for (const char* frames : {"0", "-1", "abc", "1.5", "99999999999999999999999"})
    expect_one_line_error(run_scanforge(std::string("scan --frames ") + frames, dir),
                          "--frames: must be a positive whole number, got '" + std::string(frames) + "'");
  for (const char* scale : {"0", "-5000", "nan", "inf", "5k"})
    expect_one_line_error(run_scanforge(std::string("scan --depth-scale ") + scale, dir),
                          "--depth-scale: must be a positive number, got '" + std::string(scale) + "'");
}

TEST(CliErrors, UnknownSubcommandIsNamedWithTheKnownOnes) {
  TempDir dir;
  const auto r = run_scanforge("bench --source synthetic:tabletop", dir);
  expect_one_line_error(r, "unknown subcommand 'bench' (this build has scan, record, run, devices");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(run_scanforge("", dir).exit_code, 2);
}

TEST(CliErrors, ComputeSizeThatDoesNotDivideTheInputNamesTheKeyAndTheSource) {
  TempDir dir;
  std::ofstream(dir / "cw.toml") << "[compute]\nwidth = 300\n";
  const auto r = run_scanforge("scan --frames 1 --config " + (dir / "cw.toml"), dir);
  expect_one_line_error(r, "cw.toml: compute.width 300 does not divide the input width 640");
  EXPECT_NE(r.err.find("synthetic:"), std::string::npos) << r.err;
}

TEST(CliErrors, ControlCharactersInPathsAreEscapedSoTheErrorStaysOneLine) {
  TempDir dir;
  expect_one_line_error(run_scanforge("scan --mesh '" + (dir / "no\ndir/x.ply") + "'", dir), "no\\ndir/x.ply");
  expect_one_line_error(run_scanforge("scan --config '" + (dir / "no\nfile.toml") + "'", dir), "no\\nfile.toml");
  expect_one_line_error(run_scanforge("scan --source 'folder:" + (dir / "a\tb") + "'", dir), "a\\tb");
}

TEST(CliErrors, UnwritableOutputsAreNamedBeforeAnyFrameIsScanned) {
  TempDir dir;
  auto r = run_scanforge("scan --mesh " + (dir / "missing-dir/m.ply"), dir);
  expect_one_line_error(r, "missing-dir/m.ply");
  EXPECT_EQ(r.out, "") << "it scanned before finding out";
  r = run_scanforge("scan --trajectory " + (dir / "missing-dir/t.txt"), dir);
  expect_one_line_error(r, "missing-dir/t.txt");
  r = run_scanforge("scan --mesh " + (dir / "m.xyz"), dir);
  expect_one_line_error(r, ".xyz");
  EXPECT_EQ(r.out, "");
  // A directory where a file should go, or a device: refused up front, never renamed over.
  fs::create_directories(dir / "d.ply");
  r = run_scanforge("scan --mesh " + (dir / "d.ply"), dir);
  expect_one_line_error(r, "d.ply: it is a directory");
  EXPECT_EQ(r.out, "");
  // Through a symlink, the directory that counts is the target's.
  fs::create_symlink(dir / "gone/m.ply", dir / "link.ply");
  r = run_scanforge("scan --mesh " + (dir / "link.ply"), dir);
  expect_one_line_error(r, "link.ply (-> " + (dir / "gone/m.ply") + "): No such file or directory");
  EXPECT_EQ(r.out, "");
  r = run_scanforge("scan --frames 1 --stats /dev/null", dir);
  expect_one_line_error(r, "/dev/null: not a regular file");
  EXPECT_EQ(r.out, "");
}

}  // namespace
}  // namespace sf::testing
