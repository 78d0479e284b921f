#include "hal/freenect/depth_sensor_freenect.hpp"

#include <dlfcn.h>
#include <libfreenect.h>
#include <sys/time.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <thread>

#include "base/quote.hpp"
#include "hal/kinect_disparity.hpp"
#include "hal/sensor_errors.hpp"

namespace sf::hal::freenect {
namespace {

constexpr int kReadTimeoutMs = 10000;    // read(): longer than any stall the watchdog allows
constexpr int kEventTimeoutMs = 100;     // one freenect_process_events_timeout() at most
constexpr int kLibusbInterrupted = -10;  // LIBUSB_ERROR_INTERRUPTED: retry, not a failure
constexpr std::size_t kPixels = static_cast<std::size_t>(kWidth) * kHeight;

// Nicolas Burrus, "Kinect calibration" (2011), the same source as the disparity model: the IR
// (depth) camera, and the colour camera that FREENECT_DEPTH_REGISTERED resamples into.
constexpr float kDepthCamera[4] = {594.214342f, 591.040537f, 339.307810f, 242.739138f};
constexpr float kColorCamera[4] = {529.215081f, 525.563936f, 328.942720f, 267.480682f};

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

struct FreenectDepthSensor::Device {
  freenect_context* ctx = nullptr;
  freenect_device* dev = nullptr;
  int index = 0;
  bool fakenect = false;
  std::uint64_t dump_frames = 0;  // fakenect: depth frames in the dump's INDEX.txt
  std::uint64_t published = 0;    // USB thread only
  freenect_frame_mode mm{}, registered{}, bit11{};
  bool has_mm = false, has_registered = false, has_bit11 = false;
  FrameExchange exchange;
  std::thread thread;
  std::atomic<bool> running{false};
  std::atomic<std::int64_t> last_frame_ms{0};
  bool frame_suspect = false;  // USB thread only: libfreenect logged trouble with this frame
  char last_error[200] = {};   // libfreenect's last error message, for our one-line errors

