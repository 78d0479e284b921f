// The Kinect v1 stack end to end under Debian's real fakenect (libfreenect-bin 0.5.3):
// `scanforge record --format fakenect` writes a dump of real TUM frames, `fakenect DUMP CMD`
// runs CMD against fakenect's libfreenect, and the freenect backend reads the dump back as if
// it were a Kinect. The dump holds 11-bit disparity, so what comes back is the recorded depth
// quantised to the Kinect's disparity steps; the trajectory must stay within 15% of the
// direct scan's ATE. fakenect hands over only a 32-bit device clock, so poses are matched to
// the direct scan frame by frame.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hal/freenect/depth_sensor_freenect.hpp"
#include "hal/kinect_disparity.hpp"
#include "hal/replay/depth_sensor_tum.hpp"
#include "run_command.hpp"

namespace sf::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 30;
// TUM's published freiburg1 pinhole, given to both scans so that only the depth differs.
constexpr const char* kIntrinsics = "517.3,516.5,318.6,255.3";

fs::path clip() { return fs::path(SF_SOURCE_DIR) / "data" / "tum_fr1_rpy_clip"; }

bool have_fakenect() { return std::system("command -v fakenect >/dev/null 2>&1") == 0; }

struct Pose {
  double t = 0;
  std::string rest;  // "tx ty tz qx qy qz qw"
  double x = 0, y = 0, z = 0;
};

std::vector<Pose> read_trajectory(const std::string& path) {
  std::ifstream in(path);
  std::vector<Pose> poses;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    Pose p;
    fields >> p.t >> p.x >> p.y >> p.z;
    const std::size_t first_space = line.find(' ');
    p.rest = line.substr(first_space + 1);
    poses.push_back(p);
  }
  return poses;
}

// scanforge ARGS under the real wrapper, `fakenect DUMP scanforge ARGS`, in dir.
CommandResult run_under_fakenect(const std::string& dump, const std::string& args, const TempDir& dir) {
  const std::string out = dir / "stdout.txt";
  const std::string err = dir / "stderr.txt";
  const std::string command = "cd '" + dir.path().string() + "' && fakenect '" + dump + "' " +
                              std::string(SF_SCANFORGE_BIN) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

// Records the clip's first kFrames frames as a fakenect dump through the binary.
void record_dump(const TempDir& dir, const std::string& dump) {
  const auto r = run_scanforge("record --source tum:" + clip().string() + " --format fakenect --out " + dump +
                                   " --frames " + std::to_string(kFrames),
                               dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(fs::path(dump) / "INDEX.txt"));
}

// Runs this test binary again under `fakenect dump`, with only `test` (its child half) selected.
void run_child(const std::string& dump, const std::string& test, const TempDir& dir) {
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string log = dir / "child.txt";
  const std::string command =
      "SF_FAKENECT_CHILD=1 fakenect '" + dump + "' '" + self + "' --gtest_filter=" + test + " >'" + log + "' 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << read_text(log);
  EXPECT_NE(read_text(log).find("[  PASSED  ] 1 test"), std::string::npos) << read_text(log);
}

// A dump of three frames of constant disparity, the second with a bit above the 11th.
void write_dump_with_corrupt_frame(const std::string& dump) {
  fs::create_directories(dump);
  std::ofstream index(fs::path(dump) / "INDEX.txt");
  for (int i = 0; i < 3; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "d-%f-%u-%06d.pgm", 100.0 + i / 30.0, 2000000u * i, i);
    index << name << "\n";
    std::ofstream pgm(fs::path(dump) / name, std::ios::binary);
    pgm << "P5 640 480 65535\n";
    std::vector<unsigned char> pixels(640 * 480 * 2);
    const unsigned value = i == 1 ? 0x0800 | 600 : 600 + i;
    for (std::size_t k = 0; k < pixels.size(); k += 2) {
      pixels[k] = static_cast<unsigned char>(value & 0xff);
      pixels[k + 1] = static_cast<unsigned char>(value >> 8);
    }
    pgm.write(reinterpret_cast<const char*>(pixels.data()), static_cast<std::streamsize>(pixels.size()));
  }
}

