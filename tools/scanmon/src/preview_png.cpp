#include "scanmon/preview_png.hpp"

#include <png.h>

#include <cstdio>

#include "base/atomic_file.hpp"

namespace sf::scanmon {

std::string preview_path(const std::string& dir, long long number) {
  char name[32];
  std::snprintf(name, sizeof(name), "preview-%06lld.png", number);
  return dir + "/" + name;
}

Status write_preview_png(const std::string& path, const scanforge::preview_t& preview) {
  // libpng's simplified API: no setjmp, the image described once.
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(preview.width);
  image.height = static_cast<png_uint_32>(preview.height);
  image.format = PNG_FORMAT_GRAY;
  const auto encode = [&](std::FILE* file) {
    const bool written = png_image_write_to_stdio(&image, file, 0, preview.pixels, 0, nullptr) != 0;
    png_image_free(&image);
    return written && std::fflush(file) == 0;
  };
  std::string error;
  if (!write_file_atomic(path, "preview", encode, error)) return {StatusCode::io_error, error};
  return Status::ok();
}

}  // namespace sf::scanmon
