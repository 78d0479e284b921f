#include <gtest/gtest.h>

#include <cstdint>
#include <string_view>
#include <vector>

#include "hal/replay/png_depth.hpp"
#include "hal/test_replay_fixtures.hpp"

namespace sf::hal::replay {
namespace {

using testing::PngKind;
using testing::TempDir;

constexpr int kW = 9;  // odd sizes catch stride and row-pointer mistakes
constexpr int kH = 7;

// tests/fuzz/corpus/png_depth/fixed_text_chunk_declares_1gb.png: the signature, IHDR (5x2, 16-bit
// grey), then a tEXt chunk that declares 0x43500019 bytes (1.1 GB) and holds 23.
constexpr std::uint8_t kTextDeclares1Gb[] = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48, 0x44, 0x52,
    0x00, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 0x02, 0x10, 0x00, 0x00, 0x00, 0x00, 0xe5, 0x91, 0x95,
    0xc2, 0x43, 0x50, 0x00, 0x19, 0x74, 0x45, 0x58, 0x74, 0x43, 0x6f, 0x6d, 0x6d, 0x65, 0x6e, 0x74,
    0x00, 0x64, 0x65, 0x70, 0x74, 0x68, 0x20, 0x69, 0x6e, 0x20, 0x49, 0x44, 0x41, 0x54, 0x30, 0x82};

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) {
    c ^= data[i];
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xFFFFFFFFu;
}

// A whole chunk (length, type, data, CRC) of `type` holding `size` bytes: a keyword, its NUL,
// then filler.
std::vector<std::uint8_t> chunk(std::string_view type, std::size_t size) {
  std::vector<std::uint8_t> out(12 + size, 'x');
  for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(size >> (24 - 8 * i));
  std::copy(type.begin(), type.end(), out.begin() + 4);
  out[8] = 'k';
  out[9] = 0;
  const std::uint32_t crc = crc32(&out[4], 4 + size);
  for (int i = 0; i < 4; ++i)
    out[8 + size + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (24 - 8 * i));
  return out;
}

class PngDepthDecoderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    decoder_.reserve_rows(kH);
    image_.allocate(kW, kH, 0xBEEF);
  }
  std::string write(const std::string& name, const std::vector<std::uint16_t>& values, PngKind kind = PngKind::grey16,
                    int w = kW, int h = kH, bool interlaced = false) {
    const auto file = dir_.path() / name;
    EXPECT_TRUE(testing::write_png(file, w, h, values, kind, interlaced));
    return file.string();
  }
  // The status's message must name the file it is about, on one line.
  static void expect_names(const Status& s, const std::string& file) {
    EXPECT_NE(s.message().find(file), std::string::npos) << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << s.message();
  }

  TempDir dir_{"png"};
  PngDepthDecoder decoder_;
  pipe::DepthImage image_;
};

TEST_F(PngDepthDecoderTest, DecodesSixteenBitGreyValuesExactly) {
  std::vector<std::uint16_t> values = testing::pattern(kW, kH, 1);
  values[1] = 1;
  values[2] = 255;
  values[3] = 256;
  values[4] = 65535;
  const std::string file = write("a.png", values);
  ASSERT_TRUE(decoder_.decode(file.c_str(), image_.view()).is_ok());
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      ASSERT_EQ(image_.at(x, y), values[static_cast<std::size_t>(y * kW + x)]) << x << "," << y;
}

TEST_F(PngDepthDecoderTest, DecodesInterlacedImage) {
  const std::vector<std::uint16_t> values = testing::pattern(kW, kH, 2);
  const std::string file = write("i.png", values, PngKind::grey16, kW, kH, /*interlaced=*/true);
  ASSERT_TRUE(decoder_.decode(file.c_str(), image_.view()).is_ok());
  EXPECT_TRUE(std::equal(values.begin(), values.end(), image_.data()));
}

TEST_F(PngDepthDecoderTest, ReadsHeaderSizeAndFormat) {
  const std::string file = write("h.png", testing::pattern(5, 3, 3), PngKind::grey16, 5, 3);
  PngHeader header;
  ASSERT_TRUE(decoder_.read_header(file.c_str(), header).is_ok());
  EXPECT_EQ(header.width, 5);
  EXPECT_EQ(header.height, 3);
  EXPECT_EQ(header.bit_depth, 16);
  EXPECT_FALSE(header.interlaced);
}

TEST_F(PngDepthDecoderTest, MissingFileIsNotFound) {
  const std::string file = (dir_.path() / "nope.png").string();
  const Status s = decoder_.decode(file.c_str(), image_.view());
  EXPECT_EQ(s.code(), StatusCode::not_found);
  expect_names(s, file);
}

