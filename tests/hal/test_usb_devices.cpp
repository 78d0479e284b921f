// USB enumeration and hotplug on the real libusb-1.0 (this machine has no camera, and may
// have no USB bus at all: the calls must still succeed and find nothing).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "hal/usb/usb_devices.hpp"

namespace sf::hal::usb {
namespace {

TEST(UsbEnumerate, RealLibusbEnumerationSucceedsAndFindsOnlyKnownDevices) {
  std::vector<UsbDeviceInfo> found;
  const Status s = enumerate_known(found);
  ASSERT_TRUE(s.is_ok()) << s.message();
  for (const UsbDeviceInfo& d : found) {
    ASSERT_NE(d.known, nullptr);
    EXPECT_EQ(d.known, find_known(d.vendor_id, d.product_id));
    EXPECT_FALSE(d.port_path.empty());
  }
  if (found.empty()) std::printf("no known USB depth camera on this machine\n");
}

TEST(UsbHotplug, WatchStartsPollsAndStopsOnTheRealLibrary) {
  HotplugWatch watch;
  int events = 0;
  const Status s = watch.start([&](const HotplugWatch::Event&) { ++events; }, /*enumerate_present=*/true);
  if (s.code() == StatusCode::unsupported) {
    EXPECT_FALSE(watch.started());
    GTEST_SKIP() << s.message();
  }
  ASSERT_TRUE(s.is_ok()) << s.message();
  EXPECT_TRUE(watch.started());
  ASSERT_TRUE(watch.poll(10).is_ok());
  std::vector<UsbDeviceInfo> present;
  ASSERT_TRUE(enumerate_known(present).is_ok());
  EXPECT_EQ(events, static_cast<int>(present.size()));  // enumerate_present reports what is plugged in
  watch.stop();
  EXPECT_FALSE(watch.started());
  EXPECT_EQ(watch.poll(0).code(), StatusCode::not_started);
}

TEST(UsbReset, ResettingADeviceThatIsNotThereIsNotFound) {
  UsbDeviceInfo ghost;
  ghost.vendor_id = 0x1d27;
  ghost.product_id = 0x0601;
  ghost.bus = 250;
  ghost.address = 99;
  ghost.port_path = "250-9";
  ghost.known = find_known(ghost.vendor_id, ghost.product_id);
  const Status s = make_libusb_resetter()->reset(ghost);
  EXPECT_EQ(s.code(), StatusCode::not_found);
  EXPECT_NE(s.message().find("1d27:0601"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace sf::hal::usb

namespace sf::hal::usb {
namespace {

// A sysfs tree as the kernel lays it out for a UVC camera on port 1-2.3.
}  // namespace
}  // namespace sf::hal::usb

namespace sf::hal::usb {
namespace {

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
