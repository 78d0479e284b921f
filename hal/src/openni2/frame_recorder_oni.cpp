#include "hal/openni2/frame_recorder_oni.hpp"

#include <OpenNI.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "base/quote.hpp"
#include "hal/openni2/depth_sensor_openni2.hpp"

namespace sf::hal::openni2 {

struct OniFrameRecorder::Impl {
  openni::Recorder recorder;
  std::string path;
  bool open = false;
  bool have_base = false;
  std::uint64_t base_us = 0;  // the first written frame's device time
  std::uint64_t frames = 0;
  DepthFrame first;  // its pixels, to find it in the file (sized at open())
};

OniFrameRecorder::OniFrameRecorder() : impl_(std::make_unique<Impl>()) {}

OniFrameRecorder::~OniFrameRecorder() {
  if (impl_->recorder.isValid()) impl_->recorder.destroy();
}

Status OniFrameRecorder::open(const std::string& path, DepthSensor& source) {
  Impl& d = *impl_;
  auto* sensor = dynamic_cast<OpenNI2DepthSensor*>(&source);
  if (sensor == nullptr || sensor->depth_stream() == nullptr) {
    return {StatusCode::invalid_argument,
            "oni: only an OpenNI2 source (openni2:, oni:) can be recorded as .oni; run other sources under "
            "tools/with-openni2-sim and record openni2, or use --format folder"};
  }
  if (d.recorder.isValid()) d.recorder.destroy();
  d.path = path;
  d.have_base = false;
  d.base_us = 0;
  d.frames = 0;
  d.first.allocate(sensor->mode());
  if (d.recorder.create(path.c_str()) != openni::STATUS_OK)
    return {StatusCode::io_error, "oni: cannot create " + escape_text(path) +
                                      " (OpenNI2: " + escape_text(openni::OpenNI::getExtendedError()) + ")"};
  if (d.recorder.attach(*sensor->depth_stream(), false) != openni::STATUS_OK ||
      d.recorder.start() != openni::STATUS_OK) {
    d.recorder.destroy();
    return {StatusCode::io_error, "oni: cannot record the depth stream to " + escape_text(path)};
  }
  // The recorder's thread takes the start asynchronously; frames raised before it would be
  // lost (close() would notice). The source is not started yet, so waiting costs nothing.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  d.open = true;
  return Status::ok();
}

Status OniFrameRecorder::write(const DepthFrame& frame) {
  Impl& d = *impl_;
  if (!d.open) return {StatusCode::not_started, "oni: write() before open()"};
  // The frames themselves reach the file through the recorder's own attachment to the stream.
  if (!d.have_base) {
    d.base_us = frame.device_timestamp_us;
    if (frame.depth_mm.size() == d.first.depth_mm.size())
      std::copy(frame.depth_mm.data(), frame.depth_mm.data() + frame.depth_mm.size(), d.first.depth_mm.data());
    d.have_base = true;
  }
  ++d.frames;
  return Status::ok();
}

Status OniFrameRecorder::close() {
  Impl& d = *impl_;
  if (!d.open) return {StatusCode::not_started, "oni: close() before open()"};
  d.open = false;
  d.recorder.stop();
  d.recorder.destroy();  // waits for the recorder's thread to write everything out
  const std::string name = escape_text(d.path);

  // The file must hold every frame written. A live camera's recorder may also have caught a
  // frame or two before the first one read: find that first frame, by its pixels, so that its
  // time in the file (relative to the file's first frame) gives the offset to append.
  std::uint64_t offset_us = 0;
  {
    OpenNI2DepthSensor check;
    if (Status s = check.open("oni:" + d.path); !s)
      return {StatusCode::io_error, "oni: the recording does not play back: " + s.message()};
    if (check.stream_length() < d.frames) {
      return {StatusCode::io_error, "oni: " + name + " holds " + std::to_string(check.stream_length()) + " frames, " +
                                        std::to_string(d.frames) + " were written"};
    }
    const std::uint64_t extra = check.stream_length() - d.frames;
    DepthFrame slot;
    slot.allocate(check.mode());
    if (d.frames > 0 && extra > 0 && slot.depth_mm.size() == d.first.depth_mm.size() && check.start()) {
      for (std::uint64_t i = 0; i <= extra; ++i) {
        if (!check.read(slot)) break;
        if (std::equal(slot.depth_mm.data(), slot.depth_mm.data() + slot.depth_mm.size(), d.first.depth_mm.data())) {
          offset_us = slot.device_timestamp_us;  // no time base yet: relative to the file's first frame
          break;
        }
      }
    }
  }
  if (offset_us > d.base_us) offset_us = 0;

  std::FILE* file = std::fopen(d.path.c_str(), "ab");
  if (file == nullptr) return {StatusCode::io_error, "oni: cannot reopen " + name};
  const int written =
      std::fprintf(file, "%s%020llu\n", kOniTimeBasePrefix, static_cast<unsigned long long>(d.base_us - offset_us));
  if (std::fclose(file) != 0 || written != static_cast<int>(kOniTimeBaseBytes))
    return {StatusCode::io_error, "oni: cannot finish " + name + " (disk full?)"};
  return Status::ok();
}

}  // namespace sf::hal::openni2
