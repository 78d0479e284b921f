#pragma once
// `scanforge record --format fakenect`: a dump that libfreenect 0.5.3's fakenect replays
// (`fakenect DIR CMD ...` runs CMD with fakenect's libfreenect, reading DIR).
//
// The format, as fakenect/record.c writes it and fakenect.c reads it:
//  - DIR/INDEX.txt: one file name per line, in playback order;
//  - d-TIME-TICKS.pgm per depth frame: the header line "P5 640 480 65535\n", then 640x480
//    little-endian uint16 raw 11-bit disparities (2047 = no measurement; not big-endian as
//    real PGM, since record.c fwrite()s the host's buffer and fakenect memcpy()s it back);
//  - TIME (%f) is the recording's wall clock in seconds: fakenect sleeps between two lines for
//    the difference of their TIMEs, less its own time since the last line, so spacing is kept;
//  - TICKS (%u) is the 32-bit device timestamp (60 MHz) handed to the depth callback.
// Colour (r-...ppm) and accelerometer (a-...dump) lines are optional and not written.
//
// Millimetres become disparity through hal/kinect_disparity.hpp's model, the inverse of the
// table the freenect backend reads them back with: a depth comes back as the nearest depth the
// Kinect can report (within half a disparity step), and depths the model cannot express
// (nearer than 300 mm, farther than 10 m) as no measurement.
//
// TIME is the frame's timestamp_s (plus 1 s when the stream starts at 0, as folder and
// synthetic sources do: fakenect treats a time of 0 as "no previous frame"). TICKS counts
// 60 MHz ticks from the first frame's device timestamp (0 without one), wrapping as the
// Kinect's does. INDEX.txt is written by close(), so a dump is replayable only once complete.
#include <cstdint>
#include <string>
#include <vector>

#include "hal/frame_recorder.hpp"

namespace sf::hal::freenect {

class FakenectRecorder final : public FrameRecorder {
 public:
  FakenectRecorder() = default;
  ~FakenectRecorder() override;

  // path: a directory, made if missing; refused when it already holds an INDEX.txt. The
  // source must deliver 640x480 (fakenect's only depth size).
  Status open(const std::string& path, DepthSensor& source) override;
  Status write(const DepthFrame& frame) override;
  Status close() override;

  std::uint64_t frames_written() const { return frames_; }

 private:
  std::string dir_;
  int index_fd_ = -1;               // INDEX.txt.partial until close()
  std::vector<std::uint8_t> file_;  // one .pgm, header and pixels, sized at open()
  std::uint64_t frames_ = 0;
  double first_time_s_ = 0.0;
  double time_offset_s_ = 0.0;
  std::uint64_t first_ticks_ = 0;
  bool open_ = false;
};

}  // namespace sf::hal::freenect
