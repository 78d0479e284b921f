#pragma once
// The one place that knows the --source schemes: one table entry per scheme (name, how to open
// it, live or file, its devices, its USB device, its help text). open_source, `scanforge
// devices`, `auto`, the capture policy, the wedge watch and --help all read the table.
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hal/depth_sensor.hpp"
#include "hal/reconnecting_sensor.hpp"
#include "hal/usb_cameras.hpp"

namespace sf::fw {

struct SourceOptions {
  double raw_per_metre = 0.0;  // --depth-scale for image-file sources; 0 = the source's default
};

// The default when --source is not given: the built-in synthetic scene.
inline constexpr const char* kDefaultSource = "synthetic:tabletop";

struct SourceScheme {
  const char* name = nullptr;     // "tum": a URI's text before its first ':'
  const char* usage = nullptr;    // "tum:DIR", as --help shows it
  const char* help = nullptr;     // what it reads, one line for --help
  const char* backend = nullptr;  // the optional backend that serves it ("openni2", ...), or nullptr
  // A camera that delivers at its own rate, whether or not we keep up (frames not taken in time
  // are dropped), rather than a file or the synthetic scene, which wait. nullptr: never live.
  bool (*live)() = nullptr;
  // Makes and opens the backend for uri (the whole URI, scheme included).
  Status (*open)(const std::string& uri, const SourceOptions& options,
                 std::unique_ptr<hal::DepthSensor>& out) = nullptr;
  // What `scanforge devices` lists for the scheme; nullptr: nothing (files name themselves).
  Status (*enumerate)(std::vector<hal::SensorInfo>& out) = nullptr;
  // enumerate finds plugged-in devices (auto tries it, hardware is listed first), rather than
  // built-in sources that are always there.
  bool hardware = false;
  // The URI that a URI of this scheme stands for (auto: the device it finds); nullptr: itself.
  Status (*resolve)(const std::string& uri, std::string& resolved) = nullptr;
  // The USB device a source of this scheme streams from, for the wedge watch; nullptr: none.
  Status (*usb_device)(const std::string& uri, hal::usb::UsbDeviceInfo& out) = nullptr;
};

// Every scheme, in --help's order; the hardware ones in the order `auto` tries them.
std::span<const SourceScheme> source_schemes();
// The entry for uri's scheme, or nullptr.
const SourceScheme* find_scheme(std::string_view uri);
// --source's help: one "usage  help" line per scheme.
std::string source_schemes_help();

// The URI a source opens: the device "auto" finds (one line naming every scheme tried when it
// finds none), and any other URI as it is. Liveness, reconnection and the USB device follow
// the resolved URI, so that a replugged camera is reopened as the same camera.
Status resolve_source(const std::string& uri, std::string& resolved);

// Makes and opens the backend for uri ("synthetic:NAME", "tum:DIR", "folder:DIR", ...). An
// unknown scheme is one line naming every scheme. "auto" opens the first device that a hardware
// scheme finds.
Status open_source(const std::string& uri, const SourceOptions& options, std::unique_ptr<hal::DepthSensor>& out);

// Whether the URI names a live sensor (SourceScheme::live).
bool is_live_source(const std::string& uri);

// Wraps an opened live sensor in hal::ReconnectingSensor: an unplugged device is reopened when
// it comes back, corrupt frames are dropped and counted, and each change is one line on stderr.
// The default gives up after 30 s, so that a `scan` whose camera never returns still ends
// (with partial outputs); the appliance passes give_up_after_ms = 0 and shows the wait instead.
inline constexpr hal::ReconnectPolicy kScanReconnectPolicy{100, 2000, 30000};
// scan --skip-bad-frames on a replay: the same, and each dropped frame is one line on stderr,
// naming the file (a replay's frame can be found and fixed; a live one is gone).
inline constexpr hal::ReconnectPolicy kSkipBadFramesPolicy{100, 2000, 30000, true};
std::unique_ptr<hal::DepthSensor> make_reconnecting(std::unique_ptr<hal::DepthSensor> sensor, const std::string& uri,
                                                    const hal::ReconnectPolicy& policy = kScanReconnectPolicy);

// Every scheme's devices or streams, hardware first.
Status enumerate_sources(std::vector<hal::SensorInfo>& out);

// The USB device a live source streams from, for CaptureOptions::wedge (SourceScheme::usb_device).
// not_found for other sources and when there is none (a simulated device, nothing plugged in,
// or no USB access).
Status usb_device_for_source(const std::string& uri, hal::usb::UsbDeviceInfo& out);

}  // namespace sf::fw