TEST_F(PngDepthDecoderTest, TextFileIsNotAPng) {
  const auto file = dir_.path() / "text.png";
  testing::write_text(file, "this is not an image\n");
  const Status s = decoder_.decode(file.c_str(), image_.view());
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  EXPECT_NE(s.message().find("not a PNG"), std::string::npos) << s.message();
  expect_names(s, file.string());
}

TEST_F(PngDepthDecoderTest, WrongCrcFailsAndTheNextFileStillDecodes) {
  const std::string good = write("good.png", testing::pattern(kW, kH, 4));
  std::vector<std::uint8_t> bytes = testing::read_bytes(good);
  const std::size_t crc = testing::chunk_crc_offset(bytes, "IDAT");
  ASSERT_GT(crc, 0u);
  bytes[crc + 3] ^= 0x40;
  const auto bad = dir_.path() / "bad_crc.png";
  testing::write_bytes(bad, bytes);

  const Status s = decoder_.decode(bad.c_str(), image_.view());
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  EXPECT_NE(s.message().find("CRC"), std::string::npos) << s.message();
  expect_names(s, bad.string());
  // The arena and buffers are reset per file: a good file after a bad one still decodes.
  EXPECT_TRUE(decoder_.decode(good.c_str(), image_.view()).is_ok());
}

TEST_F(PngDepthDecoderTest, FlippedCompressedByteIsCorrupt) {
  const std::string good = write("good.png", testing::pattern(kW, kH, 12));
  std::vector<std::uint8_t> bytes = testing::read_bytes(good);
  const std::size_t idat = testing::chunk_data_offset(bytes, "IDAT");
  ASSERT_GT(idat, 0u);
  bytes[idat + 1] ^= 0x10;  // the zlib header's check bits: inflate refuses before the CRC is reached
  const auto bad = dir_.path() / "bad_zlib.png";
  testing::write_bytes(bad, bytes);
  const Status s = decoder_.decode(bad.c_str(), image_.view());
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  expect_names(s, bad.string());
}

TEST_F(PngDepthDecoderTest, TruncatedFileIsCorruptWhereverItIsCut) {
  const std::string good = write("whole.png", testing::pattern(kW, kH, 5));
  const std::vector<std::uint8_t> bytes = testing::read_bytes(good);
  const std::size_t idat = testing::chunk_data_offset(bytes, "IDAT");
  // Inside the signature, inside IHDR, inside the image data, and just before IEND.
  for (std::size_t keep : {std::size_t{5}, std::size_t{20}, idat + 4, bytes.size() - 12}) {
    auto cut = bytes;
    cut.resize(keep);
    const auto file = dir_.path() / ("cut_" + std::to_string(keep) + ".png");
    testing::write_bytes(file, cut);
    const Status s = decoder_.decode(file.c_str(), image_.view());
    EXPECT_EQ(s.code(), StatusCode::corrupt_data) << "kept " << keep << " bytes: " << s.message();
    EXPECT_NE(s.message().find("truncated"), std::string::npos) << s.message();
    expect_names(s, file.string());
  }
}

TEST_F(PngDepthDecoderTest, EightBitGreyIsRefusedByItsFormat) {
  const std::string file = write("eight.png", testing::pattern(kW, kH, 6), PngKind::grey8);
  const Status s = decoder_.decode(file.c_str(), image_.view());
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  EXPECT_NE(s.message().find("is 8-bit grey, expected 16-bit grey"), std::string::npos) << s.message();
  expect_names(s, file);
  PngHeader header;
  EXPECT_EQ(decoder_.read_header(file.c_str(), header).code(), StatusCode::corrupt_data);
}

TEST_F(PngDepthDecoderTest, ColourAndAlphaAreRefusedByTheirFormat) {
  const std::string rgb = write("rgb.png", testing::pattern(kW, kH, 7), PngKind::rgb16);
  const Status s = decoder_.decode(rgb.c_str(), image_.view());
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  EXPECT_NE(s.message().find("is 16-bit RGB"), std::string::npos) << s.message();
  expect_names(s, rgb);
  const std::string ga = write("ga.png", testing::pattern(kW, kH, 8), PngKind::grey_alpha16);
  const Status s2 = decoder_.decode(ga.c_str(), image_.view());
  EXPECT_EQ(s2.code(), StatusCode::corrupt_data);
  EXPECT_NE(s2.message().find("grey+alpha"), std::string::npos) << s2.message();
}

TEST_F(PngDepthDecoderTest, WrongSizeNamesBothSizes) {
  const std::string file = write("small.png", testing::pattern(4, 3, 9), PngKind::grey16, 4, 3);
  const Status s = decoder_.decode(file.c_str(), image_.view());
  EXPECT_EQ(s.code(), StatusCode::corrupt_data);
  EXPECT_NE(s.message().find("is 4x3, expected 9x7"), std::string::npos) << s.message();
  expect_names(s, file);
}

