#include "hal/v4l2/depth_sensor_v4l2.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "base/quote.hpp"
#include "hal/sensor_errors.hpp"

namespace sf::hal::v4l2 {
namespace {

constexpr std::string_view kScheme = "v4l2:";
constexpr int kMaxEnumIndex = 256;  // a driver that never says EINVAL must not loop us forever

// Burrus' calibration of a Kinect v1 depth camera at 640x480 (OpenKinect wiki).
constexpr float kKinectFx = 594.21f, kKinectFy = 591.04f, kKinectCx = 339.31f, kKinectCy = 242.74f;
constexpr double kZ16HorizontalFovDeg = 87.0;  // RealSense D4xx depth

std::string errno_text(int err) { return std::strerror(err); }

int fps_of(const v4l2_fract& interval) {
  if (interval.numerator == 0 || interval.denominator == 0) return 0;
  return static_cast<int>(std::lround(static_cast<double>(interval.denominator) / interval.numerator));
}

// "v4l2:PATH[?depth_unit_mm=U]" -> PATH and U.
Status parse_uri(std::string_view uri, std::string& path, double& unit_mm) {
  if (uri.substr(0, kScheme.size()) != kScheme)
    return {StatusCode::invalid_argument, "URI " + quote_text(uri) + " is not a v4l2: URI (expected v4l2:/dev/videoN)"};
  std::string_view rest = uri.substr(kScheme.size());
  const std::size_t q = rest.find('?');
  const std::string_view query = q == std::string_view::npos ? std::string_view() : rest.substr(q + 1);
  rest = rest.substr(0, q);
  if (rest.empty())
    return {StatusCode::invalid_argument, "URI " + quote_text(uri) + " names no device (v4l2:/dev/videoN)"};
  path = std::string(rest);
  if (q == std::string_view::npos) return Status::ok();
  constexpr std::string_view kKey = "depth_unit_mm=";
  if (query.substr(0, kKey.size()) != kKey)
    return {StatusCode::invalid_argument,
            "URI " + quote_text(uri) + ": unknown query " + quote_text(query) + " (v4l2 takes depth_unit_mm=U)"};
  const std::string_view value = query.substr(kKey.size());
  double parsed = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), parsed);
  if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(parsed) || parsed <= 0)
    return {StatusCode::invalid_argument,
            "URI " + quote_text(uri) + ": depth_unit_mm " + quote_text(value) + " is not a positive number"};
  unit_mm = parsed;
  return Status::ok();
}

}  // namespace

V4l2DepthSensor::V4l2DepthSensor(double depth_unit_mm, std::shared_ptr<V4l2Device> device, std::string dev_dir)
    : dev_(std::move(device)),
      dev_dir_(std::move(dev_dir)),
      default_unit_mm_(depth_unit_mm),
      depth_unit_mm_(depth_unit_mm) {}

V4l2DepthSensor::~V4l2DepthSensor() { close_device(); }

Status V4l2DepthSensor::failure(const char* call, int err) {
  if (err == ENODEV) return lost(call);
  const std::string where = "v4l2:" + escape_text(path_) + ": " + call + ": " + errno_text(err);
  if (err == EBUSY) return {StatusCode::io_error, where + " (another program is using the camera)"};
  return {StatusCode::io_error, where};
}

Status V4l2DepthSensor::lost(const char* call) {
  close_device();
  was_disconnected_ = true;
  return {StatusCode::disconnected,
          "v4l2:" + escape_text(path_) + ": device went away (" + call + "); open() it again when it is back"};
}

bool V4l2DepthSensor::device_gone() {
  v4l2_capability cap{};
  return dev_->ioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0 && errno == ENODEV;
}

void V4l2DepthSensor::release_buffers() {
  for (const Buffer& b : buffers_)
    if (b.data) dev_->munmap(b.data, b.length);
  buffers_.clear();
  if (fd_ >= 0) {
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    req.count = 0;
    (void)dev_->ioctl(fd_, VIDIOC_REQBUFS, &req);  // best effort: the device may be gone
  }
}

void V4l2DepthSensor::close_device() {
  if (streaming_ && fd_ >= 0) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    (void)dev_->ioctl(fd_, VIDIOC_STREAMOFF, &type);
  }
  streaming_ = false;
  release_buffers();
  if (fd_ >= 0) dev_->close(fd_);
  fd_ = -1;
  pending_disconnect_ = false;
}

