#include <string>

#include <gtest/gtest.h>

#include "firmware/appliance/appliance_config.hpp"

namespace sf::fw::app {
namespace {

const std::string kMinimal = R"(
[sensor]
uri = "synthetic:tabletop"
[buttons]
backend = "script"
script = "buttons.txt"
[leds]
backend = "sim"
[export]
dir = "out"
)";

// kMinimal with [export] formats = <formats>.
std::string with_formats(const std::string& formats) {
  std::string text = kMinimal;
  text.replace(text.find("dir = \"out\""), 11, "dir = \"out\"\nformats = " + formats);
  return text;
}

std::string parse_error(const std::string& text) {
  ApplianceConfig config;
  std::string error;
  EXPECT_FALSE(parse_appliance_config(text, "a.toml", config, error));
  EXPECT_EQ(error.find('\n'), std::string::npos) << "one line: " << error;
  return error;
}

TEST(ApplianceConfig, ShippedKioskConfigParses) {
  ApplianceConfig c;
  std::string error;
  ASSERT_TRUE(load_appliance_config(std::string(SF_SOURCE_DIR) + "/config/appliance.toml", c, error)) << error;
  EXPECT_EQ(c.buttons.backend, ButtonsBackend::gpiod);
  EXPECT_EQ(c.leds.backend, LedsBackend::gpiod);
  EXPECT_EQ(c.buttons.lines[0], 17);
  EXPECT_EQ(c.leds.lines[2], 13);
  EXPECT_EQ(c.export_files.formats, (std::vector<MeshFormat>{MeshFormat::ply, MeshFormat::stl}));
  EXPECT_EQ(c.lcm.status_hz, 10.0);
  EXPECT_EQ(c.lcm.preview_hz, 5.0);
  EXPECT_FALSE(c.commands.enabled);
}

TEST(ApplianceConfig, ShippedSimConfigParses) {
  ApplianceConfig c;
  std::string error;
  ASSERT_TRUE(load_appliance_config(std::string(SF_SOURCE_DIR) + "/config/appliance-sim.toml", c, error)) << error;
  EXPECT_EQ(c.buttons.backend, ButtonsBackend::script);
  EXPECT_EQ(c.buttons.script, "config/buttons-demo.txt");
  EXPECT_EQ(c.sensor.uri, "tum:data/tum_fr1_rpy_clip");
  EXPECT_FALSE(c.sensor.realtime);
  EXPECT_EQ(c.leds.backend, LedsBackend::sim);
}

TEST(ApplianceConfig, DefaultsFillWhatIsLeftOut) {
  ApplianceConfig c;
  std::string error;
  ASSERT_TRUE(parse_appliance_config(kMinimal, "a.toml", c, error)) << error;
  EXPECT_EQ(c.lcm.status_hz, 10.0);
  EXPECT_EQ(c.lcm.preview_hz, 5.0);
  EXPECT_FALSE(c.lcm.mesh_zstd);
  EXPECT_TRUE(c.sensor.realtime);
  EXPECT_FALSE(c.sensor.has_intrinsics);
  EXPECT_EQ(c.buttons.timing.long_press_ms, 1500);
  EXPECT_EQ(c.commands.max_age_s, 30.0);
}

TEST(ApplianceConfig, PipelineSectionsAreRead) {
  ApplianceConfig c;
  std::string error;
  ASSERT_TRUE(parse_appliance_config(kMinimal + "[volume]\nresolution = 128\n[compute]\nwidth = 160\nheight = 120\n",
                                     "a.toml", c, error))
      << error;
  EXPECT_EQ(c.pipeline.volume.resolution.x(), 128);
  EXPECT_EQ(c.pipeline.compute_width, 160);
}

TEST(ApplianceConfig, EveryKeyIsRead) {
  const std::string text = R"(
[sensor]
uri = "tum:/data/x"
intrinsics = [500, 501, 320.5, 240]
depth_scale = 5000
realtime = false
[buttons]
backend = "gpiod"
chip = "gpiochip1"
start_stop = 3
reset = 4
export = -1
active_low = false
pull_up = false
debounce_ms = 30
long_press_ms = 900
[leds]
backend = "gpiod"
chip = "1"
ready = 7
scanning = 8
error = 9
active_low = true
log = ""
[export]
dir = "/srv/scans"
formats = ["stl", "obj"]
[lcm]
url = "memq://"
status_hz = 20
preview_hz = 0
mesh_zstd = true
[commands]
enabled = true
key_file = "/etc/k"
max_age_s = 5
)";
  ApplianceConfig c;
  std::string error;
  ASSERT_TRUE(parse_appliance_config(text, "a.toml", c, error)) << error;
  EXPECT_TRUE(c.sensor.has_intrinsics);
  EXPECT_FLOAT_EQ(c.sensor.intrinsics[1], 501.0f);
  EXPECT_EQ(c.sensor.depth_scale, 5000.0);
  EXPECT_FALSE(c.sensor.realtime);
  EXPECT_EQ(c.buttons.chip, "gpiochip1");
  EXPECT_EQ(c.buttons.lines, (std::array<int, 3>{3, 4, -1}));
  EXPECT_FALSE(c.buttons.active_low);
  EXPECT_FALSE(c.buttons.pull_up);
  EXPECT_EQ(c.buttons.timing.debounce_ms, 30);
  EXPECT_EQ(c.buttons.timing.long_press_ms, 900);
  EXPECT_EQ(c.leds.lines, (std::array<int, 3>{7, 8, 9}));
  EXPECT_TRUE(c.leds.active_low);
  EXPECT_EQ(c.export_files.dir, "/srv/scans");
  EXPECT_EQ(c.export_files.formats, (std::vector<MeshFormat>{MeshFormat::stl, MeshFormat::obj}));
  EXPECT_EQ(c.lcm.url, "memq://");
  EXPECT_EQ(c.lcm.status_hz, 20.0);
  EXPECT_EQ(c.lcm.preview_hz, 0.0);
  EXPECT_TRUE(c.lcm.mesh_zstd);
  EXPECT_TRUE(c.commands.enabled);
  EXPECT_EQ(c.commands.key_file, "/etc/k");
  EXPECT_EQ(c.commands.max_age_s, 5.0);
}

