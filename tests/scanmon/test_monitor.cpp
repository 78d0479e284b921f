// The Monitor fed messages directly: state changes, errors, previews, malformed input, meshes.
#include <gtest/gtest.h>
#include <png.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "bus/channels.hpp"
#include "bus/mesh_chunks.hpp"
#include "encoded.hpp"
#include "scanmon/monitor.hpp"

namespace sf::scanmon {
namespace {

namespace fs = std::filesystem;
using testing::encoded;

class MonitorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("scanmon-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  template <typename Message>
  void feed(Monitor& monitor, const char* channel, const Message& message, std::int64_t utime = 0) {
    const auto bytes = encoded(message);
    monitor.on_message(channel, bytes.data(), bytes.size(), utime);
  }

  fs::path dir_;
  std::ostringstream out_, err_;
  Console console_{out_, err_, false};
};

scanforge::status_t status_in(std::int8_t state) {
  scanforge::status_t status{};
  status.state = state;
  status.tracking = 2;
  return status;
}

bus::ChunkingOptions chunks_of(int max_data) {
  bus::ChunkingOptions options;
  options.max_data = max_data;
  return options;
}

MonitorOptions meshes_into(const fs::path& dir) {
  MonitorOptions options;
  options.mesh_dir = dir.string();
  return options;
}

std::vector<std::uint8_t> file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST_F(MonitorTest, PrintsEveryStateChangeAsItsOwnLine) {
  Monitor monitor({}, console_);
  for (int state : {0, 1, 1, 2, 2, 5, 6, 1})
    feed(monitor, bus::kStatusChannel, status_in(static_cast<std::int8_t>(state)));
  const std::string out = out_.str();
  EXPECT_NE(out.find("state boot\n"), std::string::npos) << out;
  EXPECT_NE(out.find("state boot -> idle\n"), std::string::npos) << out;
  EXPECT_NE(out.find("state idle -> scanning\n"), std::string::npos) << out;
  EXPECT_NE(out.find("state scanning -> finalizing\n"), std::string::npos) << out;
  EXPECT_NE(out.find("state finalizing -> exporting\n"), std::string::npos) << out;
  EXPECT_NE(out.find("state exporting -> idle\n"), std::string::npos) << out;
  EXPECT_EQ(monitor.state_changes(), 6);
}

TEST_F(MonitorTest, PrintsANewErrorOnce) {
  Monitor monitor({}, console_);
  scanforge::status_t status = status_in(1);
  const std::string error = "disk full";
  status.last_error_length = static_cast<std::int16_t>(error.size());
  std::copy(error.begin(), error.end(), status.last_error);
  feed(monitor, bus::kStatusChannel, status);
  feed(monitor, bus::kStatusChannel, status);
  const std::string out = out_.str();
  EXPECT_EQ(out.find("error disk full\n"), out.rfind("error disk full\n")) << out;
  EXPECT_NE(out.find("error disk full\n"), std::string::npos) << out;
}

TEST_F(MonitorTest, MalformedMessagesAreCountedAndNamedNeverFatal) {
  Monitor monitor(meshes_into(dir_), console_);
  const std::uint8_t garbage[7] = {1, 2, 3, 4, 5, 6, 7};
  for (const char* channel : {bus::kStatusChannel, bus::kPreviewChannel, bus::kMeshChannel, bus::kCommandChannel})
    monitor.on_message(channel, garbage, sizeof(garbage), 0);
  scanforge::mesh_chunk_t chunk{};
  chunk.file_name = "a.ply";
  chunk.count = 1;
  chunk.size = 3;
  chunk.data = {1, 2, 3};
  chunk.crc32 = 12345;  // wrong
  feed(monitor, bus::kMeshChannel, chunk);
  EXPECT_EQ(monitor.malformed(), 5);
  const std::string err = err_.str();
  for (const char* channel : {"SCANFORGE_STATUS", "SCANFORGE_PREVIEW", "SCANFORGE_MESH", "SCANFORGE_COMMAND"})
    EXPECT_NE(err.find(std::string("malformed ") + channel + " message: "), std::string::npos) << err;
  EXPECT_EQ(monitor.channels().channels().at("SCANFORGE_MESH").messages, 2);
}

TEST_F(MonitorTest, SavesEachPreviewAsAGreyPng) {
  MonitorOptions options;
  options.preview_dir = dir_.string();
  Monitor monitor(options, console_);
  scanforge::preview_t preview{};
  preview.width = scanforge::preview_t::WIDTH;
  preview.height = scanforge::preview_t::HEIGHT;
  for (std::size_t i = 0; i < sizeof(preview.pixels); ++i) preview.pixels[i] = static_cast<std::uint8_t>(i * 7);
  feed(monitor, bus::kPreviewChannel, preview);
  feed(monitor, bus::kPreviewChannel, preview);
  ASSERT_EQ(monitor.previews_saved(), 2) << err_.str();
  EXPECT_TRUE(fs::exists(dir_ / "preview-000001.png"));

  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  ASSERT_TRUE(png_image_begin_read_from_file(&image, (dir_ / "preview-000000.png").c_str()));
  EXPECT_EQ(image.width, 160u);
  EXPECT_EQ(image.height, 120u);
  EXPECT_EQ(image.format, static_cast<png_uint_32>(PNG_FORMAT_GRAY));
  std::vector<std::uint8_t> pixels(PNG_IMAGE_SIZE(image));
  ASSERT_TRUE(png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr));
  EXPECT_TRUE(std::equal(pixels.begin(), pixels.end(), preview.pixels));
}

TEST_F(MonitorTest, ReassemblesOutOfOrderChunksIntoTheExactFile) {
  std::vector<std::uint8_t> file(200'000);
  for (std::size_t i = 0; i < file.size(); ++i) file[i] = static_cast<std::uint8_t>((i * 2654435761u) >> 13);
  std::vector<scanforge::mesh_chunk_t> chunks;
  ASSERT_TRUE(bus::make_mesh_chunks(file, 3, "scan-20261216-190501.ply", 1, {}, chunks));
  ASSERT_GE(chunks.size(), 4u);
  Monitor monitor(meshes_into(dir_), console_);
  for (std::size_t i = chunks.size(); i-- > 0;) feed(monitor, bus::kMeshChannel, chunks[i]);
  feed(monitor, bus::kMeshChannel, chunks[0]);  // a late duplicate
  EXPECT_EQ(monitor.meshes_written(), 1);
  EXPECT_EQ(monitor.malformed(), 0) << err_.str();
  EXPECT_EQ(file_bytes(dir_ / "scan-20261216-190501.ply"), file);
  EXPECT_NE(out_.str().find("mesh " + (dir_ / "scan-20261216-190501.ply").string() + " 200000 bytes"),
            std::string::npos)
      << out_.str();
}

TEST_F(MonitorTest, AnIncompleteMeshIsReportedWithItsMissingChunks) {
  std::vector<std::uint8_t> file(5 * 1000, 42);
  std::vector<scanforge::mesh_chunk_t> chunks;
  ASSERT_TRUE(bus::make_mesh_chunks(file, 9, "a.stl", 1, chunks_of(1000), chunks));
  Monitor monitor(meshes_into(dir_), console_);
  for (std::size_t i : {0u, 1u, 3u}) feed(monitor, bus::kMeshChannel, chunks[i]);
  monitor.report_incomplete();
  EXPECT_EQ(monitor.meshes_written(), 0);
  EXPECT_NE(err_.str().find("mesh 9 incomplete: chunks 2..2 missing"), std::string::npos) << err_.str();
  EXPECT_NE(err_.str().find("mesh 9 incomplete: chunks 4..4 missing"), std::string::npos) << err_.str();
  EXPECT_FALSE(fs::exists(dir_ / "a.stl"));
}

}  // namespace
}  // namespace sf::scanmon
