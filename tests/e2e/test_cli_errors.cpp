// Bad input through the real binary: each case gives one line on stderr that names the file,
// key or value, and a non-zero exit code.
#include <png.h>

#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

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

void write_png16(const fs::path& path, int width, int height) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = PNG_FORMAT_LINEAR_Y;
  std::vector<png_uint_16> pixels(static_cast<std::size_t>(width * height), 5000);
  ASSERT_TRUE(png_image_write_to_file(&image, path.c_str(), 0, pixels.data(), 0, nullptr)) << image.message;
}

void expect_one_line_error(const CommandResult& r, const std::string& needle) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
}

TEST(CliErrors, MissingDirectoryNamesIt) {
  TempDir dir;
  const auto r = run_scanforge("scan --source tum:" + (dir / "no-such-dir"), dir);
  expect_one_line_error(r, "no-such-dir");
}

TEST(CliErrors, CorruptPngNamesTheFileAndKeepsTheFramesBefore) {
  TempDir dir;
  const fs::path seq = copy_clip(dir, 4);
  const fs::path bad = nth_frame(seq, 2);
  std::ofstream(bad, std::ios::binary | std::ios::trunc) << "this is not a PNG file at all";
  const auto r = run_scanforge("scan --source tum:" + seq.string() + " --mesh " + (dir / "m.ply") +
                                   " --trajectory " + (dir / "t.txt"),
                               dir);
  expect_one_line_error(r, bad.filename().string());
  // What was reconstructed before the bad frame is not lost.
  EXPECT_TRUE(fs::exists(dir / "m.ply"));
  EXPECT_EQ(count_lines(read_text(dir / "t.txt")), 1 + 2);  // header + the two good frames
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
  write_png16(bad, 320, 240);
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
  expect_one_line_error(run_scanforge("scan --frames 0", dir), "--frames");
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
}

}  // namespace
}  // namespace sf::testing
