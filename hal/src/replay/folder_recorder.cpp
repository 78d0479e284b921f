#include "hal/replay/folder_recorder.hpp"

#include <png.h>

#include <bit>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <vector>

#include "base/quote.hpp"

namespace sf::hal::replay {
namespace fs = std::filesystem;

namespace {

Status io_error(const std::string& path, const char* what, int err) {
  return {StatusCode::io_error,
          escape_text(path) + ": " + what + (err != 0 ? std::string(": ") + std::strerror(err) : "")};
}

void on_png_error(png_structp png, png_const_charp) { png_longjmp(png, 1); }
void on_png_warning(png_structp, png_const_charp) {}

// The libpng part, C style: nothing with a destructor lives across its longjmp.
bool encode(std::FILE* file, const pipe::DepthImage& depth, png_bytep* rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, on_png_error, on_png_warning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, info != nullptr ? &info : nullptr);
    return false;
  }
  png_init_io(png, file);
  // Depth PNGs are written often and read back once: fast compression is the right trade.
  png_set_compression_level(png, 1);
  png_set_IHDR(png, info, static_cast<png_uint_32>(depth.width()), static_cast<png_uint_32>(depth.height()), 16,
               PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if constexpr (std::endian::native == std::endian::little) png_set_swap(png);  // PNG is big-endian
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

Status write_png16(const std::string& path, const pipe::DepthImage& depth) {
  std::vector<png_bytep> rows(static_cast<std::size_t>(depth.height()));
  for (int y = 0; y < depth.height(); ++y)
    rows[static_cast<std::size_t>(y)] =
        reinterpret_cast<png_bytep>(const_cast<std::uint16_t*>(depth.data()) +
                                    static_cast<std::size_t>(y) * static_cast<std::size_t>(depth.width()));
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return io_error(path, "cannot create", errno);
  const bool ok = encode(file, depth, rows.data());
  const int write_err = std::ferror(file) ? errno : 0;
  if (std::fclose(file) != 0 || !ok) return io_error(path, "cannot write PNG (disk full?)", write_err);
  return Status::ok();
}

Status FolderFrameRecorder::open(const std::string& dir, DepthSensor& source) {
  open_ = false;
  frames_ = 0;
  dir_ = dir;
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      return {StatusCode::invalid_argument, escape_text(dir) + ": exists and is not a directory"};
    if (!fs::is_empty(dir, ec)) return {StatusCode::invalid_argument, escape_text(dir) + ": directory is not empty"};
  } else if (!fs::create_directory(dir, ec)) {
    return {StatusCode::io_error, escape_text(dir) + ": cannot create directory: " + ec.message()};
  }
  pipe::Intrinsics K;
  if (Status s = source.intrinsics(K); !s) return s;
  const DepthMode mode = source.mode();
  width_ = mode.width;
  height_ = mode.height;
  const std::string path = (fs::path(dir) / "camera-intrinsics.txt").string();
  std::FILE* file = std::fopen(path.c_str(), "w");
  if (file == nullptr) return io_error(path, "cannot create", errno);
  const int n = std::fprintf(file, "%.9g 0 %.9g\n0 %.9g %.9g\n0 0 1\n", static_cast<double>(K.fx),
                             static_cast<double>(K.cx), static_cast<double>(K.fy), static_cast<double>(K.cy));
  if (std::fclose(file) != 0 || n < 0) return io_error(path, "cannot write", errno);
  open_ = true;
  return Status::ok();
}

Status FolderFrameRecorder::write(const DepthFrame& frame) {
  if (!open_) return {StatusCode::not_started, "folder: write() before open()"};
  if (frame.depth_mm.width() != width_ || frame.depth_mm.height() != height_) {
    return {StatusCode::invalid_argument, "folder: frame " + std::to_string(frames_) + " is " +
                                              std::to_string(frame.depth_mm.width()) + "x" +
                                              std::to_string(frame.depth_mm.height()) + ", the recording is " +
                                              std::to_string(width_) + "x" + std::to_string(height_)};
  }
  const unsigned long long number = frames_;
  std::snprintf(name_, sizeof name_, "frame-%06llu.depth.png", number);
  const std::string base = (fs::path(dir_) / name_).string();
  if (Status s = write_png16(base, frame.depth_mm); !s) return s;
  if (frame.has_ground_truth) {
    std::snprintf(name_, sizeof name_, "frame-%06llu.pose.txt", number);
    const std::string pose_path = (fs::path(dir_) / name_).string();
    std::FILE* file = std::fopen(pose_path.c_str(), "w");
    if (file == nullptr) return io_error(pose_path, "cannot create", errno);
    const Eigen::Matrix4d T = frame.T_world_from_cam_truth.matrix();
    int n = 0;
    for (int r = 0; r < 4 && n >= 0; ++r)
      n = std::fprintf(file, "%.17g %.17g %.17g %.17g\n", T(r, 0), T(r, 1), T(r, 2), T(r, 3));
    if (std::fclose(file) != 0 || n < 0) return io_error(pose_path, "cannot write", errno);
  }
  ++frames_;
  return Status::ok();
}

Status FolderFrameRecorder::close() {
  if (!open_) return {StatusCode::not_started, "folder: close() before open()"};
  open_ = false;
  return Status::ok();
}

}  // namespace sf::hal::replay