// The child half of FramesComeBackAsRecordedUpToQuantisation, run under fakenect: reads the
// dump through the freenect backend and the clip directly, side by side.
void check_replay_against_clip() {
  using namespace sf::hal;
  freenect::FreenectDepthSensor kinect;
  ASSERT_TRUE(freenect::fakenect_loaded()) << "the child runs under fakenect";
  const Status opened = kinect.open("freenect");
  ASSERT_TRUE(opened.is_ok()) << opened.message();
  EXPECT_TRUE(kinect.under_fakenect());
  EXPECT_EQ(kinect.mode().format, PixelFormat::disparity11) << "fakenect replays only FREENECT_DEPTH_11BIT";
  EXPECT_EQ(kinect.stream_length(), static_cast<std::uint64_t>(kFrames));
  std::vector<DepthMode> modes;
  ASSERT_TRUE(kinect.list_modes(modes).is_ok());
  ASSERT_EQ(modes.size(), 1u);
  EXPECT_EQ(kinect.set_depth_to_color_registration(true).code(), StatusCode::unsupported);

  replay::TumDepthSensor tum;
  ASSERT_TRUE(tum.open("tum:" + clip().string()).is_ok());
  DepthFrame got, want;
  got.allocate(kinect.mode());
  want.allocate(tum.mode());
  ASSERT_TRUE(kinect.start().is_ok());
  ASSERT_TRUE(tum.start().is_ok());
  const auto& lut = kinect_mm_from_disparity_lut();
  double first_got = 0, first_want = 0;
  for (int i = 0; i < kFrames; ++i) {
    const Status s = kinect.read_for(got, 5000);
    ASSERT_TRUE(s.is_ok()) << "frame " << i << ": " << s.message();
    ASSERT_TRUE(tum.read(want).is_ok());
    EXPECT_EQ(got.index, static_cast<std::uint64_t>(i));
    if (i == 0) first_got = got.timestamp_s, first_want = want.timestamp_s;
    // Spacing kept to the 60 MHz tick (and the microsecond of TUM's timestamps).
    EXPECT_NEAR(got.timestamp_s - first_got, want.timestamp_s - first_want, 2e-6) << "frame " << i;
    // No wrap within a second: the device clock in microseconds is the same clock.
    EXPECT_NEAR(static_cast<double>(got.device_timestamp_us), got.timestamp_s * 1e6, 1.0) << "frame " << i;
    int exact = 0, dropped = 0, worst = 0;
    for (int y = 0; y < freenect::kHeight; ++y) {
      for (int x = 0; x < freenect::kWidth; ++x) {
        const std::uint16_t mm = want.depth_mm.at(x, y);
        const std::uint16_t back = got.depth_mm.at(x, y);
        // Exactly the model's table entry for the disparity the recorder chose.
        ASSERT_EQ(back, lut[kinect_disparity_from_depth_mm(mm)]) << "frame " << i << " at " << x << "," << y;
        if (mm != 0 && back == 0) ++dropped;  // beyond what the model expresses
        if (back != 0) worst = std::max(worst, std::abs(back - mm));
        exact += back == mm;
      }
    }
    EXPECT_EQ(dropped, 0) << "the clip's depths are all within 0.3-10 m";
    EXPECT_LE(worst, 60) << "half a disparity step at the clip's farthest (about 5.5 m)";
    EXPECT_GT(exact, 1000) << "frame " << i;
  }
  const Status end = kinect.read_for(got, 5000);
  EXPECT_EQ(end.code(), StatusCode::end_of_stream) << end.message();
  EXPECT_EQ(kinect.counters().corrupt_dropped, 0u);
  EXPECT_TRUE(kinect.stop().is_ok());
}

TEST(Fakenect, FramesComeBackAsRecordedUpToQuantisation) {
  if (std::getenv("SF_FAKENECT_CHILD")) {
    check_replay_against_clip();
    return;
  }
  if (!have_fakenect()) GTEST_SKIP() << "no fakenect (Debian libfreenect-bin) on PATH";
  if (!fs::exists(clip() / "depth.txt")) GTEST_SKIP() << "no clip at " << clip();
  TempDir dir;
  const std::string dump = dir / "dump";
  record_dump(dir, dump);
  if (HasFatalFailure()) return;
  run_child(dump, "Fakenect.FramesComeBackAsRecordedUpToQuantisation", dir);
}

TEST(Fakenect, CorruptFrameIsDroppedAndCounted) {
  if (std::getenv("SF_FAKENECT_CHILD")) {
    hal::freenect::FreenectDepthSensor kinect;
    ASSERT_TRUE(kinect.open("freenect").is_ok());
    hal::DepthFrame got;
    got.allocate(kinect.mode());
    ASSERT_TRUE(kinect.start().is_ok());
    const auto& lut = hal::kinect_mm_from_disparity_lut();
    ASSERT_TRUE(kinect.read_for(got, 5000).is_ok());
    EXPECT_EQ(got.depth_mm.at(320, 240), lut[600]);
    ASSERT_TRUE(kinect.read_for(got, 5000).is_ok());
    EXPECT_EQ(got.depth_mm.at(320, 240), lut[602]) << "the corrupt frame was skipped";
    EXPECT_EQ(got.index, 1u);
    EXPECT_EQ(kinect.read_for(got, 5000).code(), StatusCode::end_of_stream);
    EXPECT_EQ(kinect.counters().corrupt_dropped, 1u);
    return;
  }
  if (!have_fakenect()) GTEST_SKIP() << "no fakenect (Debian libfreenect-bin) on PATH";
  TempDir dir;
  write_dump_with_corrupt_frame(dir / "dump");
  run_child(dir / "dump", "Fakenect.CorruptFrameIsDroppedAndCounted", dir);
}

