#include "hal/replay/depth_sensor_replay.hpp"

#include <cmath>
#include <filesystem>
#include <system_error>

#include "base/quote.hpp"
#include "hal/sensor_errors.hpp"

namespace sf::hal::replay {

namespace {
std::string mode_text(int width, int height) { return std::to_string(width) + "x" + std::to_string(height); }
}  // namespace

ReplayDepthSensor::ReplayDepthSensor(const char* scheme, double raw_per_metre, bool max_means_none)
    : scheme_(scheme), raw_per_metre_(raw_per_metre), max_means_none_(max_means_none) {}

Status ReplayDepthSensor::begin_open(std::string_view uri, std::string& dir) {
  if (started_) return {StatusCode::invalid_argument, std::string(scheme_) + ": open() while started; stop() first"};
  close();
  const std::string prefix = std::string(scheme_) + ":";
  if (uri.substr(0, prefix.size()) != prefix) {
    return {StatusCode::invalid_argument,
            "URI " + quote_text(uri) + " is not a " + prefix + " URI (expected " + prefix + "DIR)"};
  }
  dir = std::string(uri.substr(prefix.size()));
  if (dir.empty()) return {StatusCode::invalid_argument, "URI " + quote_text(uri) + " names no directory"};
  if (!std::isfinite(raw_per_metre_) || raw_per_metre_ <= 0) {
    return {StatusCode::invalid_argument, std::string(scheme_) +
                                              ": depth scale (raw units per metre) must be positive, got " +
                                              std::to_string(raw_per_metre_)};
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    return {StatusCode::not_found, escape_text(dir) + ": no such directory"};
  }
  return Status::ok();
}

void ReplayDepthSensor::close() {
  open_ = false;
  started_ = false;
  next_ = 0;
  mode_ = {};
  intrinsics_ = {};
  intrinsics_source_.clear();
  frames_.clear();
}

Status ReplayDepthSensor::finish_open(std::vector<ReplayFrame> frames, const pipe::Intrinsics& camera,
                                      std::string intrinsics_source) {
  if (frames.empty()) return {StatusCode::not_found, std::string(scheme_) + ": no frames"};
  PngHeader header;
  if (Status s = decoder_.read_header(frames.front().path.c_str(), header); !s) return s;

  mode_ = {header.width, header.height, kFps};
  intrinsics_ = camera;
  intrinsics_.width = header.width;
  intrinsics_.height = header.height;
  intrinsics_source_ = std::move(intrinsics_source);
  frames_ = std::move(frames);
  scratch_raw_.allocate(header.width, header.height);
  decoder_.reserve_rows(header.height);
  build_lut();
  open_ = true;
  return Status::ok();
}

void ReplayDepthSensor::build_lut() {
  mm_from_raw_.assign(65536, 0);
  const double mm_per_raw = 1000.0 / raw_per_metre_;
  for (std::size_t raw = 1; raw < mm_from_raw_.size(); ++raw) {
    const double mm = std::floor(static_cast<double>(raw) * mm_per_raw + 0.5);
    // A depth past 65535 mm cannot be stored; it becomes "no measurement" rather than a
    // clamped, wrong distance. Below 0.5 mm rounds to 0, which also reads as no measurement.
    mm_from_raw_[raw] = mm > 65535.0 ? 0 : static_cast<std::uint16_t>(mm);
  }
  if (max_means_none_) mm_from_raw_[65535] = 0;
}

Status ReplayDepthSensor::enumerate(std::vector<SensorInfo>& out) {
  out.clear();
  return Status::ok();
}

Status ReplayDepthSensor::list_modes(std::vector<DepthMode>& out) const {
  out.clear();
  if (!open_) return {StatusCode::not_started, std::string(scheme_) + ": list_modes() before open()"};
  out.push_back(mode_);
  return Status::ok();
}

Status ReplayDepthSensor::select_mode(const DepthMode& mode) {
  if (!open_) return {StatusCode::not_started, std::string(scheme_) + ": select_mode() before open()"};
  const DepthMode offered[] = {mode_};
  return mode_not_available(std::string(scheme_) + ": this replay", mode, offered);
}

Status ReplayDepthSensor::start() {
  if (!open_) return {StatusCode::not_started, std::string(scheme_) + ": start() before open()"};
  started_ = true;
  next_ = 0;
  return Status::ok();
}

Status ReplayDepthSensor::stop() {
  started_ = false;
  return Status::ok();
}

Status ReplayDepthSensor::seek(std::uint64_t index) {
  if (!open_) return {StatusCode::not_started, std::string(scheme_) + ": seek() before open()"};
  if (index > frames_.size()) {
    return {StatusCode::invalid_argument, std::string(scheme_) + ": seek to frame " + std::to_string(index) +
                                              " past the last (" + std::to_string(frames_.size()) + " frames)"};
  }
  next_ = index;
  return Status::ok();
}

Status ReplayDepthSensor::read(DepthFrame& slot) {
  if (!started_) return {StatusCode::not_started, std::string(scheme_) + ": read() before start()"};
  if (slot.depth_mm.width() != mode_.width || slot.depth_mm.height() != mode_.height) {
    return {StatusCode::invalid_argument, std::string(scheme_) + ": slot is " +
                                              mode_text(slot.depth_mm.width(), slot.depth_mm.height()) + ", mode is " +
                                              mode_text(mode_.width, mode_.height) + " (DepthFrame::allocate(mode()))"};
  }
  if (next_ >= frames_.size()) {
    return {StatusCode::end_of_stream,
            std::string(scheme_) + ": end of stream after " + std::to_string(frames_.size()) + " frames"};
  }
  const std::uint64_t index = next_++;  // moves past a bad frame too, so the caller can read on
  const ReplayFrame& frame = frames_[index];
  if (Status s = decoder_.decode(frame.path.c_str(), scratch_raw_.view()); !s) return s;

  // Only now is the slot written: a failed decode above left it as it was.
  const std::uint16_t* raw = scratch_raw_.data();
  std::uint16_t* mm = slot.depth_mm.data();
  const std::uint16_t* lut = mm_from_raw_.data();
  const std::size_t n = scratch_raw_.size();
  for (std::size_t i = 0; i < n; ++i) mm[i] = lut[raw[i]];
  slot.timestamp_s = frame.timestamp_s;
  slot.index = index;
  slot.has_ground_truth = frame.has_ground_truth;
  slot.T_world_from_cam_truth = frame.has_ground_truth ? frame.T_world_from_cam_truth : pipe::Pose::Identity();
  return Status::ok();
}

Status ReplayDepthSensor::intrinsics(pipe::Intrinsics& out) const {
  if (!open_) return {StatusCode::not_started, std::string(scheme_) + ": intrinsics() before open()"};
  out = intrinsics_;
  return Status::ok();
}

}  // namespace sf::hal::replay