  ~Device();
  void run();
};

namespace {

// libfreenect calls back on the thread that called into it: open() on the caller's, frames and
// their log lines on the USB thread. Each sets this first.
thread_local FreenectDepthSensor::Device* t_device = nullptr;

void on_log(freenect_context*, freenect_loglevel level, const char* msg) {
  FreenectDepthSensor::Device* d = t_device;
  if (!d || !msg) return;
  // The depth stream is 0x70. Lost packets leave stale data in the frame and a short packet
  // leaves a hole: the frame they end up in is not passed on.
  if (std::strncmp(msg, "[Stream 70] ", 12) == 0) {
    const char* rest = msg + 12;
    const bool lost = std::strncmp(rest, "Lost ", 5) == 0 && !std::strstr(rest, "total packets");
    if (lost || std::strncmp(rest, "Expected ", 9) == 0) d->frame_suspect = true;
  }
  if (level <= FREENECT_LOG_ERROR) {
    std::size_t n = std::min(std::strlen(msg), sizeof d->last_error - 1);
    while (n > 0 && (msg[n - 1] == '\n' || msg[n - 1] == '\r')) --n;
    std::memcpy(d->last_error, msg, n);
    d->last_error[n] = '\0';
  }
}

void on_depth(freenect_device*, void* data, std::uint32_t timestamp) {
  FreenectDepthSensor::Device* d = t_device;
  if (!d || !data) return;
  std::memcpy(d->exchange.back(), data, kPixels * sizeof(std::uint16_t));
  d->exchange.publish(timestamp, d->frame_suspect);
  ++d->published;
  d->frame_suspect = false;
  d->last_frame_ms.store(now_ms(), std::memory_order_relaxed);
}

std::string library_said(const FreenectDepthSensor::Device& d) {
  return d.last_error[0] ? std::string(" (libfreenect: ") + escape_text(d.last_error) + ")" : std::string();
}

// Depth frames in a fakenect dump: the "d-..." lines of INDEX.txt.
std::uint64_t count_dump_frames(const std::string& index_path) {
  std::ifstream in(index_path);
  std::uint64_t n = 0;
  for (std::string line; std::getline(in, line);)
    if (line.size() > 2 && line[0] == 'd' && line[1] == '-') ++n;
  return n;
}

using ListAttributes = int (*)(freenect_context*, freenect_device_attributes**);
using FreeAttributes = void (*)(freenect_device_attributes*);

}  // namespace

bool fakenect_loaded() {
  // fakenect's libfreenect exports its pacing helper; the real one has no such symbol.
  return dlsym(RTLD_DEFAULT, "sleep_highres") != nullptr;
}

Status convert_raw_depth(const std::uint16_t* raw, PixelFormat format, pipe::DepthImage& out) {
  if (out.width() != kWidth || out.height() != kHeight)
    return {StatusCode::invalid_argument,
            "freenect: slot is " + std::to_string(out.width()) + "x" + std::to_string(out.height()) + ", not 640x480"};
  std::uint16_t* dst = out.data();
  if (format == PixelFormat::disparity11) {
    std::uint16_t bits = 0;
    for (std::size_t i = 0; i < kPixels; ++i) bits = static_cast<std::uint16_t>(bits | raw[i]);
    if (bits & ~std::uint16_t{kKinectDisparityLevels - 1})
      return {StatusCode::corrupt_data, "freenect: disparity frame with values over 11 bits"};
    const auto& lut = kinect_mm_from_disparity_lut();
    for (std::size_t i = 0; i < kPixels; ++i) dst[i] = lut[raw[i]];
    return Status::ok();
  }
  if (format != PixelFormat::depth_mm)
    return {StatusCode::invalid_argument, std::string("freenect: no conversion from ") + to_string(format)};
  for (std::size_t i = 0; i < kPixels; ++i) dst[i] = raw[i] <= kKinectMaxDepthMm ? raw[i] : 0;
  return Status::ok();
}

void FreenectDepthSensor::Device::run() {
  t_device = this;
  timeval timeout{0, kEventTimeoutMs * 1000};
  while (running.load(std::memory_order_relaxed)) {
    const int r = freenect_process_events_timeout(ctx, &timeout);
    if (r == kLibusbInterrupted) continue;
    if (r < 0) {
      // fakenect returns -1 after the dump's last line; libfreenect when the camera died.
      if (fakenect) {
        exchange.finish({StatusCode::end_of_stream, "freenect: end of the fakenect dump"});
      } else {
        exchange.finish({StatusCode::disconnected,
                         "freenect:" + std::to_string(index) + ": the Kinect stopped streaming" + library_said(*this)});
      }
      return;
    }
    if (fakenect) {
      // A replay: the next frame waits until the reader has this one.
      while (running.load(std::memory_order_relaxed) && !exchange.wait_taken(kEventTimeoutMs)) {}
      // After the last depth frame listed, end here rather than let fakenect print that its
      // index ran out.
      if (dump_frames > 0 && published >= dump_frames) {
        exchange.finish({StatusCode::end_of_stream, "freenect: end of the fakenect dump"});
        return;
      }
    } else if (now_ms() - last_frame_ms.load(std::memory_order_relaxed) > kStallMs) {
      if (freenect_num_devices(ctx) <= index) {
        exchange.finish(
            {StatusCode::disconnected, "freenect:" + std::to_string(index) + ": the Kinect is gone from the USB bus"});
        return;
      }
      last_frame_ms.store(now_ms(), std::memory_order_relaxed);  // still there: look again later
    }
  }
}

FreenectDepthSensor::Device::~Device() {
  Device* const previous = t_device;
  t_device = this;
  if (dev) freenect_close_device(dev);
  if (ctx) freenect_shutdown(ctx);
  t_device = previous == this ? nullptr : previous;
}

FreenectDepthSensor::FreenectDepthSensor() = default;

FreenectDepthSensor::~FreenectDepthSensor() { close(); }

void FreenectDepthSensor::close() {
  (void)stop();
  device_.reset();
  modes_.clear();
  mode_ = {};
  registered_ = false;
  stream_length_ = 0;
}

Status FreenectDepthSensor::enumerate(std::vector<SensorInfo>& out) {
  out.clear();
  freenect_context* ctx = nullptr;
  if (freenect_init(&ctx, nullptr) < 0 || !ctx) return {StatusCode::io_error, "freenect: libfreenect could not start"};
  freenect_set_log_level(ctx, FREENECT_LOG_FATAL);  // enumeration is quiet
  freenect_select_subdevices(ctx, FREENECT_DEVICE_CAMERA);
  const int n = freenect_num_devices(ctx);
  const bool fake = fakenect_loaded();
  std::vector<std::string> serials(static_cast<std::size_t>(std::max(n, 0)));
  // fakenect 0.5.3 has no attribute listing: look it up rather than link it.
  auto list = reinterpret_cast<ListAttributes>(dlsym(RTLD_DEFAULT, "freenect_list_device_attributes"));
  auto free_list = reinterpret_cast<FreeAttributes>(dlsym(RTLD_DEFAULT, "freenect_free_device_attributes"));
  if (!fake && n > 0 && list && free_list) {
    freenect_device_attributes* attributes = nullptr;
    if (list(ctx, &attributes) >= 0) {
      std::size_t i = 0;
      for (auto* a = attributes; a && i < serials.size(); a = a->next, ++i)
        if (a->camera_serial) serials[i] = a->camera_serial;
      free_list(attributes);
    }
  }
  std::vector<DepthMode> modes;
  if (!fake) modes.push_back({kWidth, kHeight, kFps, PixelFormat::depth_mm});
  modes.push_back({kWidth, kHeight, kFps, PixelFormat::disparity11});
  for (int i = 0; i < n; ++i) {
    SensorInfo info;
    info.uri = "freenect:" + std::to_string(i);
    if (fake) {
      const char* path = std::getenv("FAKENECT_PATH");
      info.model = "Kinect v1 (fakenect replay of " + escape_text(path ? path : "?") + ")";
    } else {
      info.model = "Microsoft Kinect v1";
      if (!serials[static_cast<std::size_t>(i)].empty())
        info.model += " serial " + escape_text(serials[static_cast<std::size_t>(i)]);
    }
    info.modes = modes;
    out.push_back(std::move(info));
  }
  freenect_shutdown(ctx);
  return Status::ok();
}

namespace {

// freenect[:INDEX][?format=depth_mm|disparity11]
Status parse_freenect_uri(std::string_view uri, const std::string& quoted, int& index, std::string_view& format) {
  std::string_view rest = uri;
  if (const std::size_t q = rest.find('?'); q != std::string_view::npos) {
    const std::string_view query = rest.substr(q + 1);
    rest = rest.substr(0, q);
    if (query.substr(0, 7) != "format=")
      return {StatusCode::invalid_argument, "source '" + quoted + "': the only option is format=depth_mm|disparity11"};
    format = query.substr(7);
    if (format != "depth_mm" && format != "disparity11")
      return {StatusCode::invalid_argument, "source '" + quoted + "': format must be depth_mm or disparity11"};
  }
  index = 0;
  if (rest.substr(0, 8) != "freenect" || (rest.size() > 8 && rest[8] != ':'))
    return {StatusCode::invalid_argument, "source '" + quoted + "': not a freenect[:INDEX] URI"};
  if (rest.size() > 8) {
    const std::string_view digits = rest.substr(9);
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), index);
    if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size() || index < 0)
      return {StatusCode::invalid_argument, "source '" + quoted + "': INDEX must be a device number (0, 1, ...)"};
  }
  return Status::ok();
}

