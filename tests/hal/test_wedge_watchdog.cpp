// The wedged-device policy on a fake clock (plain milliseconds) and a fake resetter.
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "hal/usb_cameras.hpp"

namespace sf::hal::usb {
namespace {

using Action = WedgeWatchdog::Action;

WedgePolicy policy() {
  WedgePolicy p;
  p.wedged_after_ms = 2000;
  p.first_backoff_ms = 1000;
  p.backoff_factor = 2.0;
  p.max_backoff_ms = 5000;
  p.max_resets = 3;
  p.healthy_after_ms = 10000;
  return p;
}

TEST(WedgeWatchdog, FramesKeepItQuiet) {
  WedgeWatchdog dog(policy());
  dog.start(0);
  for (std::int64_t t = 0; t <= 60000; t += 33) {
    dog.frame_arrived(t);
    ASSERT_EQ(dog.poll(t + 1), Action::none) << t;
  }
  EXPECT_EQ(dog.resets(), 0);
}

TEST(WedgeWatchdog, NoFramesForTheLimitMeansReset) {
  WedgeWatchdog dog(policy());
  dog.start(1000);
  dog.frame_arrived(1500);
  EXPECT_EQ(dog.poll(3499), Action::none);   // 1999 ms of silence
  EXPECT_EQ(dog.poll(3500), Action::reset);  // 2000 ms
  EXPECT_EQ(dog.resets(), 1);
  EXPECT_EQ(dog.poll(3501), Action::none);  // the reset gets its own time to work
}

TEST(WedgeWatchdog, AStreamThatNeverStartsIsWedgedToo) {
  WedgeWatchdog dog(policy());
  dog.start(0);
  EXPECT_EQ(dog.poll(2000), Action::reset);
}

TEST(WedgeWatchdog, BacksOffExponentiallyThenGivesUp) {
  WedgeWatchdog dog(policy());
  EXPECT_EQ(dog.backoff_ms(1), 1000);
  EXPECT_EQ(dog.backoff_ms(2), 2000);
  EXPECT_EQ(dog.backoff_ms(3), 4000);
  EXPECT_EQ(dog.backoff_ms(4), 5000);  // capped
  dog.start(0);
  // Polled every 100 ms with no frame ever: resets at 2000 (then wait max(2000 quiet, 1000
  // backoff)), 4000 (then max(2000, 2000)), 6000 (then max(2000, 4000)), and gives up at 10000.
  std::vector<std::int64_t> resets;
  std::int64_t gave_up_at = -1;
  for (std::int64_t t = 0; t <= 20000; t += 100) {
    const Action a = dog.poll(t);
    if (a == Action::reset) resets.push_back(t);
    if (a == Action::give_up && gave_up_at < 0) gave_up_at = t;
  }
  EXPECT_EQ(resets, (std::vector<std::int64_t>{2000, 4000, 6000}));
  EXPECT_EQ(gave_up_at, 10000);
  EXPECT_TRUE(dog.given_up());
  EXPECT_EQ(dog.poll(30000), Action::give_up);  // stays given up
  dog.frame_arrived(30001);
  EXPECT_EQ(dog.poll(30002), Action::give_up);  // until start()
  dog.start(40000);
  EXPECT_FALSE(dog.given_up());
  EXPECT_EQ(dog.poll(40001), Action::none);
}

TEST(WedgeWatchdog, ResetCountStartsOverAfterAHealthyStretch) {
  WedgeWatchdog dog(policy());
  dog.start(0);
  ASSERT_EQ(dog.poll(2000), Action::reset);
  // Frames flow again from 2500 for more than healthy_after_ms after the reset.
  for (std::int64_t t = 2500; t <= 12500; t += 33) dog.frame_arrived(t);
  EXPECT_EQ(dog.resets(), 0);
  // A new wedge is then a first reset again, not one step nearer to giving up.
  EXPECT_EQ(dog.poll(12500 + 2000), Action::reset);
  EXPECT_EQ(dog.resets(), 1);
}

TEST(WedgeWatchdog, ABriefRecoveryDoesNotForgiveTheResets) {
  WedgeWatchdog dog(policy());
  dog.start(0);
  ASSERT_EQ(dog.poll(2000), Action::reset);
  for (std::int64_t t = 2100; t <= 3000; t += 33) dog.frame_arrived(t);  // 1 s of frames, then silence
  EXPECT_EQ(dog.resets(), 1);
  const std::int64_t last = 2100 + ((3000 - 2100) / 33) * 33;
  EXPECT_EQ(dog.poll(last + 1999), Action::none);
  EXPECT_EQ(dog.poll(last + 2000), Action::reset);
  EXPECT_EQ(dog.resets(), 2);
}

class FakeResetter : public UsbResetter {
 public:
  Status reset(const UsbDeviceInfo& device) override {
    calls.push_back(device.port_path);
    return next;
  }
  std::vector<std::string> calls;
  Status next = Status::ok();
};

UsbDeviceInfo kinect() {
  UsbDeviceInfo d;
  d.vendor_id = 0x045e;
  d.product_id = 0x02ae;
  d.bus = 1;
  d.address = 5;
  d.port_path = "1-1.2";
  d.known = find_known(d.vendor_id, d.product_id);
  return d;
}

TEST(WedgeRecovery, ResetsThroughTheSeamAndGivesUpWithAOneLineError) {
  FakeResetter resetter;
  WedgeRecovery recovery(kinect(), resetter, policy());
  recovery.start(0);
  for (std::int64_t t = 0; t < 10000; t += 100) ASSERT_TRUE(recovery.poll(t).is_ok()) << t;
  EXPECT_EQ(resetter.calls, (std::vector<std::string>{"1-1.2", "1-1.2", "1-1.2"}));
  const Status s = recovery.poll(10000);
  EXPECT_EQ(s.code(), StatusCode::io_error);
  EXPECT_EQ(s.message(),
            "045e:02ae Microsoft Kinect v1 (Xbox 360) camera at usb 1-1.2 (bus 1 address 5): no frames for 2000 ms "
            "after 3 USB resets; giving up (unplug it and plug it back)");
  EXPECT_EQ(s.message().find('\n'), std::string::npos);
  EXPECT_EQ(resetter.calls.size(), 3u);  // no reset after giving up
}

TEST(WedgeRecovery, AFailedResetIsReportedAndCounted) {
  FakeResetter resetter;
  resetter.next = {StatusCode::not_found, "usb reset of 045e:02ae: the device is not plugged in"};
  WedgeRecovery recovery(kinect(), resetter, policy());
  recovery.start(0);
  EXPECT_TRUE(recovery.poll(1999).is_ok());
  EXPECT_EQ(recovery.poll(2000).code(), StatusCode::not_found);
  EXPECT_EQ(recovery.watchdog().resets(), 1);
}

TEST(WedgeRecovery, FramesArrivingMeansNoReset) {
  FakeResetter resetter;
  WedgeRecovery recovery(kinect(), resetter, policy());
  recovery.start(0);
  for (std::int64_t t = 0; t < 30000; t += 33) {
    recovery.frame_arrived(t);
    ASSERT_TRUE(recovery.poll(t).is_ok());
  }
  EXPECT_TRUE(resetter.calls.empty());
}

}  // namespace
}  // namespace sf::hal::usb