Status V4l2DepthSensor::query_modes(int fd, const std::string& path, std::vector<ModeEntry>& out, std::string& card,
                                    std::string& other_formats) {
  out.clear();
  other_formats.clear();
  const std::string where = "v4l2:" + escape_text(path);
  v4l2_capability cap{};
  if (dev_->ioctl(fd, VIDIOC_QUERYCAP, &cap) < 0) {
    const int err = errno;
    if (err == ENOTTY) return {StatusCode::unsupported, where + ": not a V4L2 device"};
    return {err == ENODEV ? StatusCode::disconnected : StatusCode::io_error,
            where + ": VIDIOC_QUERYCAP: " + errno_text(err)};
  }
  card.assign(reinterpret_cast<const char*>(cap.card),
              strnlen(reinterpret_cast<const char*>(cap.card), sizeof(cap.card)));
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
    return {StatusCode::unsupported, where + " (" + escape_text(card) + ") is not a video capture node"};
  if (!(caps & V4L2_CAP_STREAMING))
    return {StatusCode::unsupported, where + " (" + escape_text(card) + ") has no streaming (mmap) I/O"};

  for (int fi = 0; fi < kMaxEnumIndex; ++fi) {
    v4l2_fmtdesc desc{};
    desc.index = static_cast<std::uint32_t>(fi);
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (dev_->ioctl(fd, VIDIOC_ENUM_FMT, &desc) < 0) break;  // EINVAL: no more formats
    PixelFormat format;
    if (!depth_format_from_fourcc(desc.pixelformat, format)) {
      if (!(desc.flags & V4L2_FMT_FLAG_EMULATED)) {  // libv4l's converted formats are noise here
        if (!other_formats.empty()) other_formats += ", ";
        other_formats += fourcc_text(desc.pixelformat);
      }
      continue;
    }
    // Frame sizes: discrete ones as listed; a stepwise or continuous range by its largest.
    std::vector<std::pair<int, int>> sizes;
    for (int si = 0; si < kMaxEnumIndex; ++si) {
      v4l2_frmsizeenum size{};
      size.index = static_cast<std::uint32_t>(si);
      size.pixel_format = desc.pixelformat;
      if (dev_->ioctl(fd, VIDIOC_ENUM_FRAMESIZES, &size) < 0) break;
      if (size.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        sizes.emplace_back(size.discrete.width, size.discrete.height);
      } else {
        sizes.emplace_back(size.stepwise.max_width, size.stepwise.max_height);
        break;
      }
    }
    if (sizes.empty()) {  // no ENUM_FRAMESIZES: ask the driver what it would give at VGA
      v4l2_format fmt{};
      fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      fmt.fmt.pix.width = 640;
      fmt.fmt.pix.height = 480;
      fmt.fmt.pix.pixelformat = desc.pixelformat;
      fmt.fmt.pix.field = V4L2_FIELD_NONE;
      if (dev_->ioctl(fd, VIDIOC_TRY_FMT, &fmt) == 0 && fmt.fmt.pix.pixelformat == desc.pixelformat)
        sizes.emplace_back(fmt.fmt.pix.width, fmt.fmt.pix.height);
    }
    for (const auto& [w, h] : sizes) {
      std::vector<int> rates;
      for (int ii = 0; ii < kMaxEnumIndex; ++ii) {
        v4l2_frmivalenum ival{};
        ival.index = static_cast<std::uint32_t>(ii);
        ival.pixel_format = desc.pixelformat;
        ival.width = static_cast<std::uint32_t>(w);
        ival.height = static_cast<std::uint32_t>(h);
        if (dev_->ioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &ival) < 0) break;
        if (ival.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
          rates.push_back(fps_of(ival.discrete));
        } else {
          rates.push_back(fps_of(ival.stepwise.min));  // the shortest interval: the highest rate
          break;
        }
      }
      if (rates.empty()) {  // no ENUM_FRAMEINTERVALS: the current rate, else the usual 30
        v4l2_streamparm parm{};
        parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        int fps = 30;
        if (dev_->ioctl(fd, VIDIOC_G_PARM, &parm) == 0 && fps_of(parm.parm.capture.timeperframe) > 0)
          fps = fps_of(parm.parm.capture.timeperframe);
        rates.push_back(fps);
      }
      for (const int fps : rates) {
        if (fps <= 0) continue;
        const ModeEntry entry{{w, h, fps, format}, desc.pixelformat};
        if (std::none_of(out.begin(), out.end(), [&](const ModeEntry& e) { return e.mode == entry.mode; }))
          out.push_back(entry);
      }
    }
  }
  return Status::ok();
}