// libfreenect's context, for the camera only; under fakenect, the dump's length.
Status start_library(FreenectDepthSensor::Device& d, std::uint64_t& stream_length) {
  if (freenect_init(&d.ctx, nullptr) < 0 || !d.ctx) {
    d.ctx = nullptr;
    return {StatusCode::io_error, "freenect: libfreenect could not start (libusb failed to initialise)"};
  }
  freenect_set_log_callback(d.ctx, on_log);
  freenect_set_log_level(d.ctx, FREENECT_LOG_INFO);  // packet loss is logged at info
  freenect_select_subdevices(d.ctx, FREENECT_DEVICE_CAMERA);
  if (d.fakenect) {
    // fakenect exits the process when its dump is missing: say so first, as one line.
    const char* path = std::getenv("FAKENECT_PATH");
    const std::string index_path = std::string(path ? path : "") + "/INDEX.txt";
    if (!path || !std::ifstream(index_path))
      return {StatusCode::not_found, "freenect: running under fakenect, but there is no dump at FAKENECT_PATH (" +
                                         escape_text(index_path) + " is missing)"};
    stream_length = count_dump_frames(index_path);
  }
  return Status::ok();
}

Status open_camera(FreenectDepthSensor::Device& d, const std::string& quoted) {
  const int n = freenect_num_devices(d.ctx);
  if (n <= 0) {
    return {StatusCode::not_found,
            "freenect: no Kinect v1 found (libfreenect sees no camera on USB; check the "
            "cable, the power supply and the udev rules, or replay a dump with fakenect)"};
  }
  if (d.index >= n) {
    return {StatusCode::not_found,
            "source '" + quoted + "': no such Kinect (libfreenect sees " + std::to_string(n) + ", numbered from 0)"};
  }
  if (freenect_open_device(d.ctx, &d.dev, d.index) < 0 || !d.dev) {
    d.dev = nullptr;
    return {StatusCode::io_error, "source '" + quoted + "': cannot open the Kinect" + library_said(d) +
                                      "; is it in use, or are the udev rules (plugdev) missing?"};
  }
  return Status::ok();
}

