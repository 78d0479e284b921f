// The V4L2 backend's state machine against a scripted device (tests/hal/v4l2_fake_device.hpp):
// negotiation, streaming, EAGAIN, timeouts, short frames and unplugging, with no camera.
#include <linux/videodev2.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "hal/v4l2/depth_sensor_v4l2.hpp"
#include "hal/v4l2_fake_device.hpp"

namespace sf::hal::v4l2 {
namespace {

using testing::FakeEvent;
using testing::FakeFormat;
using testing::FakeV4l2Device;

constexpr const char* kPath = "/dev/video7";
constexpr const char* kUri = "v4l2:/dev/video7";

// A Z16 frame of w x h, every pixel `units`, little-endian.
std::vector<std::uint8_t> z16_frame(int w, int h, std::uint16_t units) {
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(w) * h * 2);
  for (std::size_t i = 0; i < bytes.size(); i += 2) {
    bytes[i] = static_cast<std::uint8_t>(units & 0xff);
    bytes[i + 1] = static_cast<std::uint8_t>(units >> 8);
  }
  return bytes;
}

FakeEvent frame(std::vector<std::uint8_t> bytes, std::uint32_t sequence, std::int64_t timestamp_us = 0) {
  FakeEvent e(FakeEvent::frame);
  e.bytes = std::move(bytes);
  e.sequence = sequence;
  e.timestamp_us = timestamp_us;
  return e;
}

FakeV4l2Device::Node realsense_node() {
  FakeV4l2Device::Node node;
  node.card = "Intel(R) RealSense(TM) Depth Ca";
  node.formats = {FakeFormat{V4L2_PIX_FMT_YUYV, {{640, 480}}, {30}},
                  FakeFormat{V4L2_PIX_FMT_Z16, {{640, 480}, {1280, 720}}, {30, 60}}};
  return node;
}

struct V4l2Streaming : ::testing::Test {
  std::shared_ptr<FakeV4l2Device> fake = std::make_shared<FakeV4l2Device>();
  V4l2DepthSensor sensor{1.0, fake};
  DepthFrame slot;

