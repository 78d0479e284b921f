// LcmBus on a real lcm::LCM over memq:// (in-process): every type published, received raw on
// its channel, and decoded by the checked decoders.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bus/bus_samples.hpp"
#include "bus/channels.hpp"
#include "bus/lcm_bus.hpp"
#include "bus/messages.hpp"

namespace sf::bus {
namespace {

struct Received {
  std::string channel;
  test::Bytes bytes;
  std::int64_t recv_utime = 0;
};

// Subscribes to regex and collects copies of what arrives (LCM's buffer lives only during the call).
Status collect(LcmBus& bus, const std::string& regex, std::vector<Received>& into) {
  return bus.subscribe(regex,
                       [&into](const std::string& channel, const void* data, std::size_t size, std::int64_t utime) {
                         const auto* bytes = static_cast<const std::uint8_t*>(data);
                         into.push_back({channel, test::Bytes(bytes, bytes + size), utime});
                       });
}

// Handles until nothing more comes.
void drain(LcmBus& bus) {
  for (int i = 0; i < 100 && bus.handle(0).is_ok(); ++i) {}
}

TEST(BusLcm, EveryTypeGoesOutOnItsChannelAndDecodes) {
  LcmBus bus;
  ASSERT_TRUE(bus.open("memq://").is_ok());
  EXPECT_TRUE(bus.is_open());
  std::vector<Received> got;
  ASSERT_TRUE(collect(bus, "SCANFORGE_.*", got).is_ok());

  const std::int64_t before = wall_utime();
  scanforge::command_t command = test::sample_command();
  command.mac.assign(32, 3);
  command.mac_size = 32;
  ASSERT_TRUE(bus.publish(test::sample_status()).is_ok());
  ASSERT_TRUE(bus.publish(test::sample_preview()).is_ok());
  ASSERT_TRUE(bus.publish(test::sample_chunk()).is_ok());
  ASSERT_TRUE(bus.publish(command).is_ok());
  drain(bus);

  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[0].channel, kStatusChannel);
  EXPECT_EQ(got[1].channel, kPreviewChannel);
  EXPECT_EQ(got[2].channel, kMeshChannel);
  EXPECT_EQ(got[3].channel, kCommandChannel);
  scanforge::status_t status{};
  ASSERT_TRUE(decode_status(got[0].bytes.data(), got[0].bytes.size(), status).is_ok());
  EXPECT_EQ(status.seq, test::sample_status().seq);
  scanforge::preview_t preview{};
  ASSERT_TRUE(decode_preview(got[1].bytes.data(), got[1].bytes.size(), preview).is_ok());
  EXPECT_EQ(test::encode(preview), test::encode(test::sample_preview()));
  scanforge::mesh_chunk_t chunk;
  ASSERT_TRUE(decode_mesh_chunk(got[2].bytes.data(), got[2].bytes.size(), chunk).is_ok());
  EXPECT_EQ(chunk.data, test::sample_chunk().data);
  scanforge::command_t back;
  ASSERT_TRUE(decode_command(got[3].bytes.data(), got[3].bytes.size(), back).is_ok());
  EXPECT_EQ(back.mac, command.mac);
  for (const Received& r : got) {
    EXPECT_GE(r.recv_utime, before - 1'000'000) << "LCM stamps arrival with the wall clock";
    EXPECT_LE(r.recv_utime, wall_utime() + 1'000'000);
  }
}

TEST(BusLcm, TheChannelIsARegex) {
  LcmBus bus;
  ASSERT_TRUE(bus.open("memq://").is_ok());
  std::vector<Received> status_or_preview, mesh;
  ASSERT_TRUE(collect(bus, "SCANFORGE_(STATUS|PREVIEW)", status_or_preview).is_ok());
  ASSERT_TRUE(collect(bus, kMeshChannel, mesh).is_ok());
  ASSERT_TRUE(bus.publish(test::sample_chunk()).is_ok());
  ASSERT_TRUE(bus.publish(test::sample_status()).is_ok());
  ASSERT_TRUE(bus.publish(test::sample_command()).is_ok());
  ASSERT_TRUE(bus.publish(test::sample_preview()).is_ok());
  drain(bus);
  ASSERT_EQ(status_or_preview.size(), 2u);
  EXPECT_EQ(status_or_preview[0].channel, kStatusChannel);
  EXPECT_EQ(status_or_preview[1].channel, kPreviewChannel);
  ASSERT_EQ(mesh.size(), 1u);
  EXPECT_EQ(mesh[0].channel, kMeshChannel);
}

TEST(BusLcm, HandleSaysTimeoutWhenNothingCame) {
  LcmBus bus;
  ASSERT_TRUE(bus.open("memq://").is_ok());
  std::vector<Received> got;
  ASSERT_TRUE(collect(bus, ".*", got).is_ok());
  EXPECT_EQ(bus.handle(0).code(), StatusCode::timeout);
  EXPECT_EQ(bus.handle(20).code(), StatusCode::timeout);
  ASSERT_TRUE(bus.publish(test::sample_status()).is_ok());
  EXPECT_TRUE(bus.handle(20).is_ok());
  EXPECT_EQ(got.size(), 1u);
}

TEST(BusLcm, ErrorsNameTheUrlOrChannel) {
  LcmBus bus;
  EXPECT_FALSE(bus.is_open());
  EXPECT_EQ(bus.publish(test::sample_status()).code(), StatusCode::not_started);
  EXPECT_EQ(bus.handle(0).code(), StatusCode::not_started);
  const Status bad = bus.open("nosuchprovider://x");
  EXPECT_EQ(bad.code(), StatusCode::io_error);
  EXPECT_NE(bad.message().find("nosuchprovider://x"), std::string::npos) << bad.message();
  EXPECT_FALSE(bus.is_open());

  ASSERT_TRUE(bus.open("memq://").is_ok());
  scanforge::mesh_chunk_t lying = test::sample_chunk();
  lying.size = 1000;  // lcm-gen's encode would read 995 bytes past the data
  const Status s = bus.publish(lying);
  EXPECT_EQ(s.code(), StatusCode::invalid_argument);
  EXPECT_NE(s.message().find(kMeshChannel), std::string::npos) << s.message();
  scanforge::command_t no_mac = test::sample_command();
  no_mac.mac_size = 32;
  EXPECT_EQ(bus.publish(no_mac).code(), StatusCode::invalid_argument);
}

TEST(BusLcm, ReopeningDropsTheOldSubscriptions) {
  LcmBus bus;
  ASSERT_TRUE(bus.open("memq://").is_ok());
  std::vector<Received> old_handler;
  ASSERT_TRUE(collect(bus, ".*", old_handler).is_ok());
  ASSERT_TRUE(bus.open("memq://").is_ok());
  ASSERT_TRUE(bus.publish(test::sample_status()).is_ok());
  drain(bus);
  EXPECT_TRUE(old_handler.empty());
}

}  // namespace
}  // namespace sf::bus