// The 640x480 depth modes the device offers, millimetres first.
void find_depth_modes(FreenectDepthSensor::Device& d, std::vector<DepthMode>& modes) {
  // Under fakenect every mode query returns the 11-bit mode, and asking for another aborts.
  for (int i = 0, count = freenect_get_depth_mode_count(); i < count; ++i) {
    const freenect_frame_mode m = freenect_get_depth_mode(i);
    if (!m.is_valid || m.resolution != FREENECT_RESOLUTION_MEDIUM || m.width != kWidth || m.height != kHeight) continue;
    if (m.depth_format == FREENECT_DEPTH_11BIT) d.bit11 = m, d.has_bit11 = true;
    if (d.fakenect) continue;
    if (m.depth_format == FREENECT_DEPTH_MM) d.mm = m, d.has_mm = true;
    if (m.depth_format == FREENECT_DEPTH_REGISTERED) d.registered = m, d.has_registered = true;
  }
  if (d.has_mm) modes.push_back({kWidth, kHeight, kFps, PixelFormat::depth_mm});
  if (d.has_bit11) modes.push_back({kWidth, kHeight, kFps, PixelFormat::disparity11});
}

// The mode the URI's format= asks for, else the first offered.
Status pick_mode(const std::vector<DepthMode>& modes, std::string_view format, bool fakenect, const std::string& quoted,
                 DepthMode& out) {
  if (modes.empty())
    return {StatusCode::unsupported, "source '" + quoted + "': libfreenect offers no 640x480 depth mode"};
  out = modes.front();
  if (format.empty()) return Status::ok();
  const PixelFormat wanted = format == "depth_mm" ? PixelFormat::depth_mm : PixelFormat::disparity11;
  const auto it = std::find_if(modes.begin(), modes.end(), [&](const DepthMode& m) { return m.format == wanted; });
  if (it == modes.end()) {
    return {StatusCode::unsupported, "source '" + quoted + "': " + std::string(format) + " is not offered" +
                                         (fakenect ? " under fakenect (it replays disparity11 only)" : "")};
  }
  out = *it;
  return Status::ok();
}

}  // namespace

Status FreenectDepthSensor::open(std::string_view uri) {
  close();
  const std::string quoted = escape_text(uri);
  int index = 0;
  std::string_view format;
  if (Status s = parse_freenect_uri(uri, quoted, index, format); !s) return s;

  auto d = std::make_unique<Device>();
  d->index = index;
  d->fakenect = fakenect_loaded();
  t_device = d.get();  // libfreenect's log callback reports to it
  struct ClearThreadDevice {
    ~ClearThreadDevice() { t_device = nullptr; }
  } clear_thread_device;
  if (Status s = start_library(*d, stream_length_); !s) return s;
  if (Status s = open_camera(*d, quoted); !s) return s;
  find_depth_modes(*d, modes_);
  if (Status s = pick_mode(modes_, format, d->fakenect, quoted, mode_); !s) {
    modes_.clear();
    return s;
  }
  fakenect_ = d->fakenect;
  uri_ = std::string(uri);
  device_ = std::move(d);
  if (was_disconnected_) ++reconnects_;
  was_disconnected_ = false;
  return Status::ok();
}

Status FreenectDepthSensor::list_modes(std::vector<DepthMode>& out) const {
  out = modes_;
  if (!device_) return {StatusCode::not_started, "freenect: list_modes() before open()"};
  return Status::ok();
}

Status FreenectDepthSensor::select_mode(const DepthMode& mode) {
  if (!device_) return {StatusCode::not_started, "freenect: select_mode() before open()"};
  if (started_) return {StatusCode::invalid_argument, "freenect: select_mode() while streaming; stop() first"};
  if (Status s = mode_not_available("freenect: the Kinect", mode, modes_); !s) return s;
  if (mode.format != PixelFormat::depth_mm) registered_ = false;
  mode_ = mode;
  return Status::ok();
}