TEST(ApplianceConfig, UnknownSectionsAndKeysNameTheKey) {
  EXPECT_EQ(parse_error(kMinimal + "[gpio]\nx = 1\n"), "a.toml: unknown key 'gpio'");
  EXPECT_EQ(parse_error(kMinimal + "[lcm]\nrate = 3\n"), "a.toml: unknown key 'lcm.rate'");
  EXPECT_EQ(parse_error(kMinimal + "[volume]\nsize = 3\n"), "a.toml: unknown key 'volume.size'");
}

TEST(ApplianceConfig, BadValuesNameTheKeyAndValue) {
  EXPECT_EQ(parse_error(kMinimal + "[lcm]\nstatus_hz = 0\n"), "a.toml: lcm.status_hz = 0 is out of range [1, 100]");
  EXPECT_EQ(parse_error(kMinimal + "[lcm]\nmesh_zstd = 1\n"), "a.toml: lcm.mesh_zstd must be true or false");
  EXPECT_NE(parse_error(with_formats("[\"ply\", \"png\"]")).find("export.formats has \"png\""), std::string::npos);
  EXPECT_NE(parse_error(with_formats("[\"ply\", \"ply\"]")).find("names \"ply\" twice"), std::string::npos);
  EXPECT_NE(parse_error(with_formats("[]")).find("export.formats must be"), std::string::npos);
}

TEST(ApplianceConfig, RulesBetweenKeys) {
  const std::string no_script =
      "[sensor]\nuri = \"synthetic\"\n[buttons]\nbackend = \"fifo\"\n[leds]\nbackend = "
      "\"sim\"\n[export]\ndir = \"o\"\n";
  EXPECT_EQ(parse_error(no_script), "a.toml: buttons.script is required with backend = \"fifo\"");
  EXPECT_NE(parse_error(kMinimal + "[commands]\nenabled = true\n").find("commands.key_file is required"),
            std::string::npos);
  EXPECT_NE(parse_error("[sensor]\nuri = \"synthetic\"\n[buttons]\nbackend = \"gpiod\"\n[leds]\nbackend = "
                        "\"sim\"\n[export]\ndir = \"o\"\n")
                .find("buttons.start_stop is required"),
            std::string::npos);
}

TEST(ApplianceConfig, RequiredKeysAreNamed) {
  EXPECT_NE(parse_error("[buttons]\nbackend = \"stdin\"\n[leds]\nbackend = \"sim\"\n[export]\ndir = \"o\"\n")
                .find("sensor.uri is required"),
            std::string::npos);
  EXPECT_NE(parse_error("[sensor]\nuri = \"synthetic\"\n[leds]\nbackend = \"sim\"\n[export]\ndir = \"o\"\n")
                .find("buttons.backend is required"),
            std::string::npos);
  EXPECT_NE(parse_error("[sensor]\nuri = \"synthetic\"\n[buttons]\nbackend = \"stdin\"\n[leds]\nbackend = \"sim\"\n")
                .find("export.dir is required"),
            std::string::npos);
}

TEST(ApplianceConfig, AFailedParseLeavesTheConfigAlone) {
  ApplianceConfig c;
  c.export_files.dir = "kept";
  std::string error;
  EXPECT_FALSE(parse_appliance_config(kMinimal + "[lcm]\npreview_hz = 99\n", "a.toml", c, error));
  EXPECT_EQ(c.export_files.dir, "kept");
}

}  // namespace
}  // namespace sf::fw::app
