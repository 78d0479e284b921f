#include "hal/freenect/fakenect_recorder.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "base/quote.hpp"
#include "hal/freenect/depth_sensor_freenect.hpp"
#include "hal/kinect_disparity.hpp"

namespace sf::hal::freenect {
namespace {

constexpr char kHeader[] = "P5 640 480 65535\n";  // what record.c writes, whatever the data
constexpr std::size_t kHeaderBytes = sizeof kHeader - 1;
constexpr std::size_t kPixels = static_cast<std::size_t>(kWidth) * kHeight;

Status io_failure(const std::string& what, const std::string& path, int error) {
  return {StatusCode::io_error, "cannot write " + what + " " + escape_text(path) + ": " + std::strerror(error)};
}

// Writes all of data to fd; false with errno set on failure.
bool write_all(int fd, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

FakenectRecorder::~FakenectRecorder() {
  // Not closed: the frames stay, INDEX.txt.partial says the dump is incomplete.
  if (index_fd_ >= 0) ::close(index_fd_);
}

Status FakenectRecorder::open(const std::string& path, DepthSensor& source) {
  if (open_) return {StatusCode::invalid_argument, "fakenect dump " + escape_text(path) + ": recorder already open"};
  const DepthMode mode = source.mode();
  if (mode.width != kWidth || mode.height != kHeight)
    return {StatusCode::invalid_argument, "fakenect dump " + escape_text(path) + ": the source delivers " +
                                              to_string(mode) + ", and fakenect replays only 640x480"};
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path))
    return {StatusCode::io_error, "cannot make fakenect dump directory " + escape_text(path) +
                                      (ec ? ": " + ec.message() : ": not a directory")};
  if (fs::exists(fs::path(path) / "INDEX.txt", ec))
    return {StatusCode::invalid_argument,
            "fakenect dump " + escape_text(path) + " already has an INDEX.txt; record into a new directory"};
  dir_ = path;
  const std::string index = dir_ + "/INDEX.txt.partial";
  index_fd_ = ::open(index.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (index_fd_ < 0) return io_failure("fakenect index", index, errno);
  file_.assign(kHeaderBytes + kPixels * 2, 0);
  std::memcpy(file_.data(), kHeader, kHeaderBytes);
  frames_ = 0;
  open_ = true;
  return Status::ok();
}

Status FakenectRecorder::write(const DepthFrame& frame) {
  if (!open_) return {StatusCode::not_started, "fakenect recorder: write() before open()"};
  if (frame.depth_mm.width() != kWidth || frame.depth_mm.height() != kHeight)
    return {StatusCode::invalid_argument,
            "fakenect dump " + escape_text(dir_) + ": frame " + std::to_string(frame.index) + " is not 640x480"};
  if (frames_ == 0) {
    first_time_s_ = frame.timestamp_s;
    time_offset_s_ = frame.timestamp_s <= 0.0 ? 1.0 : 0.0;
    first_ticks_ = frame.device_timestamp_us * 60u;
  }
  const double elapsed_s = frame.timestamp_s - first_time_s_;
  const auto ticks =
      static_cast<std::uint32_t>(first_ticks_ + static_cast<std::uint64_t>(std::llround(elapsed_s * kClockHz)));
  // The frame number after TICKS keeps names unique; fakenect's "%c-%lf-%u-%*s" skips it.
  char name[96];
  std::snprintf(name, sizeof name, "d-%f-%u-%06llu.pgm", frame.timestamp_s + time_offset_s_, ticks,
                static_cast<unsigned long long>(frames_));

  const std::uint16_t* mm = frame.depth_mm.data();
  std::uint8_t* out = file_.data() + kHeaderBytes;
  for (std::size_t i = 0; i < kPixels; ++i) {
    const std::uint16_t d = kinect_disparity_from_depth_mm(mm[i]);
    out[2 * i] = static_cast<std::uint8_t>(d & 0xff);  // little-endian, as fakenect reads it
    out[2 * i + 1] = static_cast<std::uint8_t>(d >> 8);
  }
  char path[4096];
  std::snprintf(path, sizeof path, "%s/%s", dir_.c_str(), name);
  const int fd = ::open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) return io_failure("fakenect frame", path, errno);
  const bool written = write_all(fd, file_.data(), file_.size());
  const int error = errno;
  if (::close(fd) != 0 || !written) return io_failure("fakenect frame", path, written ? errno : error);
  const std::size_t length = std::strlen(name);
  name[length] = '\n';
  if (!write_all(index_fd_, name, length + 1)) return io_failure("fakenect index", dir_ + "/INDEX.txt.partial", errno);
  ++frames_;
  return Status::ok();
}

Status FakenectRecorder::close() {
  if (!open_) return Status::ok();
  open_ = false;
  const std::string partial = dir_ + "/INDEX.txt.partial";
  const std::string index = dir_ + "/INDEX.txt";
  const bool synced = ::fsync(index_fd_) == 0;
  const int error = errno;
  const bool closed = ::close(index_fd_) == 0;
  index_fd_ = -1;
  if (!synced || !closed) return io_failure("fakenect index", partial, synced ? errno : error);
  if (std::rename(partial.c_str(), index.c_str()) != 0) return io_failure("fakenect index", index, errno);
  return Status::ok();
}

}  // namespace sf::hal::freenect
