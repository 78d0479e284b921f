#include "hal/sim/depth_sensor_flaky.hpp"

#include <charconv>

#include "base/quote.hpp"

namespace sf::hal::sim {
namespace {

Status bad(std::string message) { return {StatusCode::invalid_argument, "flaky: " + std::move(message)}; }

Status parse_number(std::string_view key, std::string_view value, std::uint64_t hi, std::uint64_t& out) {
  std::uint64_t parsed = 0;
  const char* end = value.data() + value.size();
  const auto [ptr, ec] = std::from_chars(value.data(), end, parsed);
  if (value.empty() || ec != std::errc{} || ptr != end || parsed > hi)
    return bad("bad value " + quote_text(value) + " for '" + std::string(key) + "' (expected an integer in 0.." +
               std::to_string(hi) + ")");
  out = parsed;
  return Status::ok();
}

}  // namespace

Status parse_flaky_uri(std::string_view uri, FlakyOptions& options, std::string& inner_uri) {
  if (!uri.starts_with(kFlakyScheme)) return bad("URI " + quote_text(uri) + " does not start with 'flaky:'");
  const std::string_view rest = uri.substr(kFlakyScheme.size());
  const std::size_t at = rest.find('@');
  if (at == std::string_view::npos)
    return bad("URI " + quote_text(uri) + " has no '@INNER_URI' (e.g. flaky:disconnect_at=20@synthetic:tabletop)");
  const std::string_view inner = rest.substr(at + 1);
  if (inner.empty()) return bad("URI " + quote_text(uri) + " has an empty inner URI after '@'");
  if (inner.starts_with(kFlakyScheme)) return bad("inner URI " + quote_text(inner) + " is flaky: itself");

  FlakyOptions parsed;
  std::string_view query = rest.substr(0, at);
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view field = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (amp != std::string_view::npos && query.empty()) return bad("empty field at the end of " + quote_text(uri));
    const std::size_t eq = field.find('=');
    if (eq == std::string_view::npos || eq == 0) return bad("field " + quote_text(field) + " is not key=value");
    const std::string_view key = field.substr(0, eq);
    const std::string_view value = field.substr(eq + 1);
    std::uint64_t number = 0;
    if (key == "disconnect_at" || key == "corrupt_at") {
      auto& slot = key == "disconnect_at" ? parsed.disconnect_at : parsed.corrupt_at;
      if (slot) return bad("key " + quote_text(key) + " given twice");
      if (Status s = parse_number(key, value, 1000000, number); !s) return s;
      slot = number;
    } else if (key == "return_after_ms") {
      if (parsed.return_after_ms) return bad("key 'return_after_ms' given twice");
      if (Status s = parse_number(key, value, 600000, number); !s) return s;
      parsed.return_after_ms = static_cast<std::int64_t>(number);
    } else {
      return bad("unknown key " + quote_text(key) + " (known: disconnect_at, return_after_ms, corrupt_at)");
    }
  }
  options = parsed;
  inner_uri = std::string(inner);
  return Status::ok();
}

FlakyDepthSensor::FlakyDepthSensor(std::unique_ptr<DepthSensor> inner, Clock& clock)
    : inner_(std::move(inner)), clock_(clock) {}

void FlakyDepthSensor::unplug() {
  plugged_ = false;
  session_ = false;
  unplugged_at_ms_ = clock_.now_ms();
}

void FlakyDepthSensor::update_plug() {
  if (!plugged_ && options_.return_after_ms && clock_.now_ms() >= unplugged_at_ms_ + *options_.return_after_ms)
    plugged_ = true;
}

Status FlakyDepthSensor::enumerate(std::vector<SensorInfo>& out) {
  out.clear();
  update_plug();
  if (!plugged_) return Status::ok();
  std::vector<DepthMode> modes;
  if (Status s = inner_->list_modes(modes); !s) return s;
  out.push_back({uri_, "Flaky test device (unplugs on command)", modes, {}});
  return Status::ok();
}

Status FlakyDepthSensor::open(std::string_view uri) {
  update_plug();
  if (!plugged_) return {StatusCode::not_found, "flaky: no device (unplugged)"};
  if (uri_.empty()) {
    FlakyOptions options;
    std::string inner_uri;
    if (Status s = parse_flaky_uri(uri, options, inner_uri); !s) return s;
    options_ = options;
    uri_ = std::string(uri);
  } else if (uri != uri_) {
    return bad("reopened as " + quote_text(uri) + ", opened as " + quote_text(uri_));
  }
  session_ = true;
  return Status::ok();
}

Status FlakyDepthSensor::select_mode(const DepthMode& mode) {
  update_plug();
  if (!session_) return {StatusCode::disconnected, "flaky: device unplugged"};
  return inner_->select_mode(mode);
}

Status FlakyDepthSensor::start() {
  update_plug();
  if (!session_) return {StatusCode::disconnected, "flaky: device unplugged"};
  // The inner stream starts once: a replugged camera goes on from the present, not from frame 0.
  if (!inner_started_) {
    if (Status s = inner_->start(); !s) return s;
    inner_started_ = true;
  }
  started_ = true;
  return Status::ok();
}

Status FlakyDepthSensor::stop() {
  started_ = false;
  return Status::ok();
}

Status FlakyDepthSensor::read(DepthFrame& slot) {
  update_plug();
  if (!session_) return {StatusCode::disconnected, "flaky: device unplugged"};
  if (!started_) return {StatusCode::not_started, "flaky: read() before start()"};
  if (options_.disconnect_at && !disconnect_done_ && delivered_ == *options_.disconnect_at) {
    disconnect_done_ = true;
    unplug();
    return {StatusCode::disconnected, "flaky: device unplugged at frame " + std::to_string(delivered_)};
  }
  Status s = inner_->read(slot);
  if (!s) return s;
  if (options_.corrupt_at && !corrupt_done_ && delivered_ == *options_.corrupt_at) {
    corrupt_done_ = true;
    ++delivered_;  // the device sent it; it just arrived short
    const std::size_t bytes = static_cast<std::size_t>(slot.depth_mm.width()) * slot.depth_mm.height() * 2;
    return {StatusCode::corrupt_data, "flaky: short frame " + std::to_string(slot.index) + " (" +
                                          std::to_string(bytes / 2) + " of " + std::to_string(bytes) + " bytes)"};
  }
  ++delivered_;
  return Status::ok();
}

}  // namespace sf::hal::sim
