// An OpenNI2 driver plugin (Driver/OniDriverAPI.h) that shows one scanforge source to OpenNI2
// as a depth camera, so that the OpenNI2 backend, openni::Recorder and the .oni file driver
// run for real without a device. tools/with-openni2-sim loads it.
//
// The source URI comes from $SCANFORGE_SIM_SOURCE: tum:DIR, folder:DIR or synthetic:NAME.
// For tests, $SCANFORGE_SIM_SHORT_EVERY=N makes every Nth frame short (half its bytes), as a
// damaged USB transfer would, so that a reader's dropping of bad frames can be seen.
// The device has one sensor, depth, in one mode: the source's size and rate, DEPTH_1_MM.
//
// Frames are made on demand: OpenNI2 "pokes" a device (tryManualTrigger) when the application
// waits on a stream that has no frame, and the plugin then reads the source's next frame. So
// the stream is lossless however slow the reader is, and a recorder attached to the stream sees
// exactly the frames the application reads. Each frame carries the source's timestamp in
// microseconds. After the source's last frame the device reports itself disconnected, as a
// camera unplugged at that moment would.
#include <Driver/OniDriverAPI.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include "base/quote.hpp"
#include "hal/depth_sensor.hpp"
#include "hal/replay/depth_sensor_folder.hpp"
#include "hal/replay/depth_sensor_tum.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"

// ONI_EXPORT_DRIVER allocates the driver with XnLib's macros, which the SDK does not ship.
#define XN_NEW(type, arg) new type(arg)
#define XN_DELETE(p) delete (p)

namespace sf::sim {
namespace {

constexpr const char* kSourceEnv = "SCANFORGE_SIM_SOURCE";
constexpr const char* kShortEveryEnv = "SCANFORGE_SIM_SHORT_EVERY";
constexpr const char* kDeviceUri = "scanforge-sim://0";
constexpr int kMaxDepthMm = 65535;  // every uint16 is a depth: the .oni codec stays lossless

Status open_source(const std::string& uri, std::unique_ptr<hal::DepthSensor>& out) {
  const std::string_view scheme = std::string_view(uri).substr(0, uri.find(':'));
  if (scheme == "tum") {
    out = std::make_unique<hal::replay::TumDepthSensor>();
  } else if (scheme == "folder") {
    out = std::make_unique<hal::replay::FolderDepthSensor>();
  } else if (scheme == "synthetic") {
    out = std::make_unique<hal::synthetic::SyntheticDepthSensor>();
  } else {
    return {StatusCode::invalid_argument, std::string(kSourceEnv) + " " + quote_text(uri) +
                                              ": unknown scheme (use tum:DIR, folder:DIR or synthetic:NAME)"};
  }
  return out->open(uri);
}

class SimDriver;

class SimStream final : public oni::driver::StreamBase {
 public:
  explicit SimStream(SimDriver& driver) : driver_(driver) {}

  OniStatus start() override;
  void stop() override;
  int getRequiredFrameSize() override;
  OniStatus getProperty(int id, void* data, int* size) override;
  OniStatus setProperty(int id, const void* data, int size) override;
  OniBool isPropertySupported(int id) override;

  // Reads the source's next frame and hands it to OpenNI2 (see the file comment).
  void produce();

 private:
  SimDriver& driver_;
  bool started_ = false;
};

class SimDevice final : public oni::driver::DeviceBase {
 public:
  explicit SimDevice(SimDriver& driver);
  ~SimDevice() override { delete stream_; }

  OniStatus getSensorInfoList(OniSensorInfo** infos, int* count) override {
    *infos = &sensor_;
    *count = 1;
    return ONI_STATUS_OK;
  }
  oni::driver::StreamBase* createStream(OniSensorType type) override {
    if (type != ONI_SENSOR_DEPTH || stream_ != nullptr) return nullptr;
    stream_ = new SimStream(driver_);
    return stream_;
  }
  void destroyStream(oni::driver::StreamBase* stream) override {
    if (stream == stream_) stream_ = nullptr;
    delete stream;
  }
  OniStatus tryManualTrigger() override {
    if (stream_ != nullptr) stream_->produce();
    return ONI_STATUS_OK;
  }
  OniBool isImageRegistrationModeSupported(OniImageRegistrationMode mode) override {
    return mode == ONI_IMAGE_REGISTRATION_OFF;
  }
  OniStatus getProperty(int id, void* data, int* size) override {
    if (id != ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION || *size != static_cast<int>(sizeof(OniImageRegistrationMode)))
      return ONI_STATUS_NOT_SUPPORTED;
    *static_cast<OniImageRegistrationMode*>(data) = ONI_IMAGE_REGISTRATION_OFF;
    return ONI_STATUS_OK;
  }
  OniStatus setProperty(int id, const void* data, int size) override {
    // One camera, so nothing to register depth to.
    if (id == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION && size == static_cast<int>(sizeof(OniImageRegistrationMode)) &&
        *static_cast<const OniImageRegistrationMode*>(data) == ONI_IMAGE_REGISTRATION_OFF)
      return ONI_STATUS_OK;
    return ONI_STATUS_NOT_SUPPORTED;
  }
  OniBool isPropertySupported(int id) override { return id == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION; }