  void open_and_start(FakeV4l2Device::Node node = realsense_node()) {
    fake->add_node(kPath, std::move(node));
    ASSERT_TRUE(sensor.open(kUri).is_ok());
    ASSERT_TRUE(sensor.start().is_ok());
    slot.allocate(sensor.mode());
  }
};

TEST_F(V4l2Streaming, ListsOnlyTheDepthModesAndPicksVga30) {
  fake->add_node(kPath, realsense_node());
  ASSERT_TRUE(sensor.open(kUri).is_ok());
  std::vector<DepthMode> modes;
  ASSERT_TRUE(sensor.list_modes(modes).is_ok());
  const std::vector<DepthMode> expected = {{640, 480, 30, PixelFormat::z16},
                                           {640, 480, 60, PixelFormat::z16},
                                           {1280, 720, 30, PixelFormat::z16},
                                           {1280, 720, 60, PixelFormat::z16}};
  EXPECT_EQ(modes, expected);
  EXPECT_EQ(sensor.mode(), (DepthMode{640, 480, 30, PixelFormat::z16}));
  EXPECT_EQ(sensor.card(), "Intel(R) RealSense(TM) Depth Ca");
}

TEST_F(V4l2Streaming, DeviceWithoutDepthFormatIsUnsupportedAndSaysWhatItHas) {
  FakeV4l2Device::Node webcam;
  webcam.card = "HD Webcam";
  webcam.formats = {FakeFormat{V4L2_PIX_FMT_YUYV}, FakeFormat{V4L2_PIX_FMT_MJPEG}};
  fake->add_node(kPath, webcam);
  const Status s = sensor.open(kUri);
  EXPECT_EQ(s.code(), StatusCode::unsupported);
  EXPECT_NE(s.message().find("/dev/video7 (HD Webcam) offers no depth format"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("it has YUYV, MJPG"), std::string::npos) << s.message();
  EXPECT_FALSE(sensor.is_open());
}

TEST_F(V4l2Streaming, NonCaptureNodeIsRefused) {
  FakeV4l2Device::Node meta = realsense_node();
  meta.caps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
  fake->add_node(kPath, meta);
  EXPECT_EQ(sensor.open(kUri).code(), StatusCode::unsupported);
}

TEST_F(V4l2Streaming, MissingNodeIsNotFound) {
  const Status s = sensor.open("v4l2:/dev/video99");
  EXPECT_EQ(s.code(), StatusCode::not_found);
  EXPECT_EQ(s.message(), "v4l2:/dev/video99: no such device");
}

TEST_F(V4l2Streaming, ModeTheDeviceLacksIsRefusedListingItsModes) {
  fake->add_node(kPath, realsense_node());
  ASSERT_TRUE(sensor.open(kUri).is_ok());
  const Status s = sensor.select_mode({320, 240, 30, PixelFormat::z16});
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_EQ(s.message(),
            "v4l2:/dev/video7 has no mode 320x240@30 z16 (it has 640x480@30 z16, 640x480@60 z16, "
            "1280x720@30 z16, 1280x720@60 z16)");
  EXPECT_EQ(sensor.mode(), (DepthMode{640, 480, 30, PixelFormat::z16}));  // unchanged
}

TEST_F(V4l2Streaming, StartNegotiatesTheSelectedModeAndMapsBuffers) {
  fake->add_node(kPath, realsense_node());
  ASSERT_TRUE(sensor.open(kUri).is_ok());
  ASSERT_TRUE(sensor.select_mode({1280, 720, 60, PixelFormat::z16}).is_ok());
  ASSERT_TRUE(sensor.start().is_ok());
  EXPECT_EQ(fake->last_fmt.width, 1280u);
  EXPECT_EQ(fake->last_fmt.height, 720u);
  EXPECT_EQ(fake->last_fmt.pixelformat, static_cast<std::uint32_t>(V4L2_PIX_FMT_Z16));
  EXPECT_EQ(fake->last_timeperframe.numerator, 1u);
  EXPECT_EQ(fake->last_timeperframe.denominator, 60u);
  EXPECT_EQ(fake->requested_buffers, static_cast<std::uint32_t>(V4l2DepthSensor::kBufferCount));
  EXPECT_EQ(fake->queued(), static_cast<std::size_t>(V4l2DepthSensor::kBufferCount));
  EXPECT_TRUE(fake->streaming);
  EXPECT_EQ(sensor.select_mode({640, 480, 30, PixelFormat::z16}).code(), StatusCode::invalid_argument);  // streaming
}

TEST_F(V4l2Streaming, FixedRateDriverWithoutSParmStillStreams) {
  fake->s_parm_errno = ENOTTY;
  open_and_start();
  fake->push(frame(z16_frame(640, 480, 700), 0));
  EXPECT_TRUE(sensor.read_for(slot, 100).is_ok());
}

TEST_F(V4l2Streaming, StreamsFramesInOrderWithIndexAndTimestamp) {
  open_and_start();
  fake->push(frame(z16_frame(640, 480, 1234), 41, 5'000'250));
  fake->push(frame(z16_frame(640, 480, 777), 43, 5'066'917));  // sequence 42 was lost by the driver
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.depth_mm.at(0, 0), 1234);
  EXPECT_EQ(slot.depth_mm.at(639, 479), 1234);
  EXPECT_EQ(slot.index, 0u);
  EXPECT_DOUBLE_EQ(slot.timestamp_s, 5.000250);
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.depth_mm.at(320, 240), 777);
  EXPECT_EQ(slot.index, 2u);  // the gap shows
  EXPECT_DOUBLE_EQ(slot.timestamp_s, 5.066917);
  EXPECT_EQ(fake->queued(), static_cast<std::size_t>(V4l2DepthSensor::kBufferCount));  // every buffer went back
}

TEST_F(V4l2Streaming, DepthUnitFromTheUriScalesZ16) {
  fake->add_node(kPath, realsense_node());
  ASSERT_TRUE(sensor.open("v4l2:/dev/video7?depth_unit_mm=0.125").is_ok());
  EXPECT_DOUBLE_EQ(sensor.depth_unit_mm(), 0.125);
  ASSERT_TRUE(sensor.start().is_ok());
  slot.allocate(sensor.mode());
  fake->push(frame(z16_frame(640, 480, 8000), 0));
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.depth_mm.at(10, 10), 1000);
}