Status V4l2DepthSensor::enumerate(std::vector<SensorInfo>& out) {
  out.clear();
  std::error_code ec;
  std::vector<std::pair<int, std::string>> nodes;
  for (std::filesystem::directory_iterator it(dev_dir_, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= 5 || name.compare(0, 5, "video") != 0) continue;
    int number = 0;
    const auto [p, err] = std::from_chars(name.data() + 5, name.data() + name.size(), number);
    if (err != std::errc() || p != name.data() + name.size()) continue;
    nodes.emplace_back(number, it->path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  for (const auto& [number, path] : nodes) {
    const int fd = dev_->open(path.c_str(), O_RDWR | O_NONBLOCK);
    if (fd < 0) continue;  // not ours to read (permissions) or gone: not a sensor we can offer
    std::vector<ModeEntry> modes;
    std::string card, others;
    const Status s = query_modes(fd, path, modes, card, others);
    dev_->close(fd);
    if (!s || modes.empty()) continue;
    SensorInfo info;
    info.uri = std::string(kScheme) + path;
    info.model = card.empty() ? "V4L2 depth camera" : card + " (V4L2)";
    for (const ModeEntry& m : modes) info.modes.push_back(m.mode);
    out.push_back(std::move(info));
  }
  return Status::ok();
}

Status V4l2DepthSensor::open(std::string_view uri) {
  if (streaming_)
    return {StatusCode::invalid_argument, "v4l2:" + escape_text(path_) + ": open() while started; stop() first"};
  std::string path;
  double unit = default_unit_mm_;
  if (Status s = parse_uri(uri, path, unit); !s) return s;
  const bool same_device = path == path_;
  const DepthMode previous = mode_;
  close_device();
  modes_.clear();
  path_ = path;
  depth_unit_mm_ = unit;

  const std::string where = "v4l2:" + escape_text(path);
  const int fd = dev_->open(path.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT) return {StatusCode::not_found, where + ": no such device"};
    if (err == ENODEV || err == ENXIO)
      return {StatusCode::not_found, where + ": no device behind the node (unplugged?)"};
    if (err == EACCES || err == EPERM)
      return {StatusCode::io_error, where + ": permission denied (add the user to the 'video' group)"};
    return {StatusCode::io_error, where + ": open: " + errno_text(err)};
  }
  std::string others;
  if (Status s = query_modes(fd, path, modes_, card_, others); !s) {
    dev_->close(fd);
    modes_.clear();
    return s;
  }
  if (modes_.empty()) {
    dev_->close(fd);
    return {StatusCode::unsupported, where + " (" + escape_text(card_) + ") offers no depth format (Z16, Y16, Y10B)" +
                                         (others.empty() ? std::string() : "; it has " + others)};
  }
  fd_ = fd;
  // Coming back after an unplug keeps the mode the caller had chosen, when it is still offered.
  const auto has = [&](const DepthMode& m) {
    return std::any_of(modes_.begin(), modes_.end(), [&](const ModeEntry& e) { return e.mode == m; });
  };
  const auto vga = std::find_if(modes_.begin(), modes_.end(), [](const ModeEntry& e) {
    return e.mode.width == 640 && e.mode.height == 480 && e.mode.fps == 30;
  });
  if (same_device && was_disconnected_ && has(previous)) {
    mode_ = previous;
  } else {
    mode_ = (vga != modes_.end() ? *vga : modes_.front()).mode;
  }
  fourcc_ = fourcc_of(mode_.format);
  if (was_disconnected_ && same_device) ++counters_.reconnects;  // the same camera came back
  was_disconnected_ = false;
  return Status::ok();
}

Status V4l2DepthSensor::list_modes(std::vector<DepthMode>& out) const {
  out.clear();
  if (fd_ < 0) return {StatusCode::not_started, "v4l2: list_modes() before open()"};
  for (const ModeEntry& e : modes_) out.push_back(e.mode);
  return Status::ok();
}

Status V4l2DepthSensor::select_mode(const DepthMode& mode) {
  if (fd_ < 0) return {StatusCode::not_started, "v4l2: select_mode() before open()"};
  const std::string where = "v4l2:" + escape_text(path_);
  if (streaming_) return {StatusCode::invalid_argument, where + ": select_mode() while started; stop() first"};
  for (const ModeEntry& e : modes_) {
    if (e.mode == mode) {
      mode_ = mode;
      fourcc_ = e.fourcc;
      return Status::ok();
    }
  }
  std::vector<DepthMode> offered;
  for (const ModeEntry& e : modes_) offered.push_back(e.mode);
  return mode_not_available(where, mode, offered);
}

Status V4l2DepthSensor::start() {
  const std::string where = "v4l2:" + escape_text(path_);
  if (fd_ < 0)
    return was_disconnected_ ? Status{StatusCode::disconnected, where + ": device went away; open() it again"}
                             : Status{StatusCode::not_started, "v4l2: start() before open()"};
  if (streaming_) return Status::ok();

  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<std::uint32_t>(mode_.width);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(mode_.height);
  fmt.fmt.pix.pixelformat = fourcc_;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (dev_->ioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) return failure("VIDIOC_S_FMT", errno);
  if (fmt.fmt.pix.pixelformat != fourcc_ || static_cast<int>(fmt.fmt.pix.width) != mode_.width ||
      static_cast<int>(fmt.fmt.pix.height) != mode_.height) {
    return {StatusCode::invalid_argument,
            where + ": asked for " + to_string(mode_) + ", the driver set " + std::to_string(fmt.fmt.pix.width) + "x" +
                std::to_string(fmt.fmt.pix.height) + " " + fourcc_text(fmt.fmt.pix.pixelformat)};
  }
  if (Status s = unpacker_.configure(mode_.format, mode_.width, mode_.height, fmt.fmt.pix.bytesperline, depth_unit_mm_);
      !s)
    return s;

  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe = {1, static_cast<std::uint32_t>(mode_.fps)};
  if (dev_->ioctl(fd_, VIDIOC_S_PARM, &parm) < 0) {
    const int err = errno;
    if (err != ENOTTY && err != EINVAL) return failure("VIDIOC_S_PARM", err);  // else: a fixed-rate driver
  }

  v4l2_requestbuffers req{};
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  req.count = kBufferCount;
  if (dev_->ioctl(fd_, VIDIOC_REQBUFS, &req) < 0) return failure("VIDIOC_REQBUFS", errno);
  if (req.count < 2) {
    release_buffers();
    return {StatusCode::io_error,
            where + ": the driver gave " + std::to_string(req.count) + " buffers; streaming needs 2"};
  }
  buffers_.assign(req.count, Buffer{});
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = i;
    if (dev_->ioctl(fd_, VIDIOC_QUERYBUF, &buf) < 0) {
      const int err = errno;
      release_buffers();
      return failure("VIDIOC_QUERYBUF", err);
    }
    if (buf.length < unpacker_.min_bytes()) {
      release_buffers();
      return {StatusCode::corrupt_data, where + ": buffers are " + std::to_string(buf.length) + " bytes; a " +
                                            to_string(mode_) + " frame needs " + std::to_string(unpacker_.min_bytes())};
    }
    void* data = dev_->mmap(buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, buf.m.offset);
    if (data == MAP_FAILED) {
      const int err = errno;
      release_buffers();
      return failure("mmap", err);
    }
    buffers_[i] = {data, buf.length};
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    if (Status s = requeue(i); !s) {
      release_buffers();
      return s;
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (dev_->ioctl(fd_, VIDIOC_STREAMON, &type) < 0) {
    const int err = errno;
    release_buffers();
    return failure("VIDIOC_STREAMON", err);
  }
  streaming_ = true;
  have_first_sequence_ = false;
  pending_disconnect_ = false;
  return Status::ok();
}

Status V4l2DepthSensor::requeue(std::uint32_t index) {
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  buf.index = index;
  if (dev_->ioctl(fd_, VIDIOC_QBUF, &buf) < 0) return failure("VIDIOC_QBUF", errno);
  return Status::ok();
}

Status V4l2DepthSensor::stop() {
  if (!streaming_) return Status::ok();
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  (void)dev_->ioctl(fd_, VIDIOC_STREAMOFF, &type);  // a device that is gone is stopped too
  streaming_ = false;
  release_buffers();
  return Status::ok();
}

Status V4l2DepthSensor::read_for(DepthFrame& slot, int timeout_ms) {
  if (pending_disconnect_) return lost("VIDIOC_QBUF");
  const std::string_view path = path_;
  if (!streaming_) {
    if (was_disconnected_ && fd_ < 0)
      return {StatusCode::disconnected, "v4l2:" + escape_text(path) + ": device went away; open() it again"};
    return {StatusCode::not_started, "v4l2: read() before start()"};
  }
  if (slot.depth_mm.width() != mode_.width || slot.depth_mm.height() != mode_.height)
    return {StatusCode::invalid_argument, "v4l2: slot is " + std::to_string(slot.depth_mm.width()) + "x" +
                                              std::to_string(slot.depth_mm.height()) + ", mode is " + to_string(mode_) +
                                              " (DepthFrame::allocate(mode()))"};
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(std::max(timeout_ms, 0));
  for (;;) {
    int wait_ms = -1;  // a negative timeout waits for ever, as poll(2) does
    if (timeout_ms >= 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      wait_ms = static_cast<int>(std::max<std::int64_t>(left, 0));
    }
    short revents = 0;
    const int n = dev_->poll(fd_, POLLIN, revents, wait_ms);
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      return failure("poll", err);
    }
    if (n == 0)
      return {StatusCode::timeout,
              "v4l2:" + escape_text(path) + ": no frame within " + std::to_string(timeout_ms) + " ms"};
    const bool poll_error = (revents & (POLLERR | POLLHUP | POLLNVAL)) != 0;
    if (poll_error && device_gone()) return lost("poll");

    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    if (dev_->ioctl(fd_, VIDIOC_DQBUF, &buf) < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (err == EAGAIN) {
        if (poll_error)
          return {StatusCode::io_error,
                  "v4l2:" + escape_text(path) + ": poll reported an error and no buffer is ready"};
        if (timeout_ms >= 0 && Clock::now() >= deadline)
          return {StatusCode::timeout,
                  "v4l2:" + escape_text(path) + ": no frame within " + std::to_string(timeout_ms) + " ms"};
        continue;  // woken with nothing to take: wait again
      }
      if (err == EIO && device_gone()) return lost("VIDIOC_DQBUF");
      return failure("VIDIOC_DQBUF", err);
    }
    if (buf.index >= buffers_.size())
      return {StatusCode::io_error, "v4l2:" + escape_text(path) + ": driver returned buffer " +
                                        std::to_string(buf.index) + " of " + std::to_string(buffers_.size())};
    if ((buf.flags & V4L2_BUF_FLAG_ERROR) || buf.bytesused < unpacker_.min_bytes()) {
      ++counters_.corrupt_dropped;  // short or damaged: never passed on
      if (Status s = requeue(buf.index); !s) return s;
      continue;
    }
    unpacker_.unpack(static_cast<const std::uint8_t*>(buffers_[buf.index].data), slot.depth_mm.view());
    if (!have_first_sequence_) {
      first_sequence_ = buf.sequence;
      have_first_sequence_ = true;
    }
    slot.index = static_cast<std::uint32_t>(buf.sequence - static_cast<std::uint32_t>(first_sequence_));
    slot.timestamp_s = static_cast<double>(buf.timestamp.tv_sec) + 1e-6 * static_cast<double>(buf.timestamp.tv_usec);
    slot.device_timestamp_us = 0;  // V4L2 stamps buffers with the host's clock, not the camera's
    slot.has_ground_truth = false;
    slot.T_world_from_cam_truth = pipe::Pose::Identity();
    slot.has_color = false;
    // The frame is good whatever happens next; a device gone at QBUF shows at the next read.
    v4l2_buffer back{};
    back.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    back.memory = V4L2_MEMORY_MMAP;
    back.index = buf.index;
    if (dev_->ioctl(fd_, VIDIOC_QBUF, &back) < 0 && (errno == ENODEV || device_gone())) pending_disconnect_ = true;
    return Status::ok();
  }
}

Status V4l2DepthSensor::intrinsics(pipe::Intrinsics& out) const {
  if (fd_ < 0 && mode_.width == 0) return {StatusCode::not_started, "v4l2: intrinsics() before open()"};
  out = {};
  out.width = mode_.width;
  out.height = mode_.height;
  if (mode_.format == PixelFormat::z16) {
    const double f = 0.5 * mode_.width / std::tan(0.5 * kZ16HorizontalFovDeg * 3.14159265358979323846 / 180.0);
    out.fx = out.fy = static_cast<float>(f);
  } else {
    out.fx = kKinectFx * static_cast<float>(mode_.width) / 640.0f;
    out.fy = kKinectFy * static_cast<float>(mode_.height) / 480.0f;
  }
  // Principal point: the image centre for Z16; Kinect's calibrated one, scaled.
  if (mode_.format == PixelFormat::z16) {
    out.cx = 0.5f * static_cast<float>(mode_.width - 1);
    out.cy = 0.5f * static_cast<float>(mode_.height - 1);
  } else {
    out.cx = kKinectCx * static_cast<float>(mode_.width) / 640.0f;
    out.cy = kKinectCy * static_cast<float>(mode_.height) / 480.0f;
  }
  return Status::ok();
}

const char* V4l2DepthSensor::intrinsics_source() const {
  return mode_.format == PixelFormat::z16 ? "nominal 87-degree pinhole (RealSense D4xx); use --intrinsics"
                                          : "Kinect v1 depth camera (Burrus' calibration)";
}

}  // namespace sf::hal::v4l2