Status FreenectDepthSensor::set_depth_to_color_registration(bool on) {
  if (!on) {
    registered_ = false;
    return Status::ok();
  }
  if (!device_) return {StatusCode::not_started, "freenect: registration asked for before open()"};
  if (started_) return {StatusCode::invalid_argument, "freenect: registration must be set before start()"};
  if (fakenect_)
    return {StatusCode::unsupported, "freenect: fakenect 0.5.3 replays only 11-bit disparity, not registered depth"};
  if (mode_.format != PixelFormat::depth_mm || !device_->has_registered)
    return {StatusCode::unsupported,
            std::string("freenect: registration needs the depth_mm mode (selected: ") + to_string(mode_.format) + ")"};
  registered_ = true;
  return Status::ok();
}

Status FreenectDepthSensor::start() {
  if (!device_) return {StatusCode::not_started, "freenect: start() before open()"};
  if (started_) return Status::ok();
  Device& d = *device_;
  t_device = &d;
  const freenect_frame_mode& m =
      mode_.format == PixelFormat::disparity11 ? d.bit11 : (registered_ ? d.registered : d.mm);
  d.last_error[0] = '\0';
  if (freenect_set_depth_mode(d.dev, m) < 0) {
    t_device = nullptr;
    return {StatusCode::io_error, "freenect: the Kinect refused mode " + to_string(mode_) + library_said(d)};
  }
  freenect_set_depth_callback(d.dev, on_depth);
  d.exchange.init(kPixels);
  d.dump_frames = stream_length_;
  d.published = 0;
  if (freenect_start_depth(d.dev) < 0) {
    t_device = nullptr;
    return {StatusCode::io_error, "freenect: cannot start the depth stream" + library_said(d)};
  }
  t_device = nullptr;
  d.frame_suspect = false;
  d.last_frame_ms.store(now_ms());
  d.running.store(true);
  d.thread = std::thread([&d] { d.run(); });
  next_index_ = 0;
  started_ = true;
  return Status::ok();
}

Status FreenectDepthSensor::stop() {
  if (!started_ || !device_) return Status::ok();
  Device& d = *device_;
  d.running.store(false);
  if (d.thread.joinable()) d.thread.join();
  t_device = &d;
  freenect_stop_depth(d.dev);
  t_device = nullptr;
  started_ = false;
  return Status::ok();
}

Status FreenectDepthSensor::read(DepthFrame& slot) { return read_for(slot, kReadTimeoutMs); }

Status FreenectDepthSensor::read_for(DepthFrame& slot, int timeout_ms) {
  if (!started_ || !device_) return {StatusCode::not_started, "freenect: read() before start()"};
  if (slot.depth_mm.width() != kWidth || slot.depth_mm.height() != kHeight)
    return {StatusCode::invalid_argument, "freenect: slot not allocated for " + to_string(mode_)};
  const std::int64_t deadline = now_ms() + std::max(timeout_ms, 0);
  for (;;) {
    const RawFrame* frame = nullptr;
    const int left = static_cast<int>(std::max<std::int64_t>(deadline - now_ms(), 0));
    Status status = device_->exchange.take(left, frame);
    if (!status) {
      if (status.code() == StatusCode::disconnected) was_disconnected_ = true;
      return status;
    }
    if (frame->suspect || !convert_raw_depth(frame->pixels.data(), mode_.format, slot.depth_mm)) {
      ++corrupt_dropped_;
      continue;
    }
    slot.timestamp_s = static_cast<double>(frame->unwrapped_ticks) / kClockHz;
    slot.device_timestamp_us = frame->device_ticks / 60u;  // 60 ticks a microsecond
    slot.index = next_index_++;
    slot.has_ground_truth = false;
    slot.T_world_from_cam_truth = pipe::Pose::Identity();
    slot.has_color = false;
    return Status::ok();
  }
}

Status FreenectDepthSensor::intrinsics(pipe::Intrinsics& out) const {
  if (!device_) return {StatusCode::not_started, "freenect: intrinsics() before open()"};
  const float* k = registered_ ? kColorCamera : kDepthCamera;
  out = {};
  out.fx = k[0];
  out.fy = k[1];
  out.cx = k[2];
  out.cy = k[3];
  out.width = kWidth;
  out.height = kHeight;
  return Status::ok();
}

SensorCounters FreenectDepthSensor::counters() const {
  SensorCounters c;
  c.corrupt_dropped = corrupt_dropped_.load(std::memory_order_relaxed);
  c.reconnects = reconnects_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace sf::hal::freenect
