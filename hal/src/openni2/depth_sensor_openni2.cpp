#include "hal/openni2/depth_sensor_openni2.hpp"

#include <OpenNI.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <system_error>

#include "base/quote.hpp"
#include "hal/openni2/frame_recorder_oni.hpp"
#include "hal/sensor_errors.hpp"

namespace sf::hal::openni2 {
namespace {

constexpr int kWaitSliceMs = 100;  // how often a waiting read looks for a disconnect

// OpenNI2's extended error on one line: its log ends each entry with a newline.
std::string extended_error() {
  std::string text = openni::OpenNI::getExtendedError();
  std::string out;
  for (char c : text) {
    if (c == '\n' || c == '\r') {
      if (!out.empty() && out.back() != ' ') out += "; ";
    } else if (c == '\t' || c == ' ') {
      if (!out.empty() && out.back() != ' ') out += ' ';  // its entries start with a tab
    } else {
      out += c;
    }
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ';')) out.pop_back();
  return escape_text(out);
}

// message, then OpenNI2's own explanation when it has one.
std::string with_detail(std::string message) {
  const std::string detail = extended_error();
  if (!detail.empty()) message += " (OpenNI2: " + detail + ")";
  return message;
}

bool to_depth_mode(const openni::VideoMode& vm, DepthMode& out) {
  if (vm.getPixelFormat() != openni::PIXEL_FORMAT_DEPTH_1_MM) return false;
  out = {vm.getResolutionX(), vm.getResolutionY(), vm.getFps(), PixelFormat::depth_mm};
  return true;
}

bool to_color_mode(const openni::VideoMode& vm, DepthMode& out) {
  if (vm.getPixelFormat() != openni::PIXEL_FORMAT_RGB888) return false;
  out = {vm.getResolutionX(), vm.getResolutionY(), vm.getFps(), PixelFormat::rgb888};
  return true;
}

std::vector<DepthMode> modes_of(const openni::SensorInfo* info, bool (*convert)(const openni::VideoMode&, DepthMode&)) {
  std::vector<DepthMode> out;
  if (info == nullptr) return out;
  const openni::Array<openni::VideoMode>& vms = info->getSupportedVideoModes();
  for (int i = 0; i < vms.getSize(); ++i) {
    DepthMode m;
    if (convert(vms[i], m) && std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
  }
  return out;
}

// Pinhole intrinsics from a stream's fields of view, principal point at the centre (where
// OpenNI2's own depth-to-world conversion puts it).
bool intrinsics_from_fov(const openni::VideoStream& stream, int width, int height, pipe::Intrinsics& out) {
  const double hfov = stream.getHorizontalFieldOfView();
  const double vfov = stream.getVerticalFieldOfView();
  if (!(hfov > 0.0 && hfov < 3.1 && vfov > 0.0 && vfov < 3.1)) return false;
  out = {};
  out.fx = static_cast<float>(width / (2.0 * std::tan(hfov / 2.0)));
  out.fy = static_cast<float>(height / (2.0 * std::tan(vfov / 2.0)));
  out.cx = static_cast<float>(width) / 2.0f;
  out.cy = static_cast<float>(height) / 2.0f;
  out.width = width;
  out.height = height;
  return true;
}

// The first frame's time, which `scanforge record` appends after an .oni's end record (see
// frame_recorder_oni.hpp); 0 when the file has none.
std::uint64_t read_time_base_us(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return 0;
  char tail[kOniTimeBaseBytes + 1] = {};
  std::uint64_t base = 0;
  if (std::fseek(file, -static_cast<long>(kOniTimeBaseBytes), SEEK_END) == 0 &&
      std::fread(tail, 1, kOniTimeBaseBytes, file) == kOniTimeBaseBytes &&
      std::strncmp(tail, kOniTimeBasePrefix, std::strlen(kOniTimeBasePrefix)) == 0 &&
      tail[kOniTimeBaseBytes - 1] == '\n') {
    const char* digits = tail + std::strlen(kOniTimeBasePrefix);
    for (const char* p = digits; p < tail + kOniTimeBaseBytes - 1; ++p) {
      if (*p < '0' || *p > '9') {
        base = 0;
        break;
      }
      base = base * 10 + static_cast<std::uint64_t>(*p - '0');
    }
  }
  std::fclose(file);
  return base;
}

// OpenNI2 is started once per process and never shut down: shutdown() unloads the driver
// plugins, and memory they never freed then shows as leaked (LeakSanitizer reports the PS1080
// and file drivers' allocations). A start that failed is tried again by the next sensor.
class OpenNIRef {
 public:
  Status acquire() {
    static std::mutex mutex;
    static bool started = false;
    std::lock_guard lock(mutex);
    if (started) return Status::ok();
    if (openni::OpenNI::initialize() != openni::STATUS_OK) {
      Status s{StatusCode::not_found, with_detail("openni2: OpenNI2 could not start (no drivers?)")};
      openni::OpenNI::shutdown();  // a failed initialize() is still counted
      return s;
    }
    started = true;
    return Status::ok();
  }
};

}  // namespace

struct OpenNI2DepthSensor::Impl : openni::OpenNI::DeviceDisconnectedListener {
  // OpenNI2 calls this from its own thread (a driver's hotplug thread).
  void onDeviceDisconnected(const openni::DeviceInfo* info) override {
    if (info != nullptr && device_uri == info->getUri()) gone = true;
  }

