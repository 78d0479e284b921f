#pragma once
// Test-time fixtures for the replay sources: tiny PNGs written with libpng, byte edits for
// corrupt and truncated copies, and a temporary directory that cleans itself up.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace sf::hal::replay::testing {

namespace fs = std::filesystem;

// A fresh directory under the system temp dir, removed (with its contents) on destruction.
class TempDir {
 public:
  explicit TempDir(std::string_view tag);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

enum class PngKind { grey16, grey8, rgb16, grey_alpha16 };

// Writes width*height values as a PNG. 8-bit kinds keep the low byte; RGB repeats the value in
// every channel. Returns false (and the test should fail) if libpng refused.
bool write_png(const fs::path& file, int width, int height, const std::vector<std::uint16_t>& values,
               PngKind kind = PngKind::grey16, bool interlaced = false, int compression = 6);

// Reads a 16-bit grey PNG with libpng's classic API, separately from the decoder under test.
bool read_png_grey16(const fs::path& file, int& width, int& height, std::vector<std::uint16_t>& values);

// Deterministic test pattern, different for each seed, spanning small and large values.
std::vector<std::uint16_t> pattern(int width, int height, std::uint32_t seed);

std::vector<std::uint8_t> read_bytes(const fs::path& file);
void write_bytes(const fs::path& file, const std::vector<std::uint8_t>& bytes);
void write_text(const fs::path& file, std::string_view text);

// Offset of the first byte of data of the first chunk of type `type` ("IDAT"), or 0 if absent.
std::size_t chunk_data_offset(const std::vector<std::uint8_t>& png, std::string_view type);
// Offset of the 4-byte CRC that ends that chunk, or 0 if absent.
std::size_t chunk_crc_offset(const std::vector<std::uint8_t>& png, std::string_view type);

}  // namespace sf::hal::replay::testing
