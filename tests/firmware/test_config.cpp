#include <filesystem>
#include <utility>

#include <gtest/gtest.h>

#include "firmware/config.hpp"

namespace sf::fw {
namespace {

bool same(const pipe::PipelineConfig& a, const pipe::PipelineConfig& b) {
  const auto& p = a.preprocess;
  const auto& q = b.preprocess;
  return a.kernels == b.kernels && a.deadline.budget_ms == b.deadline.budget_ms && a.compute_width == b.compute_width &&
         a.compute_height == b.compute_height && p.min_depth_m == q.min_depth_m && p.max_depth_m == q.max_depth_m &&
         p.roi_left == q.roi_left && p.roi_top == q.roi_top && p.roi_right == q.roi_right &&
         p.roi_bottom == q.roi_bottom && p.morph_close_radius == q.morph_close_radius &&
         p.erode_radius == q.erode_radius && p.bilateral_radius == q.bilateral_radius &&
         p.bilateral_sigma_space_px == q.bilateral_sigma_space_px &&
         p.bilateral_sigma_depth_m == q.bilateral_sigma_depth_m &&
         a.icp.iterations_coarse_to_fine == b.icp.iterations_coarse_to_fine &&
         a.preprocess.undistort == b.preprocess.undistort && a.icp.distance_threshold_m == b.icp.distance_threshold_m &&
         a.icp.angle_threshold_deg == b.icp.angle_threshold_deg && a.icp.max_residual_m == b.icp.max_residual_m &&
         a.icp.min_inlier_fraction == b.icp.min_inlier_fraction &&
         a.icp.weight_by_depth_noise == b.icp.weight_by_depth_noise &&
         a.icp.max_translation_per_frame_m == b.icp.max_translation_per_frame_m &&
         a.icp.max_rotation_per_frame_deg == b.icp.max_rotation_per_frame_deg &&
         a.volume.resolution == b.volume.resolution && a.volume.size_m == b.volume.size_m &&
         a.volume.truncation_m == b.volume.truncation_m && a.volume.max_weight == b.volume.max_weight &&
         a.volume.first_camera_at == b.volume.first_camera_at &&
         a.raycast.step_fraction_of_truncation == b.raycast.step_fraction_of_truncation;
}

TEST(Config, ShippedDefaultFileEqualsTheBuiltInDefaults) {
  pipe::PipelineConfig loaded;
  loaded.kernels = pipe::KernelEngine::float_ref;
  loaded.deadline.budget_ms = 1.0f;
  loaded.volume.resolution = {1, 2, 3};  // every key must be set by the file
  loaded.icp.iterations_coarse_to_fine = {0, 0, 0};
  std::string error;
  ASSERT_TRUE(load_config(std::string(SF_SOURCE_DIR) + "/config/default.toml", loaded, error)) << error;
  EXPECT_TRUE(same(loaded, pipe::PipelineConfig{}));
}

TEST(Config, ReadsScalarsArraysAndSingleNumbersForVectors) {
  pipe::PipelineConfig c;
  std::string error;
  ASSERT_TRUE(
      parse_config("[volume]\nresolution = 128\nsize_m = [2.0, 1.5, 1]\n[icp]\niterations = [1, 2, 3]\n"
                   "[preprocess]\nmax_depth_m = 3\n",
                   "t.toml", c, error))
      << error;
  EXPECT_EQ(c.volume.resolution, Eigen::Vector3i(128, 128, 128));
  EXPECT_EQ(c.volume.size_m, Eigen::Vector3f(2.0f, 1.5f, 1.0f));
  EXPECT_EQ(c.icp.iterations_coarse_to_fine, (std::array<int, 3>{1, 2, 3}));
  EXPECT_FLOAT_EQ(c.preprocess.max_depth_m, 3.0f);
  EXPECT_FLOAT_EQ(c.preprocess.min_depth_m, 0.3f);  // left out: keeps its default
}

struct BadCase {
  const char* toml;
  const char* message;
};

TEST(Config, BadInputGivesOneLineNamingTheFileAndKey) {
  const BadCase cases[] = {
      {"[icp]\nbogus = 1\n", "t.toml: unknown key 'icp.bogus'"},
      {"[nonsense]\n", "t.toml: unknown key 'nonsense'"},
      {"volume = 3\n", "t.toml: 'volume' must be a table"},
      {"[volume]\nresolution = 5000\n", "t.toml: volume.resolution = 5000 is out of range [8, 1024]"},
      {"[volume]\nresolution = 64.5\n", "t.toml: volume.resolution must be integers"},
      {"[volume]\nmax_weight = 0\n", "t.toml: volume.max_weight = 0 is out of range [1, 255]"},
      {"[icp]\nangle_threshold_deg = \"wide\"\n", "t.toml: icp.angle_threshold_deg must be a number"},
      {"[icp]\niterations = [1, 2]\n", "t.toml: icp.iterations must be 3 integers"},
      {"[icp]\nweight_by_depth_noise = 1\n", "t.toml: icp.weight_by_depth_noise must be true or false"},
      {"[preprocess]\nmin_depth_m = 2.0\nmax_depth_m = 1.0\n", "min_depth_m must be less than"},
      {"[volume]\ntruncation_m = 0.001\n", "volume.truncation_m = 0.001 is smaller than one voxel"},
      {"[volume]\nresolution = 1024\n",
       "t.toml: volume.resolution 1024x1024x1024 needs 3072 MiB, over the 1024 MiB limit"},
      {"[icp\n", "t.toml:1:"},
      {"[icp]\niterations = [4, 5, 0]\n", "t.toml: icp.iterations: the last (finest) level needs at least 1"},
      {"[pipeline]\nkernels = \"neon\"\n", "t.toml: pipeline.kernels = \"neon\" is not \"fixed\" | \"float-ref\""},
      {"[pipeline]\nkernels = 1\n", "t.toml: pipeline.kernels must be \"fixed\" | \"float-ref\""},
      {"[pipeline]\ndeadline_ms = 0\n", "t.toml: pipeline.deadline_ms = 0 is out of range [1, 10000]"},
  };
  for (const BadCase& c : cases) {
    pipe::PipelineConfig config;
    std::string error;
    EXPECT_FALSE(parse_config(c.toml, "t.toml", config, error)) << c.toml;
    EXPECT_NE(error.find(c.message), std::string::npos) << "got: " << error;
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
    EXPECT_TRUE(same(config, pipe::PipelineConfig{})) << "a failed load must not change the config";
  }
}

TEST(Config, ControlCharactersAreRefusedNamingTheLineAndByte) {
  // tests/fuzz/corpus/config/fixed_nul_in_string_desyncs_non_ascii_check.toml's shape: a NUL
  // inside a string once let non-ASCII text reach toml++'s undefined behaviour.
  static constexpr char kWithNul[] = "[icp]\n# fine\niterations = [4, 5, 10] # \"a\0b\xd0\xb4\"\n";
  const std::string with_nul(kWithNul, sizeof kWithNul - 1);
  for (const auto& [text, expected] :
       {std::pair<std::string, std::string>{with_nul, "t.toml:3: control character 0x00"},
        {"[icp]\x01\n", "t.toml:1: control character 0x01"},
        {"[icp]\n\n\x7f = 1\n", "t.toml:3: control character 0x7f"},
        {"[icp]\rx = 1\n", "t.toml:1: control character 0x0d"}}) {
    pipe::PipelineConfig c;
    std::string error;
    EXPECT_FALSE(parse_config(text, "t.toml", c, error));
    EXPECT_EQ(error.rfind(expected, 0), 0u) << error;
  }
  // Tabs and CRLF line ends are TOML.
  pipe::PipelineConfig c;
  std::string error;
  EXPECT_TRUE(parse_config("[icp]\r\n\tdistance_threshold_m = 0.05\t# tab\r\n", "t.toml", c, error)) << error;
  EXPECT_FLOAT_EQ(c.icp.distance_threshold_m, 0.05f);
}

TEST(Config, ADirectoryIsNotAConfig) {
  pipe::PipelineConfig c;
  std::string error;
  EXPECT_FALSE(load_config(SF_SOURCE_DIR, c, error));
  EXPECT_NE(error.find("not a regular file"), std::string::npos) << error;
}

TEST(Config, ControlCharactersInTheFileNameAreEscaped) {
  pipe::PipelineConfig c;
  std::string error;
  EXPECT_FALSE(load_config("/no/such\ndir/x.toml", c, error));
  EXPECT_NE(error.find("/no/such\\ndir/x.toml"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_FALSE(parse_config("[icp]\nbogus = 1\n", "a\tb.toml", c, error));
  EXPECT_EQ(error.rfind("a\\tb.toml: unknown key", 0), 0u) << error;
}

TEST(Config, MissingFileIsNamed) {
  pipe::PipelineConfig c;
  std::string error;
  EXPECT_FALSE(load_config("/no/such/scanforge.toml", c, error));
  EXPECT_NE(error.find("/no/such/scanforge.toml"), std::string::npos);
  EXPECT_NE(error.find("No such file"), std::string::npos);
}

}  // namespace
}  // namespace sf::fw

namespace sf::fw {
namespace {

TEST(Config, EveryShippedConfigLoads) {
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(SF_SOURCE_DIR) + "/config")) {
    if (entry.path().extension() != ".toml") continue;
    // `run --config` files: test_appliance_config.cpp loads those.
    if (entry.path().filename().string().starts_with("appliance")) continue;
    pipe::PipelineConfig c;
    std::string error;
    EXPECT_TRUE(load_config(entry.path().string(), c, error)) << error;
    ++loaded;
  }
  EXPECT_GE(loaded, 2);
}

}  // namespace
}  // namespace sf::fw

