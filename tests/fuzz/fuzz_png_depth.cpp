// Fuzzes sf::hal::replay::PngDepthDecoder (read_header, decode) on a scratch file. Each input is
// tried as given and, when its chunk CRCs are wrong, again with them repaired, so that mutations
// reach libpng's chunk handling instead of stopping at the first CRC check. Invariants:
// - a header it accepts is 16-bit grey with sides in 1..kMaxSide;
// - decode succeeds only for the header's own size, writes nothing outside the image (canaries
//   around it in a 640x480 buffer, and the buffer's end is the image's last pixel, for ASan);
// - every failure is corrupt_data, one line naming the file.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "fuzz_common.hpp"
#include "hal/replay/png_depth.hpp"

namespace {

using sf::Status;
using sf::StatusCode;
using sf::hal::replay::PngDepthDecoder;
using sf::hal::replay::PngHeader;

constexpr int kBufferWidth = 640;
constexpr int kBufferHeight = 480;
constexpr std::uint16_t kCanary = 0xA5C3;

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t n = 0; n < 256; ++n) {
      std::uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::uint32_t load_be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

// Rewrites the CRC of every whole chunk after the signature; true if any byte changed.
bool repair_crcs(std::vector<std::uint8_t>& png) {
  bool changed = false;
  std::size_t pos = 8;
  while (png.size() - pos >= 12) {
    const std::size_t length = load_be32(&png[pos]);
    if (length > png.size() - pos - 12) break;
    const std::size_t crc_at = pos + 8 + length;
    const std::uint32_t crc = crc32(&png[pos + 4], 4 + length);
    for (int i = 0; i < 4; ++i) {
      const auto byte = static_cast<std::uint8_t>(crc >> (24 - 8 * i));
      changed = changed || png[crc_at + static_cast<std::size_t>(i)] != byte;
      png[crc_at + static_cast<std::size_t>(i)] = byte;
    }
    pos = crc_at + 4;
  }
  return changed;
}

// The largest length any chunk header declares, including a last chunk cut short by the file's end.
std::size_t largest_declared_chunk(const std::vector<std::uint8_t>& png) {
  std::size_t largest = 0;
  for (std::size_t pos = 8; png.size() >= pos + 8;) {
    const std::size_t length = load_be32(&png[pos]);
    largest = std::max(largest, length);
    if (length > png.size() - pos - 8) break;
    pos += 12 + length;
  }
  return largest;
}

void check_failure(const Status& s, const std::string& path, const char* what) {
  sf::fuzz::check(s.code() == StatusCode::corrupt_data, what, s.message());
  sf::fuzz::check_one_line(s.message(), "PNG error is not one line");
  sf::fuzz::check(s.message().starts_with(path), "PNG error does not name the file", s.message());
}

struct Harness {
  PngDepthDecoder decoder;
  std::vector<std::uint16_t> pixels;  // 640x480, sized once

  Harness() : pixels(static_cast<std::size_t>(kBufferWidth) * kBufferHeight) { decoder.reserve_rows(kBufferHeight); }

  // A width x height view with stride 640 whose last pixel is the buffer's last element.
  sf::pipe::ImageView<std::uint16_t> view(int width, int height) {
    const std::size_t span = static_cast<std::size_t>(height - 1) * kBufferWidth + static_cast<std::size_t>(width);
    return {pixels.data() + (pixels.size() - span), width, height, kBufferWidth};
  }

  void run(const std::vector<std::uint8_t>& bytes) {
    const auto file = sf::fuzz::ScratchDir::get().write("depth.png", bytes.data(), bytes.size());
    const std::string path = file.string();

    PngHeader header;
    const Status head = decoder.read_header(path.c_str(), header);
    if (!head) {
      check_failure(head, path, "PNG header error is not corrupt_data");
      // What the header refuses, decode refuses too.
      const Status full = decoder.decode(path.c_str(), view(kBufferWidth, kBufferHeight));
      sf::fuzz::check(!full, "decode accepted a file whose header was refused", head.message());
      check_failure(full, path, "PNG decode error is not corrupt_data");
      return;
    }
    sf::fuzz::check(header.bit_depth == 16 && header.color_type == 0, "read_header accepted a non-16-bit-grey PNG");
    sf::fuzz::check(header.width >= 1 && header.width <= PngDepthDecoder::kMaxSide && header.height >= 1 &&
                        header.height <= PngDepthDecoder::kMaxSide,
                    "read_header accepted sides outside 1..kMaxSide");

    if (header.width > kBufferWidth || header.height > kBufferHeight) {
      const Status full = decoder.decode(path.c_str(), view(kBufferWidth, kBufferHeight));
      sf::fuzz::check(!full, "decode accepted a PNG larger than its destination");
      check_failure(full, path, "PNG wrong-size error is not corrupt_data");
      return;
    }

    // Another height than the header's is refused.
    const int other_height = header.height < kBufferHeight ? header.height + 1 : header.height - 1;
    const Status other = decoder.decode(path.c_str(), view(header.width, other_height));
    sf::fuzz::check(!other, "decode accepted a destination of another size than the header's");
    check_failure(other, path, "PNG wrong-size error is not corrupt_data");

    std::fill(pixels.begin(), pixels.end(), kCanary);
    const auto dst = view(header.width, header.height);
    const Status s = decoder.decode(path.c_str(), dst);
    if (!s) check_failure(s, path, "PNG decode error is not corrupt_data");
    // Outside the image, the canaries must be intact, whatever the outcome.
    const std::uint16_t* first = dst.data;
    for (const std::uint16_t* p = pixels.data(); p < first; ++p) {
      if (*p != kCanary) sf::fuzz::fail("decode wrote before the image");
    }
    for (int y = 0; y + 1 < dst.height; ++y) {
      const std::uint16_t* gap = dst.row(y) + dst.width;
      for (int x = dst.width; x < kBufferWidth; ++x, ++gap) {
        if (*gap != kCanary) sf::fuzz::fail("decode wrote past the end of a row");
      }
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Harness harness;  // the decoder is built once, as a replay source does at open()
  std::vector<std::uint8_t> bytes(data, data + size);
  // Tag "png-chunk-size": libpng mallocs whatever length an ancillary chunk declares (1 GB for a
  // 64-byte file), which libFuzzer's -malloc_limit_mb reports; this skips such files.
  constexpr std::size_t kLargeChunkBytes = 8u << 20;
  if (sf::fuzz::skipped("png-chunk-size") && largest_declared_chunk(bytes) > kLargeChunkBytes) return 0;
  harness.run(bytes);
  if (size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0 && repair_crcs(bytes)) harness.run(bytes);
  return 0;
}
