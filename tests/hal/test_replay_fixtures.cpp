#include "hal/test_replay_fixtures.hpp"

#include <png.h>
#include <unistd.h>

#include <atomic>
#include <csetjmp>
#include <cstdio>
#include <fstream>
#include <iterator>

namespace sf::hal::replay::testing {

namespace {

std::atomic<int> g_counter{0};

struct WriteJob {
  FILE* fp = nullptr;
  int width = 0;
  int height = 0;
  int bit_depth = 16;
  int color_type = PNG_COLOR_TYPE_GRAY;
  int interlace = PNG_INTERLACE_NONE;
  int compression = 6;
  png_bytep* rows = nullptr;
};

// C style, as libpng's longjmp needs: nothing with a destructor lives across setjmp.
bool run_write(WriteJob* job) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, job->fp);
  png_set_compression_level(png, job->compression);
  png_set_IHDR(png, info, static_cast<png_uint_32>(job->width), static_cast<png_uint_32>(job->height), job->bit_depth,
               job->color_type, job->interlace, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_set_interlace_handling(png);
  png_write_image(png, job->rows);  // bytes already in PNG (big-endian) order
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

struct ReadJob {
  FILE* fp = nullptr;
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  std::uint16_t* out = nullptr;  // sized by the caller after the header pass
  std::size_t capacity = 0;
  bool header_only = false;
  png_bytep* rows = nullptr;
};

bool run_read(ReadJob* job) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_init_io(png, job->fp);
  png_read_info(png, info);
  job->width = png_get_image_width(png, info);
  job->height = png_get_image_height(png, info);
  const bool ok_format = png_get_bit_depth(png, info) == 16 && png_get_color_type(png, info) == PNG_COLOR_TYPE_GRAY;
  if (!ok_format || job->header_only || static_cast<std::size_t>(job->width) * job->height > job->capacity) {
    png_destroy_read_struct(&png, &info, nullptr);
    return ok_format && job->header_only;
  }
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  for (png_uint_32 y = 0; y < job->height; ++y) job->rows[y] = reinterpret_cast<png_bytep>(job->out + y * job->width);
  png_read_image(png, job->rows);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

TempDir::TempDir(std::string_view tag) {
  path_ = fs::temp_directory_path() /
          ("sf_replay_" + std::string(tag) + "_" + std::to_string(::getpid()) + "_" + std::to_string(g_counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

bool write_png(const fs::path& file, int width, int height, const std::vector<std::uint16_t>& values, PngKind kind,
               bool interlaced, int compression) {
  if (values.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) return false;
  WriteJob job;
  job.width = width;
  job.height = height;
  job.interlace = interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE;
  job.compression = compression;
  int channels = 1;
  int bytes_per_sample = 2;
  switch (kind) {
    case PngKind::grey16: break;
    case PngKind::grey8:
      job.bit_depth = 8;
      bytes_per_sample = 1;
      break;
    case PngKind::rgb16:
      job.color_type = PNG_COLOR_TYPE_RGB;
      channels = 3;
      break;
    case PngKind::grey_alpha16:
      job.color_type = PNG_COLOR_TYPE_GRAY_ALPHA;
      channels = 2;
      break;
  }
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels * bytes_per_sample;
  std::vector<png_byte> pixels(row_bytes * static_cast<std::size_t>(height));
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int y = 0; y < height; ++y) {
    png_bytep row = pixels.data() + row_bytes * static_cast<std::size_t>(y);
    rows[static_cast<std::size_t>(y)] = row;
    for (int x = 0; x < width; ++x) {
      const std::uint16_t v = values[static_cast<std::size_t>(y) * width + x];
      for (int c = 0; c < channels; ++c) {
        png_bytep p = row + (static_cast<std::size_t>(x) * channels + c) * bytes_per_sample;
        if (bytes_per_sample == 1) {
          p[0] = static_cast<png_byte>(v & 0xff);
        } else {
          p[0] = static_cast<png_byte>(v >> 8);
          p[1] = static_cast<png_byte>(v & 0xff);
        }
      }
    }
  }
  job.rows = rows.data();
  job.fp = std::fopen(file.c_str(), "wb");
  if (job.fp == nullptr) return false;
  const bool ok = run_write(&job);
  return std::fclose(job.fp) == 0 && ok;
}

bool read_png_grey16(const fs::path& file, int& width, int& height, std::vector<std::uint16_t>& values) {
  ReadJob job;
  job.header_only = true;
  job.fp = std::fopen(file.c_str(), "rb");
  if (job.fp == nullptr) return false;
  bool ok = run_read(&job);
  std::fclose(job.fp);
  if (!ok) return false;
  values.assign(static_cast<std::size_t>(job.width) * job.height, 0);
  std::vector<png_bytep> rows(job.height);
  job = ReadJob{};
  job.out = values.data();
  job.capacity = values.size();
  job.rows = rows.data();
  job.fp = std::fopen(file.c_str(), "rb");
  if (job.fp == nullptr) return false;
  ok = run_read(&job);
  std::fclose(job.fp);
  if (!ok) return false;
  // PNG samples are big-endian; swap each in place to host order.
  for (std::uint16_t& v : values) {
    const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
    v = static_cast<std::uint16_t>((b[0] << 8) | b[1]);
  }
  width = static_cast<int>(job.width);
  height = static_cast<int>(job.height);
  return true;
}

std::vector<std::uint16_t> pattern(int width, int height, std::uint32_t seed) {
  std::vector<std::uint16_t> v(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  std::uint32_t state = seed * 2654435761u + 1u;
  for (std::size_t i = 0; i < v.size(); ++i) {
    state = state * 1664525u + 1013904223u;
    v[i] = static_cast<std::uint16_t>(state >> 16);
  }
  if (!v.empty()) v[0] = 0;  // always one "no measurement" pixel
  return v;
}

std::vector<std::uint8_t> read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& file, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void write_text(const fs::path& file, std::string_view text) {
  std::ofstream out(file, std::ios::trunc);
  out << text;
}

namespace {

// Walks the chunk list; returns the chunk's offset and sets its data length, or 0.
std::size_t find_chunk(const std::vector<std::uint8_t>& png, std::string_view type, std::size_t& length) {
  std::size_t pos = 8;  // after the signature
  while (pos + 8 <= png.size()) {
    length = (static_cast<std::size_t>(png[pos]) << 24) | (static_cast<std::size_t>(png[pos + 1]) << 16) |
             (static_cast<std::size_t>(png[pos + 2]) << 8) | png[pos + 3];
    if (std::string_view(reinterpret_cast<const char*>(&png[pos + 4]), 4) == type) return pos;
    pos += 12 + length;
  }
  return 0;
}

}  // namespace

std::size_t chunk_data_offset(const std::vector<std::uint8_t>& png, std::string_view type) {
  std::size_t length = 0;
  const std::size_t pos = find_chunk(png, type, length);
  return pos == 0 ? 0 : pos + 8;
}

std::size_t chunk_crc_offset(const std::vector<std::uint8_t>& png, std::string_view type) {
  std::size_t length = 0;
  const std::size_t pos = find_chunk(png, type, length);
  return pos == 0 ? 0 : pos + 8 + length;
}

}  // namespace sf::hal::replay::testing
