// The capture thread's wedge guard: a live camera whose reads keep timing out is reset through
// the USB seam, and capture goes on when frames come back, or ends naming the device when they
// do not. Real threads and clock, with a policy of a few tens of milliseconds.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "firmware/capture.hpp"
#include "firmware/frame_ring.hpp"
#include "firmware/sources.hpp"

namespace sf::fw {
namespace {

// Delivers frames, goes quiet (reads time out) after `wedge_after` of them, and delivers again
// once the resetter has been called `heals_after_resets` times (never, when 0).
class WedgingSensor final : public hal::DepthSensor {
 public:
  WedgingSensor(int wedge_after, int heals_after_resets, const std::atomic<int>& resets)
      : wedge_after_(wedge_after), heals_after_(heals_after_resets), resets_(resets) {}
  Status enumerate(std::vector<hal::SensorInfo>&) override { return Status::ok(); }
  Status open(std::string_view) override { return Status::ok(); }
  Status list_modes(std::vector<hal::DepthMode>& out) const override {
    out.assign(1, mode());
    return Status::ok();
  }
  Status select_mode(const hal::DepthMode&) override { return Status::ok(); }
  hal::DepthMode mode() const override { return {8, 6, 30}; }
  Status start() override { return Status::ok(); }
  Status stop() override { return Status::ok(); }
  Status read(hal::DepthFrame& slot) override { return read_for(slot, 1000); }
  Status read_for(hal::DepthFrame& slot, int timeout_ms) override {
    const bool healed = heals_after_ > 0 && resets_.load() >= heals_after_;
    if (delivered_ >= wedge_after_ && !healed) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return {StatusCode::timeout, "no frame"};
    }
    slot.index = static_cast<std::uint64_t>(delivered_++);
    return Status::ok();
  }
  Status intrinsics(pipe::Intrinsics& out) const override {
    out = {10, 10, 4, 3, 8, 6};
    return Status::ok();
  }

 private:
  int wedge_after_, heals_after_;
  const std::atomic<int>& resets_;
  int delivered_ = 0;
};

class CountingResetter final : public hal::usb::UsbResetter {
 public:
  Status reset(const hal::usb::UsbDeviceInfo&) override {
    ++resets;
    return Status::ok();
  }
  std::atomic<int> resets{0};
};

hal::usb::WedgePolicy fast_policy() {
  hal::usb::WedgePolicy p;
  p.wedged_after_ms = 60;
  p.first_backoff_ms = 40;
  p.max_backoff_ms = 80;
  p.max_resets = 2;
  p.healthy_after_ms = 1000;
  return p;
}

hal::usb::UsbDeviceInfo kinect() {
  hal::usb::UsbDeviceInfo d;
  d.vendor_id = 0x045e;
  d.product_id = 0x02ae;
  d.bus = 1;
  d.address = 7;
  d.port_path = "1-2.3";
  d.known = hal::usb::find_known(0x045e, 0x02ae);
  return d;
}

// Runs capture until `frames` frames were taken or it ended; returns the frames taken.
int capture_frames(hal::DepthSensor& sensor, hal::usb::WedgeRecovery& wedge, int frames, Status& ended) {
  FrameRing ring;
  ring.init(3, sensor.mode(), FrameRing::Policy::lossless);
  CaptureThread capture;
  CaptureOptions options;
  options.read_timeout_ms = 10;
  options.wedge = &wedge;
  capture.start(sensor, ring, options);
  int taken = 0;
  const auto give_up_at = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (taken < frames && std::chrono::steady_clock::now() < give_up_at) {
    hal::DepthFrame* frame = ring.begin_read_for(50);
    if (frame) {
      ++taken;
      ring.end_read();
    } else if (ring.drained()) {
      break;
    }
  }
  ring.stop();
  capture.join();
  ended = ring.closing_status();
  return taken;
}

TEST(CaptureWedge, AQuietCameraIsResetAndCaptureGoesOnWhenFramesReturn) {
  CountingResetter resetter;
  WedgingSensor sensor(5, 1, resetter.resets);
  hal::usb::WedgeRecovery wedge(kinect(), resetter, fast_policy());
  Status ended;
  EXPECT_EQ(capture_frames(sensor, wedge, 12, ended), 12);
  EXPECT_EQ(resetter.resets.load(), 1);
  EXPECT_FALSE(wedge.watchdog().given_up());
}

TEST(CaptureWedge, CaptureEndsNamingTheDeviceWhenResetsDoNotHelp) {
  CountingResetter resetter;
  WedgingSensor sensor(3, 0, resetter.resets);
  hal::usb::WedgeRecovery wedge(kinect(), resetter, fast_policy());
  Status ended;
  EXPECT_EQ(capture_frames(sensor, wedge, 100, ended), 3);
  EXPECT_EQ(resetter.resets.load(), 2);
  EXPECT_EQ(ended.code(), StatusCode::io_error);
  EXPECT_NE(ended.message().find("045e:02ae"), std::string::npos) << ended.message();
  EXPECT_NE(ended.message().find("2 USB resets"), std::string::npos) << ended.message();
}

TEST(CaptureWedge, FramesThatKeepComingNeverReset) {
  CountingResetter resetter;
  WedgingSensor sensor(1000000, 0, resetter.resets);
  hal::usb::WedgeRecovery wedge(kinect(), resetter, fast_policy());
  Status ended;
  EXPECT_EQ(capture_frames(sensor, wedge, 200, ended), 200);
  EXPECT_EQ(resetter.resets.load(), 0);
}

TEST(CaptureWedge, OnlyLiveUsbSourcesHaveADevice) {
  hal::usb::UsbDeviceInfo device;
  EXPECT_EQ(usb_device_for_source("tum:/data", device).code(), StatusCode::not_found);
  EXPECT_EQ(usb_device_for_source("synthetic:tabletop", device).code(), StatusCode::not_found);
  EXPECT_FALSE(usb_device_for_source("v4l2:/dev/video-that-is-not-there", device).is_ok());
}

}  // namespace
}  // namespace sf::fw