TEST_F(V4l2Streaming, MalformedUrisNameTheirFault) {
  fake->add_node(kPath, realsense_node());
  Status s = sensor.open("v4l2:/dev/video7?depth_unit_mm=fast");
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_NE(s.message().find("depth_unit_mm 'fast' is not a positive number"), std::string::npos) << s.message();
  s = sensor.open("v4l2:/dev/video7?depth_unit_mm=-1");
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  s = sensor.open("v4l2:/dev/video7?fps=30");
  EXPECT_NE(s.message().find("unknown query 'fps=30'"), std::string::npos) << s.message();
  EXPECT_EQ(sensor.open("v4l2:").code(), StatusCode::invalid_argument);
  EXPECT_EQ(sensor.open("tum:/dev/video7").code(), StatusCode::invalid_argument);
}

TEST_F(V4l2Streaming, EagainAndEintrAreRetriedWithinTheTimeout) {
  open_and_start();
  fake->push({FakeEvent::poll_eintr});
  fake->push({FakeEvent::dq_eagain});
  fake->push({FakeEvent::dq_eagain});
  fake->push(frame(z16_frame(640, 480, 900), 0));
  ASSERT_TRUE(sensor.read_for(slot, 1000).is_ok());
  EXPECT_EQ(slot.depth_mm.at(1, 1), 900);
}

TEST_F(V4l2Streaming, NoFrameWithinTheTimeoutIsTimeout) {
  open_and_start();
  fake->push({FakeEvent::poll_timeout});
  const Status s = sensor.read_for(slot, 50);
  EXPECT_EQ(s.code(), StatusCode::timeout);
  EXPECT_EQ(s.message(), "v4l2:/dev/video7: no frame within 50 ms");
  // Nothing scripted: poll times out again.
  EXPECT_EQ(sensor.read_for(slot, 0).code(), StatusCode::timeout);
  // Woken for ever with nothing to take: retried until the deadline, then timeout.
  fake->spurious_wakeups = true;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(sensor.read_for(slot, 5).code(), StatusCode::timeout);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(5));
  EXPECT_GT(fake->dqbuf_calls, 1);
}

TEST_F(V4l2Streaming, ShortAndFlaggedFramesAreDroppedCountedAndNeverPassedOn) {
  open_and_start();
  FakeEvent short_frame = frame(z16_frame(640, 480, 111), 0);
  short_frame.bytesused = 640 * 480 * 2 - 1;
  FakeEvent damaged = frame(z16_frame(640, 480, 222), 1);
  damaged.flags = V4L2_BUF_FLAG_ERROR;
  fake->push(short_frame);
  fake->push(damaged);
  fake->push(frame(z16_frame(640, 480, 333), 2));
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.depth_mm.at(5, 5), 333);
  EXPECT_EQ(slot.index, 0u);  // the first frame passed on is the stream's first
  EXPECT_EQ(sensor.counters().corrupt_dropped, 2u);
  EXPECT_EQ(fake->queued(), static_cast<std::size_t>(V4l2DepthSensor::kBufferCount));

  // A stream of nothing but short frames times out instead of handing one over.
  for (int i = 0; i < 3; ++i) {
    FakeEvent e = frame(z16_frame(640, 480, 444), 3 + i);
    e.bytesused = 100;
    fake->push(e);
  }
  EXPECT_EQ(sensor.read_for(slot, 20).code(), StatusCode::timeout);
  EXPECT_EQ(slot.depth_mm.at(5, 5), 333);
  EXPECT_EQ(sensor.counters().corrupt_dropped, 5u);
}

