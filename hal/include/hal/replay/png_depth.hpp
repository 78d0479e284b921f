#pragma once
// Decodes 16-bit greyscale PNG depth images with libpng, for the file-replay sources.
// The decoder is built once (at a source's open()) and then decodes frame after frame with no
// heap allocation: file reads go through a fixed buffer, and libpng's own allocations
// (png_struct, zlib state, row buffers) come from a fixed arena reset before every file.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "base/status.hpp"
#include "pipeline/types/image.hpp"

namespace sf::hal::replay {

struct PngHeader {
  int width = 0;
  int height = 0;
  int bit_depth = 0;
  int color_type = 0;  // libpng's PNG_COLOR_TYPE_*
  bool interlaced = false;
};

// "16-bit grey", "8-bit RGB", ...: how error messages name a PNG's pixel format.
std::string png_format_name(int bit_depth, int color_type);

class PngDepthDecoder {
 public:
  static constexpr std::size_t kArenaBytes = 256 * 1024;  // ~55 KiB used for a 640x480 frame
  static constexpr std::size_t kReadBufferBytes = 64 * 1024;
  static constexpr int kMaxSide = 16384;  // larger headers are refused before anything is sized

  PngDepthDecoder();
  ~PngDepthDecoder();
  PngDepthDecoder(const PngDepthDecoder&) = delete;
  PngDepthDecoder& operator=(const PngDepthDecoder&) = delete;

  // Sizes the row-pointer table for images up to max_height rows. Call at open(), not per frame.
  void reserve_rows(int max_height);

  // Reads the header only. Returns corrupt_data unless the file is a 16-bit grey PNG, so that
  // a source can refuse a bad first frame at open().
  Status read_header(const char* path, PngHeader& out);

  // Decodes a 16-bit grey PNG of exactly dst.width x dst.height into dst, in host byte order.
  // Errors: not_found (no file), io_error (read refused), corrupt_data (not a PNG, bad CRC,
  // truncated, wrong pixel format, wrong size). On error dst may hold part of the image.
  Status decode(const char* path, pipe::ImageView<std::uint16_t> dst);

  // How many of libpng's allocations did not fit in the arena and went to malloc, since
  // construction. 0 for ordinary depth PNGs; large ancillary chunks can make it grow.
  std::uint64_t heap_fallbacks() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace sf::hal::replay
