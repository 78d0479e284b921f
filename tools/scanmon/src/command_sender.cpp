#include "scanmon/command_sender.hpp"

#include <unistd.h>

#include <algorithm>
#include <climits>
#include <utility>

namespace sf::scanmon {

bool parse_command_name(const std::string& name, std::int8_t& out) {
  if (name == "start") out = scanforge::command_t::START;
  else if (name == "stop") out = scanforge::command_t::STOP;
  else if (name == "export") out = scanforge::command_t::EXPORT;
  else return false;
  return true;
}

const char* command_name(std::int8_t command) {
  switch (command) {
    case scanforge::command_t::START: return "start";
    case scanforge::command_t::STOP: return "stop";
    case scanforge::command_t::EXPORT: return "export";
    case scanforge::command_t::RESEND: return "resend";
    default: return "unknown";
  }
}

std::string default_sender_name() {
  char host[HOST_NAME_MAX + 1] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0 || host[0] == '\0') return "scanmon";
  return std::string("scanmon@") + host;
}

CommandSender::CommandSender(bus::LcmBus& bus, const bus::CommandKey& key, std::string sender)
    : bus_(bus), key_(key), sender_(std::move(sender)) {}

Status CommandSender::publish(scanforge::command_t& command) {
  command.utime = bus::wall_utime();
  command.sender = sender_;
  last_nonce_ = std::max(last_nonce_ + 1, command.utime);
  command.nonce = last_nonce_;
  bus::sign_command(command, key_);
  Status status = bus_.publish(command);
  if (status) ++sent_;
  return status;
}

Status CommandSender::send(std::int8_t command_code) {
  scanforge::command_t command{};
  command.command = command_code;
  return publish(command);
}

Status CommandSender::send_resend(std::int64_t mesh_id, std::int32_t first_chunk, std::int32_t last_chunk) {
  scanforge::command_t command{};
  command.command = scanforge::command_t::RESEND;
  command.mesh_id = mesh_id;
  command.first_chunk = first_chunk;
  command.last_chunk = last_chunk;
  return publish(command);
}

}  // namespace sf::scanmon
