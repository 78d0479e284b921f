// `scanforge devices` over stand-in backends: what it prints with and without hardware, and
// with a backend that fails.
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "firmware/backends.hpp"
#include "firmware/devices.hpp"

namespace sf::fw {
namespace {

Status none(std::vector<hal::SensorInfo>& out) {
  out.clear();
  return Status::ok();
}

Status one_camera(std::vector<hal::SensorInfo>& out) {
  out = {{"openni2:1d27/0601@1/4",
          "PrimeSense Carmine 1.09",
          {{640, 480, 30, hal::PixelFormat::depth_mm}, {320, 240, 60, hal::PixelFormat::depth_mm}},
          {{640, 480, 30, hal::PixelFormat::rgb888}}}};
  return Status::ok();
}

Status broken(std::vector<hal::SensorInfo>& out) {
  out.clear();
  return {StatusCode::io_error, "cannot initialise: no\nway"};
}

Status builtin(std::vector<hal::SensorInfo>& out) {
  out = {{"synthetic:tabletop", "Synthetic tabletop scene", {{640, 480, 30, hal::PixelFormat::depth_mm}}, {}}};
  return Status::ok();
}

using Enumerate = Status (*)(std::vector<hal::SensorInfo>&);
SourceScheme device_scheme(const char* name, Enumerate enumerate) {
  return {.name = name, .usage = name, .enumerate = enumerate, .hardware = true};
}
SourceScheme builtin_scheme(const char* name, Enumerate enumerate) {
  return {.name = name, .usage = name, .enumerate = enumerate};
}

TEST(Devices, NoHardwareSaysSoNamingEveryBackendTried) {
  const SourceScheme backends[] = {device_scheme("openni2", none), device_scheme("freenect", none),
                                   device_scheme("v4l2", broken), builtin_scheme("synthetic", builtin)};
  std::ostringstream out, err;
  EXPECT_EQ(list_devices(backends, out, err), 0);
  EXPECT_EQ(out.str(),
            "no depth sensors found (tried: openni2, freenect, v4l2)\n"
            "built-in sources (no hardware needed):\n"
            "  synthetic:tabletop  Synthetic tabletop scene\n"
            "    depth: 640x480@30 depth_mm\n");
  EXPECT_EQ(err.str(), "scanforge: v4l2: cannot initialise: no\\nway\n");
}

TEST(Devices, FoundSensorIsListedWithUriModelAndModes) {
  const SourceScheme backends[] = {device_scheme("openni2", one_camera), device_scheme("freenect", none)};
  std::ostringstream out, err;
  EXPECT_EQ(list_devices(backends, out, err), 0);
  EXPECT_EQ(out.str(),
            "depth sensors:\n"
            "  openni2:1d27/0601@1/4  PrimeSense Carmine 1.09\n"
            "    depth: 640x480@30 depth_mm, 320x240@60 depth_mm\n"
            "    colour: 640x480@30 rgb888\n");
  EXPECT_TRUE(err.str().empty());
}

TEST(Devices, RealBackendListIncludesTheSyntheticScenes) {
  bool synthetic = false;
  for (const SourceScheme& s : source_schemes())
    synthetic = synthetic || (std::string(s.name) == "synthetic" && s.enumerate);
  EXPECT_TRUE(synthetic);
  std::vector<hal::SensorInfo> all;
  ASSERT_TRUE(enumerate_sources(all));
  bool tabletop = false;
  for (const auto& d : all) tabletop = tabletop || d.uri == "synthetic:tabletop";
  EXPECT_TRUE(tabletop);
}

}  // namespace
}  // namespace sf::fw

namespace sf::fw {
namespace {

TEST(Devices, UsbCamerasAreListedByIdAndPort) {
  hal::usb::UsbDeviceInfo kinect;
  kinect.vendor_id = 0x045e;
  kinect.product_id = 0x02ae;
  kinect.bus = 1;
  kinect.address = 7;
  kinect.port_path = "1-2.3";
  kinect.known = hal::usb::find_known(0x045e, 0x02ae);
  ASSERT_NE(kinect.known, nullptr);
  const hal::usb::UsbDeviceInfo cameras[] = {kinect};
  std::ostringstream out;
  list_usb_cameras(cameras, out);
  EXPECT_EQ(out.str(), "depth cameras on the USB bus:\n  " + hal::usb::describe(kinect) + "\n");
  std::ostringstream none;
  list_usb_cameras({}, none);
  EXPECT_TRUE(none.str().empty()) << "no heading without cameras";
}

TEST(Devices, GpioChipsAreListedOrTheirAbsenceSaid) {
  const hal::GpioChipInfo chips[] = {{"gpiochip0", "pinctrl-bcm2711", 58}};
  std::ostringstream out;
  list_gpio_chips(chips, out);
  EXPECT_EQ(out.str(), "GPIO chips (buttons, LEDs):\n  gpiochip0  pinctrl-bcm2711, 58 lines\n");
  std::ostringstream none;
  list_gpio_chips({}, none);
  EXPECT_EQ(none.str(), "no GPIO chips (buttons and LEDs need one, or the simulated backend)\n");
}

TEST(Devices, RealBoardChipsMatchDevGpiochipNodes) {
  std::vector<hal::GpioChipInfo> chips;
  const Status s = backends::list_gpio_chips(chips);
  if (s.code() == StatusCode::unsupported) GTEST_SKIP() << s.message();
  std::size_t nodes = 0;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec))
    nodes += entry.path().filename().string().rfind("gpiochip", 0) == 0;
  if (!s) GTEST_SKIP() << "a gpiochip exists but cannot be opened here: " << s.message();
  EXPECT_EQ(chips.size(), nodes);
  for (const auto& chip : chips) EXPECT_GT(chip.lines, 0u) << chip.name;
}

}  // namespace
}  // namespace sf::fw
