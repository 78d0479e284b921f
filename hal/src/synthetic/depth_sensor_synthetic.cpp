#include "hal/synthetic/depth_sensor_synthetic.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <optional>

#include "base/quote.hpp"
#include "hal/sensor_errors.hpp"

namespace sf::hal::synthetic {

namespace {

constexpr std::size_t kMaxFrames = 1000000;
constexpr std::array<std::string_view, 7> kKeys = {"noise", "axial", "quantise", "grazing", "edges", "seed", "frames"};

Status bad(std::string message) { return {StatusCode::invalid_argument, "synthetic: " + std::move(message)}; }

std::string joined(std::span<const std::string_view> items) {
  std::string out;
  for (const std::string_view item : items) out += (out.empty() ? "" : ", ") + std::string(item);
  return out;
}

Status parse_switch(std::string_view key, std::string_view value, std::optional<bool>& out) {
  if (value == "on") {
    out = true;
  } else if (value == "off") {
    out = false;
  } else {
    return bad("bad value " + quote_text(value) + " for '" + std::string(key) + "' (expected on or off)");
  }
  return Status::ok();
}

Status parse_count(std::string_view key, std::string_view value, std::uint64_t lo, std::uint64_t hi,
                   std::uint64_t& out) {
  std::uint64_t parsed = 0;
  const char* end = value.data() + value.size();
  const auto [ptr, ec] = std::from_chars(value.data(), end, parsed);
  if (value.empty() || ec != std::errc{} || ptr != end || parsed < lo || parsed > hi) {
    return bad("bad value " + quote_text(value) + " for '" + std::string(key) + "' (expected an integer in " +
               std::to_string(lo) + ".." + std::to_string(hi) + ")");
  }
  out = parsed;
  return Status::ok();
}

}  // namespace

Status parse_synthetic_uri(std::string_view uri, SyntheticOptions& out) {
  if (!uri.starts_with(kScheme)) return bad("URI " + quote_text(uri) + " does not start with 'synthetic:'");
  const std::string_view rest = uri.substr(kScheme.size());
  const std::size_t question = rest.find('?');
  const std::string_view name = rest.substr(0, question);
  if (name.empty()) {
    return bad("missing scene name in " + quote_text(uri) + " (known: " + joined(SyntheticScene::names()) + ")");
  }
  // No scene name has one, and a scene's own errors quote its name as it is.
  if (std::any_of(name.begin(), name.end(), is_control_byte)) {
    return bad("scene name " + quote_text(name) + " in " + quote_text(uri) + " has a control character");
  }

  SyntheticOptions options;
  options.scene = std::string(name);
  std::optional<bool> all, axial, quantise, grazing, edges;
  std::array<bool, kKeys.size()> seen{};
  std::string_view query = question == std::string_view::npos ? std::string_view{} : rest.substr(question + 1);
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view field = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (amp != std::string_view::npos && query.empty()) {
      return bad("empty query field at the end of " + quote_text(uri));
    }

    const std::size_t eq = field.find('=');
    if (field.empty() || eq == 0 || eq == std::string_view::npos) {
      return bad("query field " + quote_text(field) + " in " + quote_text(uri) + " is not key=value");
    }
    const std::string_view key = field.substr(0, eq);
    const std::string_view value = field.substr(eq + 1);
    std::size_t which = kKeys.size();
    for (std::size_t k = 0; k < kKeys.size(); ++k) {
      if (kKeys[k] == key) which = k;
    }
    if (which == kKeys.size()) {
      return bad("unknown query key " + quote_text(key) + " in " + quote_text(uri) + " (known: " + joined(kKeys) + ")");
    }
    if (seen[which]) return bad("query key " + quote_text(key) + " given twice in " + quote_text(uri));
    seen[which] = true;

    Status s;
    std::uint64_t number = 0;
    switch (which) {
      case 0: s = parse_switch(key, value, all); break;
      case 1: s = parse_switch(key, value, axial); break;
      case 2: s = parse_switch(key, value, quantise); break;
      case 3: s = parse_switch(key, value, grazing); break;
      case 4: s = parse_switch(key, value, edges); break;
      case 5:
        s = parse_count(key, value, 0, 0xFFFFFFFFull, number);
        options.seed = static_cast<std::uint32_t>(number);
        break;
      default:
        s = parse_count(key, value, 1, kMaxFrames, number);
        options.frames = static_cast<std::size_t>(number);
        break;
    }
    if (!s) return s;
  }

  NoiseOptions& noise = options.noise;
  if (all) noise.axial = noise.quantise = noise.grazing_dropout = noise.edge_dropout = *all;
  if (axial) noise.axial = *axial;
  if (quantise) noise.quantise = *quantise;
  if (grazing) noise.grazing_dropout = *grazing;
  if (edges) noise.edge_dropout = *edges;
  out = std::move(options);
  return Status::ok();
}

Status SyntheticDepthSensor::enumerate(std::vector<SensorInfo>& out) {
  out.clear();
  for (const std::string_view name : SyntheticScene::names()) {
    out.push_back({std::string(kScheme) + std::string(name),
                   "Synthetic " + std::string(name) + " scene (Kinect v1 noise model)",
                   {kMode},
                   {}});
  }
  return Status::ok();
}

Status SyntheticDepthSensor::open(std::string_view uri) {
  open_ = false;
  started_ = false;
  SyntheticOptions options;
  if (Status s = parse_synthetic_uri(uri, options); !s) return s;
  SyntheticScene scene;
  if (Status s = SyntheticScene::make(options.scene, scene); !s) return s;
  if (options.frames > 0) scene.set_frame_count(options.frames);

  options_ = std::move(options);
  scene_ = std::move(scene);
  exact_.allocate(kWidth, kHeight);
  rng_.reseed(options_.seed);
  next_frame_ = 0;
  open_ = true;
  return Status::ok();
}

Status SyntheticDepthSensor::list_modes(std::vector<DepthMode>& out) const {
  out.assign(1, kMode);
  return Status::ok();
}

Status SyntheticDepthSensor::select_mode(const DepthMode& mode) {
  const DepthMode offered[] = {kMode};
  return mode_not_available("synthetic:" + options_.scene, mode, offered);
}

Status SyntheticDepthSensor::start() {
  if (!open_) return bad("start() before a successful open()");
  rng_.reseed(options_.seed);
  next_frame_ = 0;
  started_ = true;
  return Status::ok();
}

Status SyntheticDepthSensor::stop() {
  started_ = false;
  return Status::ok();
}

Status SyntheticDepthSensor::read(DepthFrame& slot) {
  if (!started_) return {StatusCode::not_started, "synthetic: read() before start()"};
  if (next_frame_ >= scene_.frame_count()) {
    return {StatusCode::end_of_stream, "synthetic: end of stream"};
  }
  const std::size_t frame = next_frame_;
  const pipe::Pose T_world_from_cam = scene_.T_world_from_cam(frame);
  if (Status s = scene_.render(T_world_from_cam, kinect_intrinsics(), options_.noise, rng_, exact_, slot.depth_mm);
      !s) {
    return s;
  }
  slot.timestamp_s = scene_.timestamp_s(frame);
  slot.index = frame;
  slot.has_ground_truth = true;
  slot.T_world_from_cam_truth = T_world_from_cam;
  ++next_frame_;
  return Status::ok();
}

Status SyntheticDepthSensor::intrinsics(pipe::Intrinsics& out) const {
  out = kinect_intrinsics();
  return Status::ok();
}

}  // namespace sf::hal::synthetic
