#pragma once
// A scripted V4L2 device for the backend's tests: it answers the negotiation ioctls from a
// format table and plays a queue of events (frames, EAGAIN, ENODEV, ...) to poll and DQBUF,
// so the streaming state machine runs with no camera. It keeps the kernel's rules that the
// backend relies on: DQBUF hands out only queued buffers, a gone device fails every call
// with ENODEV (and polls POLLERR | POLLHUP), and unplugged nodes do not open.
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <deque>
#include <map>
#include <string>
#include <vector>

#include "hal/v4l2/v4l2_device.hpp"

namespace sf::hal::v4l2::testing {

struct FakeFormat {
  std::uint32_t fourcc = V4L2_PIX_FMT_Z16;
  std::vector<std::pair<int, int>> sizes{{640, 480}};
  std::vector<int> fps{30};
};

struct FakeEvent {
  enum Kind { frame, poll_timeout, poll_eintr, dq_eagain, dq_enodev, dq_eio_gone, poll_err_gone, qbuf_enodev };
  FakeEvent(Kind k = frame) : kind(k) {}  // NOLINT: implicit, so push({FakeEvent::dq_eagain}) reads well
  Kind kind;
  std::vector<std::uint8_t> bytes;  // frame: the payload
  std::int64_t bytesused = -1;      // frame: what the driver reports; -1 = bytes.size()
  std::uint32_t flags = 0;
  std::uint32_t sequence = 0;
  std::int64_t timestamp_us = 0;
};

class FakeV4l2Device : public V4l2Device {
 public:
  struct Node {
    std::string card = "Fake Depth Camera";
    std::uint32_t caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
    std::vector<FakeFormat> formats;
    std::size_t extra_stride = 0;  // bytes of padding per row the driver reports
  };

  void add_node(const std::string& path, Node node) { nodes_[path] = std::move(node); }
  void push(FakeEvent e) { events_.push_back(std::move(e)); }
  void unplug() { gone_ = true; }
  // A new instance of the device: nothing of the old stream survives.
  void plug_back() {
    gone_ = false;
    streaming = false;
    buffers_.clear();
    queued_.clear();
  }

  // What the backend asked for, for the tests to check.
  std::vector<std::string> calls;
  v4l2_pix_format last_fmt{};
  v4l2_fract last_timeperframe{};
  std::uint32_t requested_buffers = 0;
  int munmaps = 0;
  int closes = 0;
  int s_parm_errno = 0;           // nonzero: S_PARM fails with it
  bool spurious_wakeups = false;  // poll always says ready, DQBUF always says EAGAIN
  int dqbuf_calls = 0;
  bool streaming = false;
  std::size_t queued() const { return queued_.size(); }

  int open(const char* path, int) override {
    const auto it = nodes_.find(path);
    if (it == nodes_.end() || gone_) return fail(ENOENT);
    open_node_ = &it->second;
    return ++next_fd_;
  }
  int close(int) override {
    ++closes;
    return 0;
  }
  void* mmap(std::size_t length, int, int, int, std::int64_t offset) override {
    const std::size_t index = static_cast<std::size_t>(offset) / kPage;
    if (gone_) {
      errno = ENODEV;
      return MAP_FAILED;
    }
    if (index >= buffers_.size() || length != buffers_[index].size()) {
      errno = EINVAL;
      return MAP_FAILED;
    }
    return buffers_[index].data();
  }
  int munmap(void*, std::size_t) override {
    ++munmaps;
    return 0;
  }
  int poll(int, short, short& revents, int) override {
    revents = 0;
    if (gone_) {
      revents = POLLERR | POLLHUP;
      return 1;
    }
    if (spurious_wakeups) {
      revents = POLLIN;
      return 1;
    }
    if (events_.empty()) return 0;  // nothing more will come: the caller's timeout passes
    switch (events_.front().kind) {
      case FakeEvent::poll_timeout: events_.pop_front(); return 0;
      case FakeEvent::poll_eintr: events_.pop_front(); return fail(EINTR);
      case FakeEvent::poll_err_gone:
        events_.pop_front();
        gone_ = true;
        revents = POLLERR | POLLHUP;
        return 1;
      default: revents = POLLIN; return 1;
    }
  }