 private:
  SimDriver& driver_;
  OniVideoMode mode_{};
  OniSensorInfo sensor_{};
  SimStream* stream_ = nullptr;
};

class SimDriver final : public oni::driver::DriverBase {
 public:
  explicit SimDriver(OniDriverServices* services) : DriverBase(services) {}

  OniStatus initialize(oni::driver::DeviceConnectedCallback connected,
                       oni::driver::DeviceDisconnectedCallback disconnected,
                       oni::driver::DeviceStateChangedCallback state_changed, void* cookie) override {
    DriverBase::initialize(connected, disconnected, state_changed, cookie);
    const char* uri = std::getenv(kSourceEnv);
    if (uri == nullptr || *uri == '\0') return fail(std::string(kSourceEnv) + " is not set (the source to simulate)");
    if (Status s = open_source(uri, sensor_); !s) return fail(s.message());
    const hal::DepthMode mode = sensor_->mode();
    slot_.allocate(mode);
    if (Status s = sensor_->intrinsics(intrinsics_); !s) return fail(s.message());
    mode_ = {ONI_PIXEL_FORMAT_DEPTH_1_MM, mode.width, mode.height, mode.fps};
    if (const char* every = std::getenv(kShortEveryEnv); every != nullptr) short_every_ = std::atoi(every);

    std::snprintf(info_.uri, sizeof info_.uri, "%s", kDeviceUri);
    std::snprintf(info_.vendor, sizeof info_.vendor, "scanforge");
    std::snprintf(info_.name, sizeof info_.name, "simulated depth camera");
    info_.usbVendorId = 0;
    info_.usbProductId = 0;
    deviceConnected(&info_);
    return ONI_STATUS_OK;
  }

  oni::driver::DeviceBase* deviceOpen(const char* uri, const char* /*mode*/) override {
    if (std::strcmp(uri, kDeviceUri) != 0 || device_ != nullptr || gone_) return nullptr;
    device_ = new SimDevice(*this);
    return device_;
  }
  void deviceClose(oni::driver::DeviceBase* device) override {
    if (device == device_) device_ = nullptr;
    delete device;
  }
  OniStatus tryDevice(const char* uri) override {
    return (uri != nullptr && std::strcmp(uri, kDeviceUri) == 0 && !gone_) ? ONI_STATUS_OK : ONI_STATUS_ERROR;
  }
  void shutdown() override {
    delete device_;
    device_ = nullptr;
    sensor_.reset();
  }

  hal::DepthSensor& sensor() { return *sensor_; }
  hal::DepthFrame& slot() { return slot_; }
  const OniVideoMode& mode() const { return mode_; }
  const pipe::Intrinsics& intrinsics() const { return intrinsics_; }
  std::mutex& mutex() { return mutex_; }
  // Whether frame number n (1-based) goes out short ($SCANFORGE_SIM_SHORT_EVERY).
  bool short_frame(int n) const { return short_every_ > 0 && n % short_every_ == 0; }

  // The source has no more frames (or failed): the camera is "unplugged".
  void report_gone(const Status& why) {
    if (gone_) return;
    gone_ = true;
    if (why.code() != StatusCode::end_of_stream) std::fprintf(stderr, "scanforge sim: %s\n", why.message().c_str());
    deviceDisconnected(&info_);
  }

 private:
  OniStatus fail(const std::string& message) {
    // OpenNI2 clears its error log once any driver loads, so say it on stderr as well.
    std::fprintf(stderr, "scanforge sim: %s\n", message.c_str());
    getServices().errorLoggerAppend("scanforge sim: %s", message.c_str());
    return ONI_STATUS_ERROR;
  }

