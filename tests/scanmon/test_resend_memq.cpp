// Reassembly with resend requests over a real in-process LCM (memq://): a test publisher plays
// the appliance, loses every 5th chunk, and answers only correctly signed RESEND commands.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "bus/channels.hpp"
#include "bus/command_auth.hpp"
#include "bus/lcm_bus.hpp"
#include "bus/mesh_chunks.hpp"
#include "bus/messages.hpp"
#include "scanmon/monitor.hpp"

namespace sf::scanmon {
namespace {

namespace fs = std::filesystem;

// The appliance's side of the exchange, as far as this test needs it.
class TestPublisher {
 public:
  TestPublisher(bus::LcmBus& bus, const bus::CommandKey& key, std::vector<scanforge::mesh_chunk_t> chunks)
      : bus_(bus), verifier_(key, 10'000'000), chunks_(std::move(chunks)) {}

  void publish_all_but_every_fifth() {
    for (std::size_t i = 0; i < chunks_.size(); ++i)
      if (i % 5 != 4) {
        EXPECT_TRUE(bus_.publish(chunks_[i]));
      }
  }

  void answer(const void* data, std::size_t size) {
    scanforge::command_t command;
    ASSERT_TRUE(bus::decode_command(data, size, command));
    const bus::CommandVerdict verdict = verifier_.check(command, bus::wall_utime());
    if (verdict != bus::CommandVerdict::accepted) {
      ++refused;
      return;
    }
    ASSERT_EQ(command.command, std::int8_t{scanforge::command_t::RESEND});
    ++resends;
    for (std::int32_t i = command.first_chunk; i <= command.last_chunk && i < static_cast<int>(chunks_.size()); ++i)
      EXPECT_TRUE(bus_.publish(chunks_[static_cast<std::size_t>(i)]));
  }

  int resends = 0;
  int refused = 0;

 private:
  bus::LcmBus& bus_;
  bus::CommandVerifier verifier_;
  std::vector<scanforge::mesh_chunk_t> chunks_;
};

TEST(ScanmonResend, MissingChunksAreRequestedSignedAndTheFileCompletesByteIdentical) {
  const fs::path dir = fs::temp_directory_path() / ("scanmon-resend-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);

  bus::CommandKey key;
  for (std::size_t i = 0; i < key.bytes.size(); ++i) key.bytes[i] = static_cast<std::uint8_t>(i * 11 + 5);
  std::vector<std::uint8_t> file(23 * 1000 + 17);
  for (std::size_t i = 0; i < file.size(); ++i) file[i] = static_cast<std::uint8_t>(i ^ (i >> 8));
  std::vector<scanforge::mesh_chunk_t> chunks;
  bus::ChunkingOptions chunking;
  chunking.max_data = 1000;
  ASSERT_TRUE(bus::make_mesh_chunks(file, 41, "scan-test.ply", bus::wall_utime(), chunking, chunks));
  ASSERT_EQ(chunks.size(), 24u);  // chunks 4, 9, 14 and 19 are lost at first

  bus::LcmBus bus;
  ASSERT_TRUE(bus.open("memq://"));
  TestPublisher appliance(bus, key, chunks);
  ASSERT_TRUE(bus.subscribe(bus::kCommandChannel, [&](const std::string&, const void* data, std::size_t size,
                                                      std::int64_t) { appliance.answer(data, size); }));
  std::ostringstream out, err;
  Console console(out, err, false);
  CommandSender sender(bus, key, "scanmon@test");
  MonitorOptions options;
  options.mesh_dir = dir.string();
  options.resend_timing.idle_us = 20'000;  // a fast test; the same logic
  options.resend_timing.first_backoff_us = 20'000;
  Monitor monitor(options, console, &sender);
  ASSERT_TRUE(bus.subscribe(
      "SCANFORGE_.*", [&](const std::string& channel, const void* data, std::size_t size, std::int64_t recv_utime) {
        monitor.on_message(channel, data, size, recv_utime);
      }));

  appliance.publish_all_but_every_fifth();
  const std::int64_t give_up = bus::wall_utime() + 5'000'000;
  while (monitor.meshes_written() == 0 && bus::wall_utime() < give_up) {
    (void)bus.handle(10);
    monitor.poll(bus::wall_utime());
  }
  ASSERT_EQ(monitor.meshes_written(), 1) << err.str();
  EXPECT_GE(appliance.resends, 1);
  EXPECT_EQ(appliance.refused, 0);
  std::ifstream in(dir / "scan-test.ply", std::ios::binary);
  const std::vector<std::uint8_t> written{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  EXPECT_EQ(written, file);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sf::scanmon