TEST_F(V4l2Streaming, UnplugMidStreamIsDisconnectedAndKeepsTheLastFrame) {
  fake->add_node(kPath, realsense_node());
  ASSERT_TRUE(sensor.open(kUri).is_ok());
  ASSERT_TRUE(sensor.select_mode({1280, 720, 30, PixelFormat::z16}).is_ok());
  ASSERT_TRUE(sensor.start().is_ok());
  slot.allocate(sensor.mode());
  fake->push(frame(z16_frame(1280, 720, 1500), 0));
  fake->push({FakeEvent::dq_enodev});
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  const Status s = sensor.read_for(slot, 100);
  EXPECT_EQ(s.code(), StatusCode::disconnected);
  EXPECT_EQ(s.message(), "v4l2:/dev/video7: device went away (VIDIOC_DQBUF); open() it again when it is back");
  EXPECT_EQ(slot.depth_mm.at(0, 0), 1500);  // the frame before it is intact
  EXPECT_FALSE(sensor.is_open());
  EXPECT_EQ(fake->munmaps, V4l2DepthSensor::kBufferCount);
  EXPECT_EQ(sensor.read_for(slot, 100).code(), StatusCode::disconnected);
  EXPECT_EQ(sensor.start().code(), StatusCode::disconnected);

  // Still unplugged: open() fails; plugged back: it reopens in the mode that was chosen.
  EXPECT_EQ(sensor.open(kUri).code(), StatusCode::not_found);
  fake->plug_back();
  ASSERT_TRUE(sensor.open(kUri).is_ok());
  EXPECT_EQ(sensor.counters().reconnects, 1u);
  EXPECT_EQ(sensor.mode(), (DepthMode{1280, 720, 30, PixelFormat::z16}));
  ASSERT_TRUE(sensor.start().is_ok());
  fake->push(frame(z16_frame(1280, 720, 1600), 0));
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.depth_mm.at(0, 0), 1600);
}

TEST_F(V4l2Streaming, EioWithTheDeviceGoneIsDisconnected) {
  open_and_start();
  fake->push({FakeEvent::dq_eio_gone});
  EXPECT_EQ(sensor.read_for(slot, 100).code(), StatusCode::disconnected);
}

TEST_F(V4l2Streaming, PollErrorWithTheDeviceGoneIsDisconnected) {
  open_and_start();
  fake->push({FakeEvent::poll_err_gone});
  const Status s = sensor.read_for(slot, 100);
  EXPECT_EQ(s.code(), StatusCode::disconnected);
  EXPECT_NE(s.message().find("(poll)"), std::string::npos) << s.message();
}

TEST_F(V4l2Streaming, DeviceGoneAtRequeueDeliversTheFrameThenDisconnected) {
  open_and_start();
  fake->push(frame(z16_frame(640, 480, 640), 0));
  fake->push({FakeEvent::qbuf_enodev});
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.depth_mm.at(2, 2), 640);
  EXPECT_EQ(sensor.read_for(slot, 100).code(), StatusCode::disconnected);
}

TEST_F(V4l2Streaming, ReadsNeedStartAndASlotOfTheModesSize) {
  fake->add_node(kPath, realsense_node());
  ASSERT_TRUE(sensor.open(kUri).is_ok());
  slot.allocate(sensor.mode());
  EXPECT_EQ(sensor.read_for(slot, 10).code(), StatusCode::not_started);
  ASSERT_TRUE(sensor.start().is_ok());
  DepthFrame small;
  small.allocate({320, 240, 30});
  EXPECT_EQ(sensor.read_for(small, 10).code(), StatusCode::invalid_argument);
}

TEST_F(V4l2Streaming, StopStreamsOffAndFreesBuffersAndCanStartAgain) {
  open_and_start();
  ASSERT_TRUE(sensor.stop().is_ok());
  EXPECT_FALSE(fake->streaming);
  EXPECT_EQ(fake->munmaps, V4l2DepthSensor::kBufferCount);
  EXPECT_NE(std::find(fake->calls.begin(), fake->calls.end(), "REQBUFS 0"), fake->calls.end());
  EXPECT_EQ(sensor.read_for(slot, 10).code(), StatusCode::not_started);
  ASSERT_TRUE(sensor.start().is_ok());
  fake->push(frame(z16_frame(640, 480, 50), 9));
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.index, 0u);  // a new stream counts from its own first frame
}

TEST_F(V4l2Streaming, PaddedRowsFromTheDriverAreHandled) {
  FakeV4l2Device::Node node = realsense_node();
  node.extra_stride = 64;
  open_and_start(node);
  const std::size_t stride = 640 * 2 + 64;
  std::vector<std::uint8_t> bytes(stride * 480, 0xee);  // padding bytes would read as 61166 mm
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      bytes[y * stride + 2 * x] = 0x10;
      bytes[y * stride + 2 * x + 1] = 0x00;
    }
  fake->push(frame(bytes, 0));
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.depth_mm.at(639, 100), 16);
  EXPECT_EQ(slot.depth_mm.at(0, 101), 16);
}

