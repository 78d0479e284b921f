// The USB cameras we know and the USB device behind a V4L2 node, without libusb (hal/usb_cameras.hpp).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "hal/usb_cameras.hpp"

namespace sf::hal::usb {
namespace {

TEST(UsbKnownDevices, TableHoldsTheDepthCamerasWeSupport) {
  struct Expected {
    std::uint16_t vid, pid;
    Role role;
    const char* backend;
  };
  const Expected expected[] = {
      {0x1d27, 0x0600, Role::camera, "openni2"},   // Xtion PRO / Carmine 1.08
      {0x1d27, 0x0601, Role::camera, "openni2"},   // Xtion PRO LIVE
      {0x1d27, 0x0609, Role::camera, "openni2"},   // Carmine 1.09
      {0x045e, 0x02ae, Role::camera, "freenect"},  // Kinect v1 camera
      {0x045e, 0x02b0, Role::motor, "freenect"},  {0x045e, 0x02ad, Role::audio, "freenect"},
  };
  for (const Expected& e : expected) {
    const KnownDevice* d = find_known(e.vid, e.pid);
    ASSERT_NE(d, nullptr) << std::hex << e.vid << ":" << e.pid;
    EXPECT_EQ(d->role, e.role) << d->model;
    EXPECT_STREQ(d->backend, e.backend) << d->model;
  }
  EXPECT_EQ(find_known(0x045e, 0x0000), nullptr);
  EXPECT_EQ(find_known(0x8086, 0x0b07), nullptr);  // a RealSense is a UVC camera: v4l2, not here
  // No ID twice.
  std::set<std::pair<int, int>> ids;
  for (const KnownDevice& d : known_devices()) EXPECT_TRUE(ids.insert({d.vendor_id, d.product_id}).second) << d.model;
}

// Debian's packages grant these IDs to the video/plugdev groups; our table must not name an
// ID they do not know (which would be a typo, or a device no udev rule lets us open).
TEST(UsbKnownDevices, EveryIdIsInDebiansUdevRules) {
  std::set<std::pair<int, int>> granted;
  int files = 0;
  const std::regex vid_re(R"re(idVendor\}=="([0-9a-fA-F]{4})")re"), pid_re(R"re(idProduct\}=="([0-9a-fA-F]{4})")re");
  for (const char* path : {"/lib/udev/rules.d/60-libopenni2-0.rules", "/lib/udev/rules.d/60-libfreenect0.5.rules"}) {
    std::ifstream in(path);
    if (!in) continue;
    ++files;
    for (std::string line; std::getline(in, line);) {
      std::smatch v, p;
      if (std::regex_search(line, v, vid_re) && std::regex_search(line, p, pid_re))
        granted.insert({std::stoi(v[1], nullptr, 16), std::stoi(p[1], nullptr, 16)});
    }
  }
  if (files < 2) GTEST_SKIP() << "libopenni2-0 / libfreenect0.5 udev rules not installed";
  for (const KnownDevice& d : known_devices())
    EXPECT_TRUE(granted.count({d.vendor_id, d.product_id})) << d.model << " is in no Debian udev rule";
}

TEST(UsbKnownDevices, DescribeNamesIdModelAndPort) {
  UsbDeviceInfo d;
  d.vendor_id = 0x045e;
  d.product_id = 0x02ae;
  d.bus = 1;
  d.address = 7;
  d.port_path = "1-2.3";
  d.known = find_known(d.vendor_id, d.product_id);
  EXPECT_EQ(describe(d), "045e:02ae Microsoft Kinect v1 (Xbox 360) camera at usb 1-2.3 (bus 1 address 7)");
}

// A sysfs tree as the kernel lays it out for a UVC camera on port 1-2.3.
TEST(UsbVideoNode, FindsTheUsbDeviceBehindAV4l2Node) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / "sf_usb_sysfs";
  fs::remove_all(root);
  const fs::path dev = root / "devices/pci0000:00/0000:00:14.0/usb1/1-2/1-2.3";
  fs::create_directories(dev / "1-2.3:1.0/video4linux/video2");
  const auto put = [&](const char* name, const char* value) { std::ofstream(dev / name) << value << "\n"; };
  put("idVendor", "8086");
  put("idProduct", "0b07");
  put("busnum", "1");
  put("devnum", "12");
  fs::create_directories(root / "class/video4linux/video2");
  fs::create_directory_symlink(dev / "1-2.3:1.0", root / "class/video4linux/video2/device");
  UsbDeviceInfo info;
  const Status s = usb_device_for_video_node("/dev/video2", info, root.string());
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_EQ(info.vendor_id, 0x8086);
  EXPECT_EQ(info.product_id, 0x0b07);
  EXPECT_EQ(info.bus, 1);
  EXPECT_EQ(info.address, 12);
  EXPECT_EQ(info.port_path, "1-2.3");
  EXPECT_EQ(info.known, nullptr);  // a RealSense: resettable, but not in the OpenNI2/freenect table
  EXPECT_EQ(usb_device_for_video_node("/dev/video9", info, root.string()).code(), StatusCode::not_found);
  fs::remove_all(root);
}

TEST(UsbVideoNode, NoSuchNodeOnThisMachineIsNotFound) {
  UsbDeviceInfo info;
  EXPECT_EQ(usb_device_for_video_node("/dev/video-scanforge-missing", info).code(), StatusCode::not_found);
}

}  // namespace
}  // namespace sf::hal::usb