  void close() {
    if (listening) {
      openni::OpenNI::removeDeviceDisconnectedListener(this);
      listening = false;
    }
    frame.release();
    color_frame.release();
    if (depth.isValid()) {
      depth.stop();
      depth.destroy();
    }
    if (color.isValid()) {
      color.stop();
      color.destroy();
    }
    if (device.isValid()) device.close();
    open = started = file = false;
    color_on = false;
    modes.clear();
    color_modes.clear();
    mode = {};
    color_mode = {};
    intrinsics = {};
    total_frames = frames_seen = frames_read = 0;
    time_base_us = 0;
    gone = false;
  }

  Status check_open(const char* what) const {
    if (!open) return {StatusCode::not_started, std::string("openni2: ") + what + " before open()"};
    return Status::ok();
  }

  std::string name() const { return quote_text(uri); }

  OpenNIRef openni_ref;
  openni::Device device;
  openni::VideoStream depth;
  openni::VideoStream color;
  openni::VideoFrameRef frame;
  openni::VideoFrameRef color_frame;
  std::string uri;         // as given to open()
  std::string device_uri;  // OpenNI2's, for the disconnect listener
  bool open = false;
  bool started = false;
  bool file = false;
  bool listening = false;
  bool color_on = false;
  bool ever_gone = false;
  std::atomic<bool> gone{false};
  std::vector<DepthMode> modes;
  std::vector<DepthMode> color_modes;
  DepthMode mode;
  DepthMode color_mode;
  pipe::Intrinsics intrinsics;
  pipe::Intrinsics color_intrinsics;
  std::uint64_t total_frames = 0;  // recordings only
  std::uint64_t time_base_us = 0;  // recordings: added to OpenNI2's first-frame-relative times
  std::uint64_t frames_seen = 0;   // every frame OpenNI2 handed over, dropped ones too
  std::uint64_t frames_read = 0;
  SensorCounters counters;
};

OpenNI2DepthSensor::OpenNI2DepthSensor() : impl_(std::make_unique<Impl>()) {}

OpenNI2DepthSensor::~OpenNI2DepthSensor() { impl_->close(); }

Status OpenNI2DepthSensor::enumerate(std::vector<SensorInfo>& out) {
  out.clear();
  if (Status s = impl_->openni_ref.acquire(); !s) return s;
  openni::Array<openni::DeviceInfo> devices;
  openni::OpenNI::enumerateDevices(&devices);
  for (int i = 0; i < devices.getSize(); ++i) {
    SensorInfo info;
    info.uri = std::string("openni2:") + devices[i].getUri();
    info.model = std::string(devices[i].getVendor()) + " " + devices[i].getName();
    openni::Device probe;
    if (probe.open(devices[i].getUri()) == openni::STATUS_OK) {
      info.modes = modes_of(probe.getSensorInfo(openni::SENSOR_DEPTH), to_depth_mode);
      info.color_modes = modes_of(probe.getSensorInfo(openni::SENSOR_COLOR), to_color_mode);
      probe.close();
    }
    out.push_back(std::move(info));
  }
  return Status::ok();
}

Status OpenNI2DepthSensor::open(std::string_view uri) {
  Impl& d = *impl_;
  const bool was_gone = d.ever_gone;
  d.close();
  d.uri = std::string(uri);
  std::string target;  // what openni::Device::open() gets; empty = the first device
  if (uri == "openni2") {
  } else if (uri.substr(0, 8) == "openni2:") {
    target = std::string(uri.substr(8));
    if (target.empty())
      return {StatusCode::invalid_argument, "URI " + quote_text(uri) + " names no device (use openni2 or openni2:URI)"};
  } else if (uri.substr(0, 4) == "oni:") {
    target = std::string(uri.substr(4));
    if (target.empty())
      return {StatusCode::invalid_argument, "URI " + quote_text(uri) + " names no file (use oni:FILE)"};
    std::error_code ec;
    if (!std::filesystem::is_regular_file(target, ec))
      return {StatusCode::not_found, escape_text(target) + ": no such file"};
    d.file = true;
  } else {
    return {StatusCode::invalid_argument,
            "URI " + quote_text(uri) + " is not an OpenNI2 URI (openni2, openni2:URI or oni:FILE)"};
  }
  if (Status s = d.openni_ref.acquire(); !s) return s;

  if (d.device.open(target.empty() ? openni::ANY_DEVICE : target.c_str()) != openni::STATUS_OK) {
    const std::string detail = with_detail("");
    if (d.file)
      return {StatusCode::corrupt_data, escape_text(target) + ": OpenNI2 cannot play this recording" + detail};
    openni::Array<openni::DeviceInfo> devices;
    openni::OpenNI::enumerateDevices(&devices);
    if (devices.getSize() == 0)
      return {
          StatusCode::not_found,
          "openni2: no device found (is the camera plugged in, and the libopenni2-0 udev rule installed?)" + detail};
    return {StatusCode::not_found, "openni2: cannot open device " + quote_text(target) + detail};
  }
  d.device_uri = d.device.getDeviceInfo().getUri();
  if (d.depth.create(d.device, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
    Status s{StatusCode::unsupported, with_detail("openni2: " + d.name() + " has no depth stream")};
    d.close();
    return s;
  }
  if (d.file) {
    openni::PlaybackControl* playback = d.device.getPlaybackControl();
    // Speed -1 is OpenNI2's manual mode: the file driver reads the next frame only when the
    // reader waits for one, so playback is lossless and as fast as the reader.
    if (playback == nullptr || playback->setSpeed(-1.0f) != openni::STATUS_OK ||
        playback->setRepeatEnabled(false) != openni::STATUS_OK) {
      Status s{StatusCode::io_error, with_detail("openni2: " + d.name() + ": cannot set up playback")};
      d.close();
      return s;
    }
    d.time_base_us = read_time_base_us(target);
    const int frames = playback->getNumberOfFrames(d.depth);
    d.total_frames = frames > 0 ? static_cast<std::uint64_t>(frames) : 0;
    DepthMode m;
    if (!to_depth_mode(d.depth.getVideoMode(), m)) {
      Status s{StatusCode::unsupported, "openni2: " + d.name() + ": the recording's depth is not in millimetres"};
      d.close();
      return s;
    }
    d.modes = {m};
  } else {
    d.modes = modes_of(d.device.getSensorInfo(openni::SENSOR_DEPTH), to_depth_mode);
    d.color_modes = modes_of(d.device.getSensorInfo(openni::SENSOR_COLOR), to_color_mode);
    if (d.modes.empty()) {
      Status s{StatusCode::unsupported, "openni2: " + d.name() + " offers no millimetre depth mode"};
      d.close();
      return s;
    }
  }
  if (d.depth.isPropertySupported(openni::STREAM_PROPERTY_MIRRORING) && d.depth.getMirroringEnabled() &&
      d.depth.setMirroringEnabled(false) != openni::STATUS_OK) {
    Status s{StatusCode::io_error, with_detail("openni2: " + d.name() + ": cannot turn mirroring off")};
    d.close();
    return s;
  }
  d.open = true;
  const auto preferred = std::find(d.modes.begin(), d.modes.end(), kPreferredMode);
  if (Status s = select_mode(preferred != d.modes.end() ? *preferred : d.modes.front()); !s) {
    d.close();
    return s;
  }
  if (openni::OpenNI::addDeviceDisconnectedListener(&d) == openni::STATUS_OK) d.listening = true;
  if (was_gone) {
    ++d.counters.reconnects;
    d.ever_gone = false;
  }
  return Status::ok();
}

Status OpenNI2DepthSensor::list_modes(std::vector<DepthMode>& out) const {
  out.clear();
  if (Status s = impl_->check_open("list_modes()"); !s) return s;
  out = impl_->modes;
  return Status::ok();
}

Status OpenNI2DepthSensor::select_mode(const DepthMode& mode) {
  Impl& d = *impl_;
  if (Status s = d.check_open("select_mode()"); !s) return s;
  if (d.started) return {StatusCode::invalid_argument, "openni2: select_mode() while started; stop() first"};
  if (Status s = mode_not_available("openni2: " + d.name(), mode, d.modes); !s) return s;
  if (!d.file) {
    openni::VideoMode vm;
    vm.setResolution(mode.width, mode.height);
    vm.setFps(mode.fps);
    vm.setPixelFormat(openni::PIXEL_FORMAT_DEPTH_1_MM);
    if (d.depth.setVideoMode(vm) != openni::STATUS_OK)
      return {StatusCode::io_error, with_detail("openni2: " + d.name() + " refused mode " + to_string(mode))};
  }
  pipe::Intrinsics K;
  if (!intrinsics_from_fov(d.depth, mode.width, mode.height, K))
    return {StatusCode::corrupt_data, "openni2: " + d.name() + " reports no valid field of view"};
  d.mode = mode;
  d.intrinsics = K;
  return Status::ok();
}

DepthMode OpenNI2DepthSensor::mode() const { return impl_->mode; }

Status OpenNI2DepthSensor::start() {
  Impl& d = *impl_;
  if (Status s = d.check_open("start()"); !s) return s;
  if (d.started) return Status::ok();
  if (d.depth.start() != openni::STATUS_OK)
    return {StatusCode::io_error, with_detail("openni2: " + d.name() + ": depth stream does not start")};
  if (d.color_on && d.color.start() != openni::STATUS_OK) {
    d.depth.stop();
    return {StatusCode::io_error, with_detail("openni2: " + d.name() + ": colour stream does not start")};
  }
  d.started = true;
  d.frames_seen = d.frames_read = 0;
  return Status::ok();
}

Status OpenNI2DepthSensor::stop() {
  Impl& d = *impl_;
  if (!d.started) return Status::ok();
  d.frame.release();
  d.color_frame.release();
  d.depth.stop();
  if (d.color_on) d.color.stop();
  d.started = false;
  return Status::ok();
}

Status OpenNI2DepthSensor::read(DepthFrame& slot) { return read_for(slot, kReadTimeoutMs); }

Status OpenNI2DepthSensor::read_for(DepthFrame& slot, int timeout_ms) {
  Impl& d = *impl_;
  if (!d.started) return {StatusCode::not_started, "openni2: read() before start()"};
  const int w = d.mode.width;
  const int h = d.mode.height;
  if (slot.depth_mm.width() != w || slot.depth_mm.height() != h) {
    return {StatusCode::invalid_argument, "openni2: slot is " + std::to_string(slot.depth_mm.width()) + "x" +
                                              std::to_string(slot.depth_mm.height()) + ", mode is " +
                                              to_string(d.mode) + " (DepthFrame::allocate(mode()))"};
  }
  if (d.file && d.total_frames > 0 && d.frames_seen >= d.total_frames) {
    return {StatusCode::end_of_stream,
            "openni2: end of " + d.name() + " after " + std::to_string(d.frames_read) + " frames"};
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(std::max(timeout_ms, 0));
  openni::VideoStream* streams[] = {&d.depth};
  for (;;) {
    if (d.gone) {
      d.ever_gone = true;
      return {StatusCode::disconnected,
              "openni2: " + d.name() + " disconnected after " + std::to_string(d.frames_read) + " frames"};
    }
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0 && timeout_ms > 0) {
      return {StatusCode::timeout, "openni2: no frame from " + d.name() + " in " + std::to_string(timeout_ms) + " ms"};
    }
    int ready = -1;
    const int slice = static_cast<int>(std::clamp<long long>(left.count(), 0, kWaitSliceMs));
    const openni::Status rc = openni::OpenNI::waitForAnyStream(streams, 1, &ready, slice);
    if (rc == openni::STATUS_TIME_OUT) {
      if (timeout_ms <= 0) return {StatusCode::timeout, "openni2: no frame ready from " + d.name()};
      continue;
    }
    if (rc != openni::STATUS_OK)
      return {StatusCode::io_error, with_detail("openni2: " + d.name() + ": waiting for a frame failed")};
    if (d.depth.readFrame(&d.frame) != openni::STATUS_OK)
      return {StatusCode::io_error, with_detail("openni2: " + d.name() + ": reading a frame failed")};
    ++d.frames_seen;
    const openni::VideoFrameRef& f = d.frame;
    const std::size_t row_bytes = static_cast<std::size_t>(w) * sizeof(std::uint16_t);
    const bool whole = f.isValid() && f.getWidth() == w && f.getHeight() == h &&
                       f.getVideoMode().getPixelFormat() == openni::PIXEL_FORMAT_DEPTH_1_MM &&
                       f.getStrideInBytes() >= static_cast<int>(row_bytes) &&
                       static_cast<std::size_t>(f.getDataSize()) >=
                           static_cast<std::size_t>(f.getStrideInBytes()) * static_cast<std::size_t>(h - 1) + row_bytes;
    if (!whole) {
      ++d.counters.corrupt_dropped;  // short, cropped or of another mode: never passed on
      if (d.file && d.total_frames > 0 && d.frames_seen >= d.total_frames) {
        return {StatusCode::end_of_stream,
                "openni2: end of " + d.name() + " after " + std::to_string(d.frames_read) + " frames"};
      }
      continue;
    }
    const auto* src = static_cast<const unsigned char*>(f.getData());
    for (int y = 0; y < h; ++y) {
      std::memcpy(slot.depth_mm.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w),
                  src + static_cast<std::size_t>(y) * static_cast<std::size_t>(f.getStrideInBytes()), row_bytes);
    }
    slot.device_timestamp_us = f.getTimestamp() + d.time_base_us;
    slot.timestamp_s = static_cast<double>(slot.device_timestamp_us) / 1e6;
    slot.index = d.frames_read++;
    slot.has_ground_truth = false;
    slot.T_world_from_cam_truth = pipe::Pose::Identity();
    slot.has_color = false;
    if (d.color_on && slot.color.width() == d.color_mode.width && slot.color.height() == d.color_mode.height) {
      openni::VideoStream* color_streams[] = {&d.color};
      int color_ready = -1;
      if (openni::OpenNI::waitForAnyStream(color_streams, 1, &color_ready, 0) == openni::STATUS_OK &&
          d.color.readFrame(&d.color_frame) == openni::STATUS_OK && d.color_frame.isValid() &&
          d.color_frame.getWidth() == d.color_mode.width && d.color_frame.getHeight() == d.color_mode.height &&
          d.color_frame.getStrideInBytes() >= d.color_mode.width * 3) {
        const auto* csrc = static_cast<const unsigned char*>(d.color_frame.getData());
        const std::size_t crow = static_cast<std::size_t>(d.color_mode.width) * 3;
        for (int y = 0; y < d.color_mode.height; ++y) {
          std::memcpy(reinterpret_cast<unsigned char*>(slot.color.data()) + static_cast<std::size_t>(y) * crow,
                      csrc + static_cast<std::size_t>(y) * static_cast<std::size_t>(d.color_frame.getStrideInBytes()),
                      crow);
        }
        slot.has_color = true;
      }
    }
    return Status::ok();
  }
}

Status OpenNI2DepthSensor::intrinsics(pipe::Intrinsics& out) const {
  if (Status s = impl_->check_open("intrinsics()"); !s) return s;
  out = impl_->intrinsics;
  return Status::ok();
}

Status OpenNI2DepthSensor::list_color_modes(std::vector<DepthMode>& out) const {
  out.clear();
  if (Status s = impl_->check_open("list_color_modes()"); !s) return s;
  if (impl_->color_modes.empty())
    return {StatusCode::unsupported, "openni2: " + impl_->name() + " has no colour stream"};
  out = impl_->color_modes;
  return Status::ok();
}

Status OpenNI2DepthSensor::select_color_mode(const DepthMode& mode) {
  Impl& d = *impl_;
  if (Status s = d.check_open("select_color_mode()"); !s) return s;
  if (d.started) return {StatusCode::invalid_argument, "openni2: select_color_mode() while started; stop() first"};
  if (d.color_modes.empty()) return {StatusCode::unsupported, "openni2: " + d.name() + " has no colour stream"};
  if (Status s = mode_not_available("openni2: " + d.name(), mode, d.color_modes, "colour mode"); !s) return s;
  if (!d.color.isValid() && d.color.create(d.device, openni::SENSOR_COLOR) != openni::STATUS_OK)
    return {StatusCode::io_error, with_detail("openni2: " + d.name() + ": cannot open the colour stream")};
  openni::VideoMode vm;
  vm.setResolution(mode.width, mode.height);
  vm.setFps(mode.fps);
  vm.setPixelFormat(openni::PIXEL_FORMAT_RGB888);
  if (d.color.setVideoMode(vm) != openni::STATUS_OK)
    return {StatusCode::io_error, with_detail("openni2: " + d.name() + " refused colour mode " + to_string(mode))};
  if (d.color.isPropertySupported(openni::STREAM_PROPERTY_MIRRORING)) (void)d.color.setMirroringEnabled(false);
  pipe::Intrinsics K;
  if (!intrinsics_from_fov(d.color, mode.width, mode.height, K))
    return {StatusCode::corrupt_data, "openni2: " + d.name() + " reports no valid colour field of view"};
  d.color_intrinsics = K;
  d.color_mode = mode;
  d.color_on = true;
  return Status::ok();
}

Status OpenNI2DepthSensor::color_intrinsics(pipe::Intrinsics& out) const {
  if (Status s = impl_->check_open("color_intrinsics()"); !s) return s;
  if (!impl_->color_on) return {StatusCode::not_started, "openni2: color_intrinsics() before select_color_mode()"};
  out = impl_->color_intrinsics;
  return Status::ok();
}

Status OpenNI2DepthSensor::set_depth_to_color_registration(bool on) {
  Impl& d = *impl_;
  if (Status s = d.check_open("set_depth_to_color_registration()"); !s) return s;
  if (d.started) return {StatusCode::invalid_argument, "openni2: registration set while started; stop() first"};
  const openni::ImageRegistrationMode want =
      on ? openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR : openni::IMAGE_REGISTRATION_OFF;
  if (!d.device.isImageRegistrationModeSupported(want)) {
    if (!on) return Status::ok();
    return {StatusCode::unsupported, "openni2: " + d.name() + " cannot register depth to colour"};
  }
  if (d.device.setImageRegistrationMode(want) != openni::STATUS_OK)
    return {StatusCode::io_error,
            with_detail("openni2: " + d.name() + ": setting depth-to-colour registration failed")};
  return Status::ok();
}

SensorCounters OpenNI2DepthSensor::counters() const { return impl_->counters; }

std::uint64_t OpenNI2DepthSensor::stream_length() const { return impl_->file ? impl_->total_frames : 0; }

openni::VideoStream* OpenNI2DepthSensor::depth_stream() { return impl_->open ? &impl_->depth : nullptr; }

bool OpenNI2DepthSensor::is_open() const { return impl_->open; }

bool OpenNI2DepthSensor::is_file() const { return impl_->file; }

const std::string& OpenNI2DepthSensor::uri() const { return impl_->uri; }

}  // namespace sf::hal::openni2
