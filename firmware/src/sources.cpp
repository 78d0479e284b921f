#include "firmware/sources.hpp"

#include <iostream>
#include <string_view>

#include "base/quote.hpp"
#include "firmware/backends.hpp"
#include "hal/replay/depth_sensor_folder.hpp"
#include "hal/replay/depth_sensor_tum.hpp"
#include "hal/sensor_errors.hpp"
#include "hal/sim/depth_sensor_flaky.hpp"
#include "hal/synthetic/depth_sensor_synthetic.hpp"

namespace sf::fw {
namespace {

using MakeSensor = Status (*)(std::unique_ptr<hal::DepthSensor>& out);

std::string_view scheme_of(std::string_view uri) { return uri.substr(0, uri.find(':')); }
bool has_argument(std::string_view uri) { return uri.find(':') != std::string_view::npos; }

// Opens sensor on uri; out takes it only once it is open.
Status open_into(std::unique_ptr<hal::DepthSensor> sensor, const std::string& uri,
                 std::unique_ptr<hal::DepthSensor>& out) {
  if (Status s = sensor->open(uri); !s) return s;
  out = std::move(sensor);
  return Status::ok();
}

// A backend that could not be made (this build left it out), named with the source.
Status not_made(const std::string& uri, const Status& made) {
  return {made.code(), "source " + quote_text(uri) + ": " + made.message()};
}

template <MakeSensor make>
Status open_backend(const std::string& uri, const SourceOptions&, std::unique_ptr<hal::DepthSensor>& out) {
  std::unique_ptr<hal::DepthSensor> sensor;
  if (Status made = make(sensor); !made) return not_made(uri, made);
  return open_into(std::move(sensor), uri, out);
}

template <MakeSensor make>
Status enumerate_backend(std::vector<hal::SensorInfo>& out) {
  std::unique_ptr<hal::DepthSensor> sensor;
  if (Status s = make(sensor); !s) return s;
  return sensor->enumerate(out);
}

Status make_v4l2_default(std::unique_ptr<hal::DepthSensor>& out) { return backends::make_v4l2_sensor(0.0, out); }

Status open_v4l2(const std::string& uri, const SourceOptions& options, std::unique_ptr<hal::DepthSensor>& out) {
  // --depth-scale is the Z16 unit here (raw units per metre: 1000 = 1 mm, 8000 = 1/8 mm); a
  // depth_unit_mm in the URI wins over it.
  const double unit_mm = options.raw_per_metre > 0 ? 1000.0 / options.raw_per_metre : 0.0;
  std::unique_ptr<hal::DepthSensor> sensor;
  if (Status made = backends::make_v4l2_sensor(unit_mm, sensor); !made) return not_made(uri, made);
  return open_into(std::move(sensor), uri, out);
}

Status open_synthetic(const std::string& uri, const SourceOptions&, std::unique_ptr<hal::DepthSensor>& out) {
  // A bare "synthetic" means the default scene.
  return open_into(std::make_unique<hal::synthetic::SyntheticDepthSensor>(), has_argument(uri) ? uri : kDefaultSource,
                   out);
}

Status enumerate_synthetic(std::vector<hal::SensorInfo>& out) {
  hal::synthetic::SyntheticDepthSensor sensor;
  return sensor.enumerate(out);
}

template <class Replay>
Status open_replay(const std::string& uri, const SourceOptions& options, std::unique_ptr<hal::DepthSensor>& out) {
  const double raw_per_metre = options.raw_per_metre > 0 ? options.raw_per_metre : Replay::kDefaultRawPerMetre;
  return open_into(std::make_unique<Replay>(raw_per_metre), uri, out);
}

Status resolve_first_device(const std::string& uri, std::string& resolved);
Status open_first_device(const std::string& uri, const SourceOptions& options, std::unique_ptr<hal::DepthSensor>& out);
bool auto_is_live();
Status usb_of_first_device(const std::string& uri, hal::usb::UsbDeviceInfo& out);
Status open_flaky(const std::string& uri, const SourceOptions& options, std::unique_ptr<hal::DepthSensor>& out);

bool always() { return true; }
// Under fakenect (`fakenect DUMP scanforge ...`) a Kinect is a file replay: lossless.
bool freenect_is_live() { return !backends::fakenect_loaded(); }

// v4l2:/dev/videoN through sysfs, so that a wedged UVC camera can be reset too.
Status usb_of_video_node(const std::string& uri, hal::usb::UsbDeviceInfo& out) {
  return hal::usb::usb_device_for_video_node(uri.substr(uri.find(':') + 1), out);
}

// openni2 and freenect: the first known camera of that backend on the bus, the one they open
// without an explicit device.
Status usb_of_known_camera(const std::string& uri, hal::usb::UsbDeviceInfo& out) {
  const std::string_view backend = find_scheme(uri)->backend;
  std::vector<hal::usb::UsbDeviceInfo> devices;
  if (Status s = backends::enumerate_usb_cameras(devices); !s) return s;
  for (const hal::usb::UsbDeviceInfo& device : devices) {
    if (device.known && device.known->role == hal::usb::Role::camera && backend == device.known->backend) {
      out = device;
      return Status::ok();
    }
  }
  return {StatusCode::not_found, "no " + std::string(backend) + " camera on the USB bus"};
}

constexpr SourceScheme kSchemes[] = {
    {.name = "synthetic",
     .usage = "synthetic[:NAME]",
     .help = "a built-in scene with ground truth (default: synthetic:tabletop)",
     .open = &open_synthetic,
     .enumerate = &enumerate_synthetic},
    {.name = "tum",
     .usage = "tum:DIR",
     .help = "a TUM RGB-D sequence: depth.txt and 16-bit PNGs (5000 per metre)",
     .open = &open_replay<hal::replay::TumDepthSensor>},
    {.name = "folder",
     .usage = "folder:DIR",
     .help = "a 7-Scenes folder: frame-XXXXXX.depth.png in millimetres",
     .open = &open_replay<hal::replay::FolderDepthSensor>},
    {.name = "oni",
     .usage = "oni:FILE",
     .help = "an OpenNI2 recording (.oni)",
     .backend = "openni2",
     .open = &open_backend<backends::make_openni2_sensor>},
    {.name = "openni2",
     .usage = "openni2[:URI]",
     .help = "a PrimeSense, Xtion or Carmine camera through OpenNI2",
     .backend = "openni2",
     .live = &always,
     .open = &open_backend<backends::make_openni2_sensor>,
     .enumerate = &enumerate_backend<backends::make_openni2_sensor>,
     .hardware = true,
     .usb_device = &usb_of_known_camera},
    {.name = "v4l2",
     .usage = "v4l2:/dev/videoN",
     .help = "a UVC depth camera through V4L2 (Z16, Y16, Y10B)",
     .backend = "v4l2",
     .live = &always,
     .open = &open_v4l2,
     .enumerate = &enumerate_backend<make_v4l2_default>,
     .hardware = true,
     .usb_device = &usb_of_video_node},
    {.name = "freenect",
     .usage = "freenect[:INDEX]",
     .help = "a Kinect v1 through libfreenect (or a fakenect dump)",
     .backend = "freenect",
     .live = &freenect_is_live,
     .open = &open_backend<backends::make_freenect_sensor>,
     .enumerate = &enumerate_backend<backends::make_freenect_sensor>,
     .hardware = true,
     .usb_device = &usb_of_known_camera},
    {.name = "auto",
     .usage = "auto",
     .help = "the first camera any hardware scheme finds",
     .live = &auto_is_live,
     .open = &open_first_device,
     .resolve = &resolve_first_device,
     .usb_device = &usb_of_first_device},
    {.name = "flaky",
     .usage = "flaky:OPTIONS@URI",
     .help = "URI behind a simulated cable that unplugs on command (tests)",
     .open = &open_flaky},
};

std::string scheme_list() {
  std::string text;
  for (const SourceScheme& scheme : kSchemes) text += std::string(text.empty() ? "" : ", ") + scheme.usage;
  return text;
}

// "auto": the first device any hardware scheme finds, in the table's order; with none, one line
// naming every scheme tried.
Status resolve_first_device(const std::string& uri, std::string& resolved) {
  if (has_argument(uri))
    return {StatusCode::invalid_argument, "source " + quote_text(uri) + ": auto takes no argument"};
  std::vector<std::string_view> tried;
  for (const SourceScheme& candidate : kSchemes) {
    if (!candidate.hardware || !candidate.enumerate) continue;
    tried.push_back(candidate.name);
    std::vector<hal::SensorInfo> found;
    if (!candidate.enumerate(found) || found.empty()) continue;
    resolved = found.front().uri;
    return Status::ok();
  }
  Status none = hal::no_device_found(tried);
  return {none.code(), none.message() + "; `scanforge devices` lists what is connected"};
}

// "auto": opens the device resolve_source picks.
Status open_first_device(const std::string& uri, const SourceOptions& options, std::unique_ptr<hal::DepthSensor>& out) {
  std::string device;
  if (Status s = resolve_source(uri, device); !s) return s;
  return open_source(device, options, out);
}

// "auto" is a camera: live, unless this process runs under fakenect, whose Kinect is a replay.
bool auto_is_live() { return !backends::fakenect_loaded(); }

Status usb_of_first_device(const std::string& uri, hal::usb::UsbDeviceInfo& out) {
  std::string device;
  if (Status s = resolve_source(uri, device); !s) return s;
  return usb_device_for_source(device, out);
}

// flaky:OPTIONS@INNER (hal/sim/depth_sensor_flaky.hpp): the inner source behind a cable that
// unplugs on command, wrapped as a live sensor is, so that a scan rides over the unplug.
Status open_flaky(const std::string& uri, const SourceOptions& options, std::unique_ptr<hal::DepthSensor>& out) {
  hal::sim::FlakyOptions flaky;
  std::string inner_uri;
  if (Status s = hal::sim::parse_flaky_uri(uri, flaky, inner_uri); !s) return s;
  std::unique_ptr<hal::DepthSensor> inner;
  if (Status s = open_source(inner_uri, options, inner); !s) return s;
  auto device = std::make_unique<hal::sim::FlakyDepthSensor>(std::move(inner));
  if (Status s = device->open(uri); !s) return s;
  out = make_reconnecting(std::move(device), uri);
  return Status::ok();
}

}  // namespace

std::span<const SourceScheme> source_schemes() { return kSchemes; }

const SourceScheme* find_scheme(std::string_view uri) {
  const std::string_view name = scheme_of(uri);
  for (const SourceScheme& scheme : kSchemes)
    if (name == scheme.name) return &scheme;
  return nullptr;
}

std::string source_schemes_help() {
  std::string text;
  for (const SourceScheme& scheme : kSchemes) {
    std::string usage = scheme.usage;
    usage.resize(std::max<std::size_t>(usage.size() + 2, 20), ' ');
    text += "  " + usage + scheme.help + "\n";
  }
  return text;
}

std::unique_ptr<hal::DepthSensor> make_reconnecting(std::unique_ptr<hal::DepthSensor> sensor, const std::string& uri,
                                                    const hal::ReconnectPolicy& policy) {
  auto live = std::make_unique<hal::ReconnectingSensor>(std::move(sensor), uri, policy);
  live->set_listener([](const Status& change) { std::cerr << "scanforge: " << change.message() << "\n"; });
  return live;
}

Status resolve_source(const std::string& uri, std::string& resolved) {
  resolved = uri;
  const SourceScheme* scheme = find_scheme(uri);
  return scheme && scheme->resolve ? scheme->resolve(uri, resolved) : Status::ok();
}

Status open_source(const std::string& uri, const SourceOptions& options, std::unique_ptr<hal::DepthSensor>& out) {
  if (options.raw_per_metre < 0.0)
    return {StatusCode::invalid_argument,
            "--depth-scale must be positive, not " + std::to_string(options.raw_per_metre)};
  const SourceScheme* scheme = find_scheme(uri);
  if (!scheme)
    return {StatusCode::invalid_argument, "source " + quote_text(uri) + ": unknown scheme (use " + scheme_list() + ")"};
  return scheme->open(uri, options, out);
}

Status enumerate_sources(std::vector<hal::SensorInfo>& out) {
  out.clear();
  // A backend that cannot look (OpenNI2 without its drivers, say) hides no other backend's
  // devices: its error is returned only when no backend could list anything.
  Status first_error = Status::ok();
  bool any = false;
  for (const bool hardware : {true, false}) {
    for (const SourceScheme& scheme : kSchemes) {
      if (!scheme.enumerate || scheme.hardware != hardware) continue;
      std::vector<hal::SensorInfo> found;
      if (Status s = scheme.enumerate(found); !s) {
        if (first_error.is_ok()) first_error = s;
        continue;
      }
      any = true;
      out.insert(out.end(), found.begin(), found.end());
    }
  }
  return any ? Status::ok() : first_error;
}

bool is_live_source(const std::string& uri) {
  const SourceScheme* scheme = find_scheme(uri);
  return scheme && scheme->live && scheme->live();
}

Status usb_device_for_source(const std::string& uri, hal::usb::UsbDeviceInfo& out) {
  const SourceScheme* scheme = find_scheme(uri);
  if (!scheme || !scheme->usb_device)
    return {StatusCode::not_found, "source " + quote_text(uri) + " has no USB device"};
  return scheme->usb_device(uri, out);
}

}  // namespace sf::fw