TEST(Fakenect, ScanOfDumpTracksWithin15PercentOfDirectAte) {
  if (!have_fakenect()) GTEST_SKIP() << "no fakenect (Debian libfreenect-bin) on PATH";
  if (!fs::exists(clip() / "depth.txt")) GTEST_SKIP() << "no clip at " << clip();
  TempDir dir;
  const std::string dump = dir / "dump";
  record_dump(dir, dump);
  if (HasFatalFailure()) return;
  std::ofstream(dir / "raw.toml") << "[preprocess]\nundistort = false\n";
  const std::string common = std::string(" --intrinsics ") + kIntrinsics + " --config raw.toml --quiet";

  const auto direct = run_scanforge("scan --source tum:" + clip().string() + " --frames " + std::to_string(kFrames) +
                                        common + " --trajectory direct.txt --mesh direct.ply",
                                    dir);
  ASSERT_EQ(direct.exit_code, 0) << direct.err;
  const auto replay =
      run_under_fakenect(dump, "scan --source freenect" + common + " --trajectory fake.txt --mesh fake.ply", dir);
  ASSERT_EQ(replay.exit_code, 0) << replay.err;

  const std::vector<Pose> a = read_trajectory(dir / "direct.txt");
  const std::vector<Pose> b = read_trajectory(dir / "fake.txt");
  ASSERT_EQ(a.size(), static_cast<std::size_t>(kFrames));
  ASSERT_EQ(b.size(), a.size()) << "every frame of the dump reaches the pipeline";
  // Frame by frame: fakenect's clock starts at the dump's first frame, spaced as the source.
  std::ofstream matched(dir / "fake_matched.txt");
  double worst_m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(b[i].t - b[0].t, a[i].t - a[0].t, 2e-6) << "frame " << i;
    worst_m = std::max(worst_m, std::hypot(a[i].x - b[i].x, a[i].y - b[i].y, a[i].z - b[i].z));
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%.6f ", a[i].t);
    matched << stamp << b[i].rest << "\n";
  }
  matched.close();
  EXPECT_LT(worst_m, 0.05) << "the two scans' cameras stay within 5 cm of each other";

  const std::string truth = (clip() / "groundtruth.txt").string();
  const double ate_direct = ate_from_tool(truth, dir / "direct.txt", dir);
  const double ate_fake = ate_from_tool(truth, dir / "fake_matched.txt", dir);
  std::printf("ATE RMSE direct %.4f m, through fakenect %.4f m (%+.1f%%); poses differ by at most %.4f m\n", ate_direct,
              ate_fake, 100.0 * (ate_fake / ate_direct - 1.0), worst_m);
  ASSERT_GT(ate_direct, 0.0);
  ASSERT_GT(ate_fake, 0.0);
  EXPECT_LE(ate_fake, 1.15 * ate_direct) << "the disparity quantisation costs at most 15%";
}

TEST(Fakenect, NoKinectIsOneLineNamingTheBackend) {
  if (hal::freenect::fakenect_loaded()) GTEST_SKIP() << "running under fakenect";
  {
    hal::freenect::FreenectDepthSensor probe;
    std::vector<hal::SensorInfo> found;
    if (probe.enumerate(found).is_ok() && !found.empty()) GTEST_SKIP() << "a Kinect is plugged in";
  }
  TempDir dir;
  const auto r = run_scanforge("scan --source freenect --quiet", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("freenect"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no Kinect v1 found"), std::string::npos) << r.err;
}

TEST(Fakenect, MissingDumpIsOneLineNotFakenectsExit) {
  if (!have_fakenect()) GTEST_SKIP() << "no fakenect (Debian libfreenect-bin) on PATH";
  TempDir dir;
  const auto r = run_under_fakenect(dir / "nothing", "scan --source freenect --quiet", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("FAKENECT_PATH"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("Cannot open file"), std::string::npos) << "fakenect itself never got to fail: " << r.out;
}

}  // namespace
}  // namespace sf::testing
