#pragma once
// Writes depth images as 16-bit grey PNGs with libpng, values as they are, for the end-to-end
// tests to build or damage datasets.
#include <png.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "pipeline/types/image.hpp"

namespace sf::testing {

inline void write_png16(const std::filesystem::path& path, const pipe::DepthImage& depth) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(depth.width());
  image.height = static_cast<png_uint_32>(depth.height());
  image.format = PNG_FORMAT_LINEAR_Y;  // 16-bit grey, linear: no gamma change to the values
  ASSERT_TRUE(png_image_write_to_file(&image, path.c_str(), 0, depth.data(), 0, nullptr)) << image.message;
}

}  // namespace sf::testing
