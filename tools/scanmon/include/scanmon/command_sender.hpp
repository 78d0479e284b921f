#pragma once
// Signed SCANFORGE_COMMAND messages from this laptop: the nonce counts up from the wall clock
// at the first command, so a restarted scanmon is never taken for a replay.
#include <cstdint>
#include <scanforge/command_t.hpp>
#include <string>

#include "bus/command_auth.hpp"
#include "bus/lcm_bus.hpp"

namespace sf::scanmon {

// "start", "stop", "export" -> START, STOP, EXPORT; false for anything else.
bool parse_command_name(const std::string& name, std::int8_t& out);
const char* command_name(std::int8_t command);
// "scanmon@<hostname>"
std::string default_sender_name();

class CommandSender {
 public:
  CommandSender(bus::LcmBus& bus, const bus::CommandKey& key, std::string sender);
  // Signs and publishes; io_error when LCM refuses.
  Status send(std::int8_t command);
  Status send_resend(std::int64_t mesh_id, std::int32_t first_chunk, std::int32_t last_chunk);
  int sent() const { return sent_; }

 private:
  Status publish(scanforge::command_t& command);

  bus::LcmBus& bus_;
  bus::CommandKey key_;
  std::string sender_;
  std::int64_t last_nonce_ = 0;
  int sent_ = 0;
};

}  // namespace sf::scanmon