  OniDeviceInfo info_{};
  std::unique_ptr<hal::DepthSensor> sensor_;
  hal::DepthFrame slot_;
  pipe::Intrinsics intrinsics_;
  OniVideoMode mode_{};
  SimDevice* device_ = nullptr;
  bool gone_ = false;
  int short_every_ = 0;
  std::mutex mutex_;
};

SimDevice::SimDevice(SimDriver& driver) : driver_(driver), mode_(driver.mode()) {
  sensor_.sensorType = ONI_SENSOR_DEPTH;
  sensor_.numSupportedVideoModes = 1;
  sensor_.pSupportedVideoModes = &mode_;
}

OniStatus SimStream::start() {
  std::lock_guard<std::mutex> lock(driver_.mutex());
  if (Status s = driver_.sensor().start(); !s) return ONI_STATUS_ERROR;
  started_ = true;
  return ONI_STATUS_OK;
}

void SimStream::stop() {
  std::lock_guard<std::mutex> lock(driver_.mutex());
  if (started_) (void)driver_.sensor().stop();
  started_ = false;
}

int SimStream::getRequiredFrameSize() {
  const OniVideoMode& m = driver_.mode();
  return m.resolutionX * m.resolutionY * static_cast<int>(sizeof(OniDepthPixel));
}

void SimStream::produce() {
  std::lock_guard<std::mutex> lock(driver_.mutex());
  if (!started_) return;
  hal::DepthFrame& slot = driver_.slot();
  if (Status s = driver_.sensor().read(slot); !s) {
    started_ = false;
    driver_.report_gone(s);
    return;
  }
  OniFrame* frame = getServices().acquireFrame();
  if (frame == nullptr) return;
  const OniVideoMode& m = driver_.mode();
  const int bytes = getRequiredFrameSize();
  std::memcpy(frame->data, slot.depth_mm.data(), static_cast<std::size_t>(bytes));
  frame->dataSize = driver_.short_frame(static_cast<int>(slot.index + 1)) ? bytes / 2 : bytes;
  frame->sensorType = ONI_SENSOR_DEPTH;
  frame->timestamp = static_cast<std::uint64_t>(std::llround(slot.timestamp_s * 1e6));
  frame->frameIndex = static_cast<int>(slot.index + 1);
  frame->width = m.resolutionX;
  frame->height = m.resolutionY;
  frame->videoMode = m;
  frame->croppingEnabled = FALSE;
  frame->cropOriginX = 0;
  frame->cropOriginY = 0;
  frame->stride = m.resolutionX * static_cast<int>(sizeof(OniDepthPixel));
  raiseNewFrame(frame);
  getServices().releaseFrame(frame);
}

template <typename T>
OniStatus put(void* data, int* size, T value) {
  if (*size != static_cast<int>(sizeof(T))) return ONI_STATUS_BAD_PARAMETER;
  std::memcpy(data, &value, sizeof(T));
  return ONI_STATUS_OK;
}

OniStatus SimStream::getProperty(int id, void* data, int* size) {
  const OniVideoMode& m = driver_.mode();
  const pipe::Intrinsics& K = driver_.intrinsics();
  switch (id) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE: return put(data, size, m);
    case ONI_STREAM_PROPERTY_MIRRORING: return put<OniBool>(data, size, FALSE);
    // The source's focal lengths as fields of view, which is all OpenNI2 can carry.
    case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
      return put(data, size, static_cast<float>(2.0 * std::atan(m.resolutionX / (2.0 * K.fx))));
    case ONI_STREAM_PROPERTY_VERTICAL_FOV:
      return put(data, size, static_cast<float>(2.0 * std::atan(m.resolutionY / (2.0 * K.fy))));
    // No cropping; OpenNI2's file driver drops every frame of a recording that lacks this.
    case ONI_STREAM_PROPERTY_CROPPING: return put(data, size, OniCropping{FALSE, 0, 0, m.resolutionX, m.resolutionY});
    case ONI_STREAM_PROPERTY_MAX_VALUE: return put(data, size, kMaxDepthMm);
    case ONI_STREAM_PROPERTY_MIN_VALUE: return put(data, size, 0);
    case ONI_STREAM_PROPERTY_STRIDE: return put(data, size, m.resolutionX * static_cast<int>(sizeof(OniDepthPixel)));
    default: return ONI_STATUS_NOT_SUPPORTED;
  }
}

OniStatus SimStream::setProperty(int id, const void* data, int size) {
  if (id == ONI_STREAM_PROPERTY_VIDEO_MODE && size == static_cast<int>(sizeof(OniVideoMode))) {
    const auto* want = static_cast<const OniVideoMode*>(data);
    const OniVideoMode& m = driver_.mode();
    const bool same = want->pixelFormat == m.pixelFormat && want->resolutionX == m.resolutionX &&
                      want->resolutionY == m.resolutionY && want->fps == m.fps;
    return same ? ONI_STATUS_OK : ONI_STATUS_NOT_SUPPORTED;
  }
  if (id == ONI_STREAM_PROPERTY_CROPPING && size == static_cast<int>(sizeof(OniCropping)))
    return static_cast<const OniCropping*>(data)->enabled ? ONI_STATUS_NOT_SUPPORTED : ONI_STATUS_OK;
  if (id == ONI_STREAM_PROPERTY_MIRRORING && size == static_cast<int>(sizeof(OniBool)))
    return *static_cast<const OniBool*>(data) ? ONI_STATUS_NOT_SUPPORTED : ONI_STATUS_OK;
  return ONI_STATUS_NOT_SUPPORTED;
}

OniBool SimStream::isPropertySupported(int id) {
  switch (id) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE:
    case ONI_STREAM_PROPERTY_MIRRORING:
    case ONI_STREAM_PROPERTY_CROPPING:
    case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
    case ONI_STREAM_PROPERTY_VERTICAL_FOV:
    case ONI_STREAM_PROPERTY_MAX_VALUE:
    case ONI_STREAM_PROPERTY_MIN_VALUE:
    case ONI_STREAM_PROPERTY_STRIDE: return TRUE;
    default: return FALSE;
  }
}

}  // namespace
}  // namespace sf::sim

ONI_EXPORT_DRIVER(sf::sim::SimDriver)