TEST_F(PngDepthDecoderTest, DestinationTallerThanReservedRowsIsRefused) {
  pipe::DepthImage tall(kW, kH + 1);
  const std::string file = write("t.png", testing::pattern(kW, kH + 1, 10), PngKind::grey16, kW, kH + 1);
  EXPECT_EQ(decoder_.decode(file.c_str(), tall.view()).code(), StatusCode::invalid_argument);
}

TEST_F(PngDepthDecoderTest, VgaFrameDecodesWithoutHeapFallback) {
  constexpr int kVgaW = 640, kVgaH = 480;
  const std::vector<std::uint16_t> values = testing::pattern(kVgaW, kVgaH, 11);
  const auto file = dir_.path() / "vga.png";
  ASSERT_TRUE(testing::write_png(file, kVgaW, kVgaH, values, PngKind::grey16, false, /*compression=*/1));
  PngDepthDecoder decoder;
  decoder.reserve_rows(kVgaH);
  pipe::DepthImage image(kVgaW, kVgaH);
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(decoder.decode(file.c_str(), image.view()).is_ok());
  EXPECT_EQ(decoder.heap_fallbacks(), 0u);
  EXPECT_TRUE(std::equal(values.begin(), values.end(), image.data()));
}

TEST_F(PngDepthDecoderTest, ChunkDeclaringAGigabyteIsRefusedWithoutAllocatingIt) {
  const auto file = dir_.path() / "text_chunk_declares_1gb.png";
  testing::write_bytes(file, {std::begin(kTextDeclares1Gb), std::end(kTextDeclares1Gb)});
  PngHeader header;
  const Status head = decoder_.read_header(file.c_str(), header);
  EXPECT_EQ(head.code(), StatusCode::corrupt_data);
  EXPECT_NE(head.message().find("truncated"), std::string::npos) << head.message();
  expect_names(head, file.string());
  pipe::DepthImage image(5, 2);
  EXPECT_EQ(decoder_.decode(file.c_str(), image.view()).code(), StatusCode::corrupt_data);
  // libpng's allocations all fit the decoder's 256 KiB arena: none went to malloc.
  EXPECT_EQ(decoder_.heap_fallbacks(), 0u);
}

TEST_F(PngDepthDecoderTest, MetadataChunksLargerThanTheArenaAreSkippedAndTheImageDecodes) {
  const std::vector<std::uint16_t> values = testing::pattern(kW, kH, 13);
  const std::vector<std::uint8_t> plain = testing::read_bytes(write("plain.png", values));
  const std::size_t idat = testing::chunk_data_offset(plain, "IDAT") - 8;
  const std::size_t iend = testing::chunk_data_offset(plain, "IEND") - 8;
  ASSERT_TRUE(idat > 8 && iend > idat);
  // Every chunk that libpng 1.6 would read whole into one malloc'd buffer, before the image
  // (png_read_info) and after it (png_read_end).
  for (const std::string_view type : {"tEXt", "zTXt", "iTXt", "iCCP", "eXIf", "sPLT", "pCAL", "sCAL"}) {
    const std::vector<std::uint8_t> extra = chunk(type, PngDepthDecoder::kArenaBytes + 1000);
    std::vector<std::uint8_t> bytes(plain.begin(), plain.begin() + static_cast<std::ptrdiff_t>(idat));
    bytes.insert(bytes.end(), extra.begin(), extra.end());
    bytes.insert(bytes.end(), plain.begin() + static_cast<std::ptrdiff_t>(idat),
                 plain.begin() + static_cast<std::ptrdiff_t>(iend));
    bytes.insert(bytes.end(), extra.begin(), extra.end());
    bytes.insert(bytes.end(), plain.begin() + static_cast<std::ptrdiff_t>(iend), plain.end());
    const auto file = dir_.path() / ("big_" + std::string(type) + ".png");
    testing::write_bytes(file, bytes);

    std::fill(image_.data(), image_.data() + image_.size(), 0);
    const std::uint64_t fallbacks = decoder_.heap_fallbacks();
    const Status s = decoder_.decode(file.c_str(), image_.view());
    EXPECT_TRUE(s.is_ok()) << type << ": " << s.message();
    EXPECT_TRUE(std::equal(values.begin(), values.end(), image_.data())) << type;
    EXPECT_EQ(decoder_.heap_fallbacks(), fallbacks) << type << " went to malloc";
  }
}

}  // namespace
}  // namespace sf::hal::replay