TEST_F(V4l2Streaming, GspcaKinectY10bStreamBecomesMillimetres) {
  FakeV4l2Device::Node kinect;
  kinect.card = "Kinect";
  kinect.formats = {FakeFormat{V4L2_PIX_FMT_Y10BPACK, {{640, 480}}, {30}}};
  open_and_start(kinect);
  EXPECT_EQ(sensor.mode(), (DepthMode{640, 480, 30, PixelFormat::y10b}));
  // Sample 500 everywhere: 4 samples = 0111110100 x4 -> 7d 1f 47 d1 f4.
  std::vector<std::uint8_t> bytes;
  for (int i = 0; i < 640 * 480 / 4; ++i) bytes.insert(bytes.end(), {0x7d, 0x1f, 0x47, 0xd1, 0xf4});
  ASSERT_EQ(bytes.size(), 640u * 480u * 10u / 8u);
  fake->push(frame(bytes, 0));
  ASSERT_TRUE(sensor.read_for(slot, 100).is_ok());
  EXPECT_EQ(slot.depth_mm.at(0, 0), 3848);
  EXPECT_EQ(slot.depth_mm.at(639, 479), 3848);
  pipe::Intrinsics K;
  ASSERT_TRUE(sensor.intrinsics(K).is_ok());
  EXPECT_TRUE(K.valid());
  EXPECT_NEAR(K.fx, 594.21f, 0.01f);
}

TEST_F(V4l2Streaming, EnumerateOffersOnlyNodesWithADepthFormat) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "sf_v4l2_enumerate";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const char* name : {"video0", "video1", "video2", "video10", "videoX", "vbi0"})
    std::ofstream(dir / name).put('\n');
  FakeV4l2Device::Node webcam;
  webcam.formats = {FakeFormat{V4L2_PIX_FMT_YUYV}};
  fake->add_node((dir / "video0").string(), webcam);
  fake->add_node((dir / "video1").string(), realsense_node());
  FakeV4l2Device::Node kinect;
  kinect.card = "Kinect";
  kinect.formats = {FakeFormat{V4L2_PIX_FMT_Y10BPACK}};
  fake->add_node((dir / "video10").string(), kinect);
  // video2 has no device behind it: the fake refuses to open it.
  V4l2DepthSensor scanner(1.0, fake, dir.string());
  std::vector<SensorInfo> found;
  ASSERT_TRUE(scanner.enumerate(found).is_ok());
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(found[0].uri, "v4l2:" + (dir / "video1").string());
  EXPECT_EQ(found[0].model, "Intel(R) RealSense(TM) Depth Ca (V4L2)");
  EXPECT_EQ(found[0].modes.size(), 4u);
  EXPECT_EQ(found[1].uri, "v4l2:" + (dir / "video10").string());  // numeric order, not text order
  EXPECT_EQ(found[1].modes, (std::vector<DepthMode>{{640, 480, 30, PixelFormat::y10b}}));
  std::filesystem::remove_all(dir);
}

// The real libv4l2 path, on this machine's /dev.
TEST(V4l2Real, EnumerateRunsOnTheRealDevicesAndSaysWhatItFound) {
  V4l2DepthSensor sensor;
  std::vector<SensorInfo> found;
  ASSERT_TRUE(sensor.enumerate(found).is_ok());
  bool any_node = false;
  for (const auto& entry : std::filesystem::directory_iterator("/dev"))
    any_node = any_node || entry.path().filename().string().rfind("video", 0) == 0;
  if (!any_node) {
    EXPECT_TRUE(found.empty());
  }
  if (found.empty())
    std::printf("no V4L2 depth camera on this machine (%s)\n",
                any_node ? "video nodes without depth" : "no /dev/video*");
  for (const SensorInfo& info : found) EXPECT_EQ(info.uri.rfind("v4l2:/dev/video", 0), 0u) << info.uri;
}

TEST(V4l2Real, OpeningAMissingNodeThroughLibv4l2IsNotFound) {
  V4l2DepthSensor sensor;
  const Status s = sensor.open("v4l2:/dev/video-scanforge-missing");
  EXPECT_EQ(s.code(), StatusCode::not_found);
  EXPECT_EQ(s.message(), "v4l2:/dev/video-scanforge-missing: no such device");
}

}  // namespace
}  // namespace sf::hal::v4l2