namespace sf::fw {
namespace {

// Found by fuzz_config: each message must stay on one line, and non-ASCII bare keys must never
// reach toml++ 3.3.0, which has undefined behaviour on some of them.
TEST(Config, HostileInputStillGivesOneLineErrors) {
  const std::pair<const char*, const char*> cases[] = {
      {"caf\xc3\xa9 = 1\n", "t.toml:1: non-ASCII character outside a comment"},
      {"[icp]\n\"a\nb\" = 1\n", "t.toml:"},
      {"[icp]\n\"a\\nb\" = 1\n", "unknown key 'icp.a\\nb'"},
      {"x =i\n", "t.toml:1:"},
      // tests/fuzz/corpus/config/fixed_escaped_bom_in_multiline_string.toml and
      // fixed_bom_after_line_ending_backslash.toml: toml++ classifies an escaped character and
      // the first one after a line-ending backslash; a non-ASCII one reaches its undefined
      // behaviour.
      {"\"\"\"\\\xef\xbb\xbfhdm", "t.toml:1: non-ASCII character outside a comment"},
      {"\"\"\"\\\t\n\t\xef\xbb\xbfh\\u/m", "t.toml:2: non-ASCII character outside a comment"},
      {"[icp]\nx = \"\\\xc3\xa9\"\n", "t.toml:2: non-ASCII character"},
      {"[icp]\nx = 'caf\xc3\xa9'\n", "t.toml:2: non-ASCII character"},
  };
  for (const auto& [toml, message] : cases) {
    pipe::PipelineConfig config;
    std::string error;
    EXPECT_FALSE(parse_config(toml, "t.toml", config, error));
    EXPECT_NE(error.find(message), std::string::npos) << "got: " << error;
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  }
}

TEST(Config, NonAsciiInCommentsIsFine) {
  pipe::PipelineConfig config;
  std::string error;
  EXPECT_TRUE(
      parse_config("# r\xc3\xa9glage du volume\n[volume]\nresolution = 128 # caf\xc3\xa9\n", "t.toml", config, error))
      << error;
  EXPECT_EQ(config.volume.resolution.x(), 128);
  // A '#' inside a string starts no comment: what follows it is still refused.
  EXPECT_FALSE(parse_config("[icp]\nangle_threshold_deg = \"x # caf\xc3\xa9\"\n", "t.toml", config, error));
  EXPECT_NE(error.find("t.toml:2: non-ASCII character outside a comment"), std::string::npos) << error;
  // An ASCII string value is the wrong type here, and judged as such.
  EXPECT_FALSE(parse_config("[icp]\nangle_threshold_deg = \"wide # x\"\n", "t.toml", config, error));
  EXPECT_NE(error.find("must be a number"), std::string::npos) << error;
}

}  // namespace
}  // namespace sf::fw
