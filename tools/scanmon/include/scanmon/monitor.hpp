#pragma once
// scanmon's processing of SCANFORGE_* messages, wherever they come from (the network or an
// lcm-logger file): status and state changes to the console, previews to PNG files, mesh
// chunks reassembled into files, resend requests for missing chunks, counts per channel.
// Malformed messages are reported (one line naming channel and reason) and counted.
#include <cstdint>
#include <string>

#include "bus/mesh_chunks.hpp"
#include "scanmon/channel_stats.hpp"
#include "scanmon/command_sender.hpp"
#include "scanmon/console.hpp"
#include "scanmon/resend_planner.hpp"

namespace sf::scanmon {

struct MonitorOptions {
  std::string mesh_dir;     // empty: meshes are not reassembled
  std::string preview_dir;  // empty: previews are not saved
  ResendTiming resend_timing;
};

class Monitor {
 public:
  // resend: where resend requests go; nullptr when commands are off (or from a log).
  Monitor(MonitorOptions options, Console& console, CommandSender* resend = nullptr);

  // data/size: the message as LCM delivers it; utime: when it was received or logged.
  void on_message(const std::string& channel, const void* data, std::size_t size, std::int64_t utime);
  // Sends the resend requests that are due at now_us (live mode calls it between messages).
  void poll(std::int64_t now_us);
  // One line on err per mesh still incomplete, naming its missing chunks (at the end).
  void report_incomplete();

  int meshes_written() const { return meshes_written_; }
  int malformed() const { return malformed_; }
  int previews_saved() const { return previews_saved_; }
  int state_changes() const { return state_changes_; }
  const ChannelStats& channels() const { return channels_; }

 private:
  void on_status(const void* data, std::size_t size);
  void on_preview(const void* data, std::size_t size);
  void on_mesh_chunk(const void* data, std::size_t size, std::int64_t utime);
  void on_command(const void* data, std::size_t size);
  void write_completed_meshes();
  void report_malformed(const std::string& channel, const std::string& reason);

  MonitorOptions options_;
  Console& console_;
  CommandSender* resend_;
  ChannelStats channels_;
  bus::MeshReassembler reassembler_;
  ResendPlanner planner_;
  int last_state_ = -1;  // none seen yet
  std::string last_error_;
  int meshes_written_ = 0;
  int malformed_ = 0;
  int previews_saved_ = 0;
  int state_changes_ = 0;
};

}  // namespace sf::scanmon
