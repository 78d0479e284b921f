// Fuzzes the TUM depth.txt reader through sf::hal::replay::TumDepthSensor::open on a scratch
// directory that holds the fuzz bytes as depth.txt and one valid 4x3 depth PNG, "d.png".
// Invariants: a success lists one frame per non-comment line, at finite, strictly increasing
// timestamps, each an existing file; the mode is the first PNG's size; one read() then works or
// fails as corrupt_data. A failure is not_found or corrupt_data, in one line.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "fuzz_common.hpp"
#include "hal/replay/depth_sensor_tum.hpp"

namespace {

using namespace sf;
using namespace sf::hal;

// tests/fuzz/corpus/png_depth/valid_4x3_grey16.png (make_png_seeds.py --c-array).
constexpr std::uint8_t kPng4x3[] = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52, 0x00, 0x00, 0x00,
    0x04, 0x00, 0x00, 0x00, 0x03, 0x10, 0x00, 0x00, 0x00, 0x00, 0xc1, 0x0f, 0x2d, 0x59, 0x00, 0x00, 0x00, 0x23, 0x49,
    0x44, 0x41, 0x54, 0x78, 0xda, 0x63, 0x60, 0x7e, 0xc1, 0xc2, 0xcb, 0x62, 0xc4, 0x12, 0xce, 0xc0, 0x2a, 0xcf, 0xea,
    0xc2, 0x9a, 0xc9, 0xda, 0xc7, 0xc0, 0x16, 0xc6, 0x56, 0xcd, 0xb6, 0x80, 0xed, 0x28, 0x00, 0x3c, 0xe9, 0x05, 0x4a,
    0xbb, 0x95, 0x83, 0x22, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};

std::size_t content_lines(std::string_view text) {
  std::size_t count = 0;
  while (!text.empty()) {
    const std::size_t newline = text.find('\n');
    const std::string_view line = text.substr(0, newline);
    const std::size_t first = line.find_first_not_of(" \t\r\v\f");
    if (first != std::string_view::npos && line[first] != '#') ++count;
    if (newline == std::string_view::npos) break;
    text.remove_prefix(newline + 1);
  }
  return count;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace fs = std::filesystem;
  const sf::fuzz::ScratchDir& scratch = sf::fuzz::ScratchDir::get();
  static const bool png_written = (scratch.write("d.png", kPng4x3, sizeof kPng4x3), true);
  (void)png_written;
  scratch.write("depth.txt", data, size);

  replay::TumDepthSensor sensor;
  const Status s = sensor.open("tum:" + scratch.path().string());
  if (!s) {
    sf::fuzz::check(s.code() == StatusCode::corrupt_data || s.code() == StatusCode::not_found,
                    "depth.txt error is neither corrupt_data nor not_found", s.message());
    sf::fuzz::check_one_line(s.message(), "depth.txt error is not one line");
    sf::fuzz::check(!sensor.is_open(), "a failed open() left the source open");
    return 0;
  }

  const auto& frames = sensor.frames();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  sf::fuzz::check(!frames.empty(), "open() succeeded with no frames");
  sf::fuzz::check(frames.size() == content_lines(text), "frame count differs from depth.txt's line count");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    sf::fuzz::check(std::isfinite(frames[i].timestamp_s), "frame timestamp is not finite");
    if (i > 0) {
      sf::fuzz::check(frames[i - 1].timestamp_s < frames[i].timestamp_s, "frame timestamps do not increase");
    }
    std::error_code ec;
    sf::fuzz::check(fs::is_regular_file(frames[i].path, ec), "a listed frame is not a file", frames[i].path);
    sf::fuzz::check(!frames[i].has_ground_truth, "ground truth without groundtruth.txt");
  }

  replay::PngDepthDecoder decoder;
  replay::PngHeader header;
  const Status head = decoder.read_header(frames.front().path.c_str(), header);
  sf::fuzz::check(head.is_ok(), "open() accepted a first frame whose header does not read", head.message());
  const DepthMode mode = sensor.mode();
  sf::fuzz::check(mode.width == header.width && mode.height == header.height, "mode is not the first PNG's size");

  DepthFrame slot;
  slot.allocate(mode);
  sf::fuzz::check(sensor.start().is_ok(), "start() after a good open() failed");
  const Status r = sensor.read(slot);
  if (r) {
    sf::fuzz::check(slot.index == 0 && slot.timestamp_s == frames.front().timestamp_s,
                    "first read() is not frame 0 at its timestamp");
  } else {
    sf::fuzz::check(r.code() == StatusCode::corrupt_data, "first read() failed other than corrupt_data", r.message());
    sf::fuzz::check_one_line(r.message(), "read() error is not one line");
  }
  return 0;
}
