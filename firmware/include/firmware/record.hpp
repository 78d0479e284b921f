#pragma once
// `scanforge record`: writes what a source delivers, so that a session can be reconstructed
// again later with other settings. Formats: oni (openni::Recorder, OpenNI2 sources only),
// fakenect (a libfreenect fakenect dump), folder (the 7-Scenes layout).
#include <cstddef>
#include <memory>
#include <string>

#include "base/status.hpp"
#include "hal/frame_recorder.hpp"

namespace sf::fw {

struct RecordOptions {
  std::string source;        // required
  std::string out;           // required: a file (oni) or a directory (folder, fakenect)
  std::string format;        // empty = default_record_format(source)
  std::size_t frames = 0;    // 0 = until the source ends
  double depth_scale = 0.0;  // raw units per metre for image-file sources; 0 = the source's default
};

// "oni" for openni2 and oni: sources, "folder" for everything else.
std::string default_record_format(const std::string& uri);

// The one place where a --format name becomes a recorder; unknown names are invalid_argument.
Status make_recorder(const std::string& format, std::unique_ptr<hal::FrameRecorder>& out);

// Returns the exit code: 0 when the recording is complete, 1 on any error (one line on
// stderr). The recording is made under a temporary name beside --out and renamed into place
// only once whole; a source that fails part-way leaves what was recorded as NAME.partial.EXT
// (a folder: NAME.partial), and an earlier recording at --out is left alone.
int run_record(const RecordOptions& options);

}  // namespace sf::fw
