#include "hal/sim/buttons_sim.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "base/quote.hpp"

namespace sf::hal::sim {
namespace {

constexpr std::size_t kMaxScriptBytes = 1 << 20;
constexpr std::size_t kPendingSteps = 1024;  // a stream's steps not yet due, reserved once

Status io_error(const std::string& what, std::string_view name) {
  return {StatusCode::io_error, "buttons: cannot " + what + " " + quote_text(name) + ": " + std::strerror(errno)};
}

}  // namespace

ButtonsSim::ButtonsSim(ButtonTiming timing, Clock& clock) : clock_(clock), logic_(timing) {}

ButtonsSim::~ButtonsSim() { close_stream(); }

void ButtonsSim::close_stream() {
  if (fd_ >= 0 && own_fd_) ::close(fd_);
  fd_ = -1;
  own_fd_ = false;
}

void ButtonsSim::reset(std::string_view name) {
  close_stream();
  logic_ = ButtonLogic(logic_.timing());
  name_ = std::string(name);
  start_ms_ = clock_.now_ms();
  steps_.clear();
  next_step_ = 0;
  stream_ended_ = false;
  line_no_ = 0;
  last_at_ms_ = 0;
  line_size_ = 0;
  open_ = false;
}

Status ButtonsSim::open(const std::string& path) {
  if (Status s = validate(logic_.timing()); !s) return s;
  if (path == "-") return open_stream(STDIN_FILENO, "stdin", false);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    return {errno == ENOENT ? StatusCode::not_found : StatusCode::io_error,
            "buttons: cannot open script " + quote_text(path) + ": " + std::strerror(errno)};
  }
  if (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)) {
    // Read and write: the FIFO then never reads as ended while no writer has it open, so
    // writers may come and go.
    const int fd = ::open(path.c_str(), (S_ISFIFO(st.st_mode) ? O_RDWR : O_RDONLY) | O_CLOEXEC);
    if (fd < 0) return io_error("open", path);
    return open_stream(fd, path, true);
  }
  if (S_ISDIR(st.st_mode))
    return {StatusCode::invalid_argument, "buttons: script " + quote_text(path) + " is a directory"};
  if (static_cast<std::size_t>(st.st_size) > kMaxScriptBytes)
    return {StatusCode::invalid_argument, "buttons: script " + quote_text(path) + " is larger than 1 MiB"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return io_error("open script", path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return io_error("read script", path);
  return open_text(text, path);
}

Status ButtonsSim::open_text(std::string_view text, std::string_view name) {
  if (Status s = validate(logic_.timing()); !s) return s;
  std::vector<ScriptStep> steps;
  if (Status s = parse_button_script(text, name, steps); !s) return s;
  reset(name);
  steps_ = std::move(steps);
  open_ = true;
  return Status::ok();
}

Status ButtonsSim::open_stream(int fd, std::string_view name, bool own_fd) {
  if (Status s = validate(logic_.timing()); !s) {
    if (own_fd) ::close(fd);
    return s;
  }
  reset(name);
  fd_ = fd;
  own_fd_ = own_fd;
  steps_.reserve(kPendingSteps);
  open_ = true;
  return Status::ok();
}

Status ButtonsSim::feed_line(std::string_view line, std::int64_t now_ms) {
  ++line_no_;
  ScriptStep step;
  bool has_step = false;
  if (Status s = parse_script_line(line, name_, line_no_, step, has_step); !s) return s;
  if (!has_step) return Status::ok();
  step.at_ms = std::max({step.at_ms, now_ms - start_ms_, last_at_ms_});
  last_at_ms_ = step.at_ms;
  if (next_step_ == steps_.size()) {
    steps_.clear();  // keeps its capacity
    next_step_ = 0;
  }
  steps_.push_back(step);
  return Status::ok();
}

Status ButtonsSim::pump_stream(std::int64_t now_ms, int wait_ms) {
  // poll() before each read rather than O_NONBLOCK, which would change stdin for everyone.
  for (int wait = wait_ms; !stream_ended_; wait = 0) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, wait);
    if (ready < 0) {
      if (errno == EINTR) return Status::ok();
      return io_error("wait for", name_);
    }
    if (ready == 0) return Status::ok();
    char buffer[256];
    const ssize_t n = ::read(fd_, buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      return io_error("read", name_);
    }
    if (n == 0) {
      stream_ended_ = true;
      if (line_size_ > 0) {  // a last line without its newline
        const std::size_t size = line_size_;
        line_size_ = 0;
        return feed_line(std::string_view(line_.data(), size), now_ms);
      }
      return Status::ok();
    }
    for (ssize_t i = 0; i < n; ++i) {
      const char c = buffer[i];
      if (c != '\n') {
        if (line_size_ < line_.size()) line_[line_size_++] = c;
        continue;
      }
      const std::size_t size = line_size_;
      line_size_ = 0;
      if (Status s = feed_line(std::string_view(line_.data(), size), now_ms); !s) return s;
    }
  }
  return Status::ok();
}

Status ButtonsSim::poll(ButtonEvent& out, int timeout_ms) {
  if (!open_) return {StatusCode::not_started, "not opened"};
  const std::int64_t deadline = timeout_ms < 0 ? ButtonLogic::kNever : clock_.now_ms() + timeout_ms;
  for (;;) {
    const std::int64_t now = clock_.now_ms();
    if (fd_ >= 0) {
      if (Status s = pump_stream(now, 0); !s) return s;
    }
    while (next_step_ < steps_.size() && start_ms_ + steps_[next_step_].at_ms <= now) {
      const ScriptStep& step = steps_[next_step_++];
      logic_.raw(step.button, step.down, start_ms_ + step.at_ms);
    }
    logic_.advance(now);
    if (logic_.pop(out)) return Status::ok();

    std::int64_t next = logic_.next_deadline_ms();
    if (next_step_ < steps_.size()) next = std::min(next, start_ms_ + steps_[next_step_].at_ms);
    const bool source_done = fd_ >= 0 ? stream_ended_ : true;
    // Short messages: they fit std::string's inline buffer, so polling stays allocation-free.
    if (source_done && next == ButtonLogic::kNever) return {StatusCode::end_of_stream, "script ended"};
    if (now >= deadline) return {StatusCode::timeout, "no event"};
    next = std::min(next, deadline);
    if (fd_ >= 0 && !stream_ended_) {
      const std::int64_t wait = next == ButtonLogic::kNever ? -1 : std::min<std::int64_t>(next - now, 1 << 30);
      if (Status s = pump_stream(now, static_cast<int>(wait)); !s) return s;
    } else {
      clock_.sleep_until_ms(next);
    }
  }
}

}  // namespace sf::hal::sim