  int ioctl(int, unsigned long request, void* arg) override {
    if (gone_) return fail(ENODEV);
    switch (request) {
      case VIDIOC_QUERYCAP: {
        calls.push_back("QUERYCAP");
        auto* cap = static_cast<v4l2_capability*>(arg);
        *cap = {};
        std::strncpy(reinterpret_cast<char*>(cap->card), open_node_->card.c_str(), sizeof(cap->card) - 1);
        cap->capabilities = open_node_->caps | V4L2_CAP_DEVICE_CAPS;
        cap->device_caps = open_node_->caps;
        return 0;
      }
      case VIDIOC_ENUM_FMT: {
        auto* d = static_cast<v4l2_fmtdesc*>(arg);
        if (d->index >= open_node_->formats.size()) return fail(EINVAL);
        d->pixelformat = open_node_->formats[d->index].fourcc;
        d->flags = 0;
        return 0;
      }
      case VIDIOC_ENUM_FRAMESIZES: {
        auto* s = static_cast<v4l2_frmsizeenum*>(arg);
        const FakeFormat* f = find(s->pixel_format);
        if (!f || s->index >= f->sizes.size()) return fail(EINVAL);
        s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        s->discrete.width = static_cast<std::uint32_t>(f->sizes[s->index].first);
        s->discrete.height = static_cast<std::uint32_t>(f->sizes[s->index].second);
        return 0;
      }
      case VIDIOC_ENUM_FRAMEINTERVALS: {
        auto* i = static_cast<v4l2_frmivalenum*>(arg);
        const FakeFormat* f = find(i->pixel_format);
        if (!f || i->index >= f->fps.size()) return fail(EINVAL);
        i->type = V4L2_FRMIVAL_TYPE_DISCRETE;
        i->discrete = {1, static_cast<std::uint32_t>(f->fps[i->index])};
        return 0;
      }
      case VIDIOC_S_FMT: {
        calls.push_back("S_FMT");
        auto* fmt = static_cast<v4l2_format*>(arg);
        if (streaming) return fail(EBUSY);
        const FakeFormat* f = find(fmt->fmt.pix.pixelformat);
        if (!f) f = &open_node_->formats.front();  // drivers adjust rather than refuse
        bool size_ok = false;
        for (const auto& [w, h] : f->sizes)
          size_ok =
              size_ok || (static_cast<int>(fmt->fmt.pix.width) == w && static_cast<int>(fmt->fmt.pix.height) == h);
        if (!size_ok) {
          fmt->fmt.pix.width = static_cast<std::uint32_t>(f->sizes.front().first);
          fmt->fmt.pix.height = static_cast<std::uint32_t>(f->sizes.front().second);
        }
        fmt->fmt.pix.pixelformat = f->fourcc;
        const std::uint32_t row =
            f->fourcc == V4L2_PIX_FMT_Y10BPACK ? (fmt->fmt.pix.width * 10 + 7) / 8 : fmt->fmt.pix.width * 2;
        fmt->fmt.pix.bytesperline = row + static_cast<std::uint32_t>(open_node_->extra_stride);
        fmt->fmt.pix.sizeimage = fmt->fmt.pix.bytesperline * fmt->fmt.pix.height;
        last_fmt = fmt->fmt.pix;
        return 0;
      }
      case VIDIOC_S_PARM: {
        calls.push_back("S_PARM");
        if (s_parm_errno) return fail(s_parm_errno);
        last_timeperframe = static_cast<v4l2_streamparm*>(arg)->parm.capture.timeperframe;
        return 0;
      }
      case VIDIOC_G_PARM: return fail(ENOTTY);
      case VIDIOC_TRY_FMT: return fail(ENOTTY);
      case VIDIOC_REQBUFS: {
        auto* req = static_cast<v4l2_requestbuffers*>(arg);
        calls.push_back("REQBUFS " + std::to_string(req->count));
        buffers_.clear();
        queued_.clear();
        if (req->count == 0) return 0;
        requested_buffers = req->count;
        buffers_.assign(req->count, std::vector<std::uint8_t>(last_fmt.sizeimage));
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= buffers_.size()) return fail(EINVAL);
        b->length = static_cast<std::uint32_t>(buffers_[b->index].size());
        b->m.offset = static_cast<std::uint32_t>(b->index * kPage);
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (!events_.empty() && events_.front().kind == FakeEvent::qbuf_enodev) {
          events_.pop_front();
          gone_ = true;
          return fail(ENODEV);
        }
        if (b->index >= buffers_.size()) return fail(EINVAL);
        queued_.push_back(b->index);
        return 0;
      }
      case VIDIOC_DQBUF: return dqbuf(*static_cast<v4l2_buffer*>(arg));
      case VIDIOC_STREAMON:
        calls.push_back("STREAMON");
        streaming = true;
        return 0;
      case VIDIOC_STREAMOFF:
        calls.push_back("STREAMOFF");
        streaming = false;
        return 0;
      default: return fail(ENOTTY);
    }
  }

 private:
  static constexpr std::size_t kPage = 1 << 22;  // fake mmap offsets: one "page" per buffer

  static int fail(int err) {
    errno = err;
    return -1;
  }
  const FakeFormat* find(std::uint32_t fourcc) const {
    for (const FakeFormat& f : open_node_->formats)
      if (f.fourcc == fourcc) return &f;
    return nullptr;
  }
  int dqbuf(v4l2_buffer& b) {
    ++dqbuf_calls;
    if (!streaming) return fail(EINVAL);
    if (spurious_wakeups || events_.empty()) return fail(EAGAIN);
    FakeEvent& e = events_.front();
    switch (e.kind) {
      case FakeEvent::dq_eagain: events_.pop_front(); return fail(EAGAIN);
      case FakeEvent::dq_enodev:
        events_.pop_front();
        gone_ = true;
        return fail(ENODEV);
      case FakeEvent::dq_eio_gone:
        events_.pop_front();
        gone_ = true;
        return fail(EIO);
      case FakeEvent::frame: break;
      default: return fail(EAGAIN);
    }
    if (queued_.empty()) return fail(EAGAIN);
    const std::uint32_t index = queued_.front();
    queued_.pop_front();
    std::vector<std::uint8_t>& buf = buffers_[index];
    std::memcpy(buf.data(), e.bytes.data(), std::min(buf.size(), e.bytes.size()));
    b.index = index;
    b.bytesused =
        static_cast<std::uint32_t>(e.bytesused >= 0 ? e.bytesused : static_cast<std::int64_t>(e.bytes.size()));
    b.flags = e.flags;
    b.sequence = e.sequence;
    b.timestamp.tv_sec = e.timestamp_us / 1000000;
    b.timestamp.tv_usec = e.timestamp_us % 1000000;
    events_.pop_front();
    return 0;
  }

  std::map<std::string, Node> nodes_;
  Node* open_node_ = nullptr;
  std::deque<FakeEvent> events_;
  std::vector<std::vector<std::uint8_t>> buffers_;
  std::deque<std::uint32_t> queued_;
  bool gone_ = false;
  int next_fd_ = 100;
};

}  // namespace sf::hal::v4l2::testing
