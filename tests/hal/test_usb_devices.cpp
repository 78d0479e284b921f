// USB enumeration and hotplug on the real libusb-1.0 (this machine has no camera, and may
// have no USB bus at all: the calls must still succeed and find nothing).
#include <cstdio>
#include <string>
#include <vector>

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
