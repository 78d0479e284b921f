#include "firmware/record.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string_view>
#include <system_error>

#include "base/atomic_file.hpp"
#include "base/quote.hpp"
#include "firmware/backends.hpp"
#include "firmware/fail.hpp"
#include "firmware/sources.hpp"
#include "hal/replay/folder_recorder.hpp"

namespace sf::fw {
namespace {
namespace fs = std::filesystem;

// Sources that OpenNI2 itself streams (openni2:, oni:): only they can be recorded as .oni.
bool is_openni2_uri(const std::string& uri) {
  const SourceScheme* scheme = find_scheme(uri);
  return scheme && scheme->backend && std::string_view(scheme->backend) == "openni2";
}

// Formats whose recording is one file; the others are directories.
bool is_file_format(const std::string& format) { return format == "oni"; }

// Beside the target, hidden, with the target's extension (OpenNI2 plays only *.oni files).
std::string temporary_path(const std::string& path) {
  const fs::path p(path);
  fs::path out = p;
  std::string name = ".";  // appended: GCC 12 warns falsely (-Wrestrict) on "." + string
  name += p.stem().string() + ".recording-" + std::to_string(::getpid()) + p.extension().string();
  out.replace_filename(name);
  return out.string();
}

// Checked before the source is opened, so that a typo costs no recording.
bool check_output(const std::string& path, const std::string& format, std::string& error) {
  const std::string cannot = "cannot write recording " + quote_text(path) + ": ";
  std::error_code ec;
  const auto status = fs::symlink_status(path, ec);
  if (fs::exists(status)) {
    if (is_file_format(format) && !fs::is_regular_file(status)) {
      error = cannot + (fs::is_directory(status) ? "it is a directory" : "not a regular file");
      return false;
    }
    if (!is_file_format(format) && !(fs::is_directory(status) && fs::is_empty(path, ec))) {
      error = cannot + "it exists (a " + format + " recording is a new or empty directory)";
      return false;
    }
  }
  const fs::path parent = fs::path(path).parent_path();
  const std::string dir = parent.empty() ? "." : parent.string();
  if (::access(dir.c_str(), W_OK) != 0) {
    error = cannot + std::strerror(errno);
    return false;
  }
  return true;
}

}  // namespace

std::string default_record_format(const std::string& uri) { return is_openni2_uri(uri) ? "oni" : "folder"; }

// ---- The format dispatch: one line per --format. ------------------------------------------
Status make_recorder(const std::string& format, std::unique_ptr<hal::FrameRecorder>& out) {
  out.reset();
  Status made = Status::ok();
  if (format == "oni") {
    made = backends::make_oni_recorder(out);
  } else if (format == "folder") {
    out = std::make_unique<hal::replay::FolderFrameRecorder>();
  } else if (format == "fakenect") {
    made = backends::make_fakenect_recorder(out);
  } else {
    return {StatusCode::invalid_argument,
            "record --format " + quote_text(format) + ": unknown format (use oni, fakenect or folder)"};
  }
  if (!made) return {made.code(), "record --format " + format + ": " + made.message()};
  return Status::ok();
}
// ---------------------------------------------------------------------------------------------

int run_record(const RecordOptions& options) {
  const std::string& uri = options.source;
  const std::string format = options.format.empty() ? default_record_format(uri) : options.format;
  std::unique_ptr<hal::FrameRecorder> recorder;
  if (Status s = make_recorder(format, recorder); !s) return fail(s.message());
  if (format == "oni" && !is_openni2_uri(uri)) {
    return fail("record --format oni: source " + quote_text(uri) +
                " is not an OpenNI2 device; record --source openni2 (for tum:, folder: or synthetic: data, under "
                "tools/with-openni2-sim), or use --format folder");
  }
  std::string error;
  if (options.out.empty()) return fail("record: --out is empty");
  if (!check_output(options.out, format, error)) return fail(error);

  std::unique_ptr<hal::DepthSensor> sensor;
  SourceOptions source_options;
  source_options.raw_per_metre = options.depth_scale;
  if (Status s = open_source(uri, source_options, sensor); !s) return fail(s.message());

  const std::string temporary = temporary_path(options.out);
  const auto discard = [&] {
    std::error_code ec;
    fs::remove_all(temporary, ec);
  };
  if (Status s = recorder->open(temporary, *sensor); !s) {
    discard();
    return fail(s.message());
  }
  hal::DepthFrame slot;
  slot.allocate(sensor->mode());
  if (Status s = sensor->start(); !s) {
    (void)recorder->close();
    discard();
    return fail(s.message());
  }
  std::size_t frames = 0;
  bool read_failed = false;
  bool write_failed = false;
  while (options.frames == 0 || frames < options.frames) {
    Status s = sensor->read(slot);
    if (s.code() == StatusCode::end_of_stream) break;
    if (s.code() == StatusCode::disconnected) {
      // What came before is whole: the recording ends where the device went away.
      std::cerr << "scanforge: " << s.message() << "; the recording ends there\n";
      break;
    }
    if (!s) {
      std::cerr << "scanforge: " << s.message() << " (stopping after " << frames << " frames)\n";
      read_failed = true;
      break;
    }
    if (Status w = recorder->write(slot); !w) {
      std::cerr << "scanforge: " << w.message() << "\n";
      write_failed = true;
      break;
    }
    ++frames;
  }
  (void)sensor->stop();
  const Status closed = recorder->close();
  if (write_failed || !closed) {
    discard();
    if (!closed) std::cerr << "scanforge: " << closed.message() << "\n";
    return fail("no recording written to " + quote_text(options.out));
  }
  if (frames == 0) {
    discard();
    return fail("source " + quote_text(uri) + " delivered no frames; nothing recorded");
  }
  const std::string target = read_failed ? partial_path(options.out) : options.out;
  std::error_code ec;
  if (!is_file_format(format) && fs::is_directory(target, ec)) fs::remove(target, ec);  // empty, checked above
  fs::rename(temporary, target, ec);
  if (ec) {
    discard();
    return fail("cannot write recording " + quote_text(target) + ": " + ec.message());
  }
  std::printf("scanforge: recorded %zu frames of %s to %s (%s)%s\n", frames, escape_text(uri).c_str(),
              escape_text(target).c_str(), format.c_str(), read_failed ? ", incomplete" : "");
  return read_failed ? 1 : 0;
}

}  // namespace sf::fw
