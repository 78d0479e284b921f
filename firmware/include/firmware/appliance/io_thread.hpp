#pragma once
// The appliance's I/O thread: the only user of its LcmBus. It publishes what the pipeline loop
// queues (status, preview) and the export worker's mesh files as SCANFORGE_MESH chunks (paced,
// and kept for RESEND: the last kKeptFiles files), and receives SCANFORGE_COMMAND. Commands
// count only when enabled, and only when bus::CommandVerifier accepts them; every rejected one
// is one line on stderr naming the sender and the verdict, and is reported to the pipeline,
// which shows it in status. It also prints the appliance's stdout lines (lines()).
#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <scanforge/preview_t.hpp>
#include <scanforge/status_t.hpp>

#include "base/status.hpp"
#include "bus/command_auth.hpp"
#include "bus/lcm_bus.hpp"
#include "firmware/appliance/chunk_send_queue.hpp"
#include "firmware/appliance/export_worker.hpp"
#include "firmware/appliance/links.hpp"
#include "firmware/appliance/output_lines.hpp"
#include "firmware/appliance/spsc_queue.hpp"

namespace sf::fw::app {

struct IoOptions {
  std::string url;
  bool commands_enabled = false;
  bus::CommandKey key;
  std::int64_t max_age_us = 30'000'000;
  // Tests, on the I/O thread: after the bus is open (subscribe there: memq:// delivers only
  // within one LCM instance), and once every loop (publish commands there).
  std::function<void(bus::LcmBus&)> on_open;
  std::function<void(bus::LcmBus&)> on_tick;
};

class IoThread {
 public:
  static constexpr std::size_t kKeptFiles = 8;

  ~IoThread() { finish(); }
  // Opens the bus (io_error naming the URL) and starts the thread.
  Status start(IoOptions options);
  // Publishes what is queued, finishes sending the mesh files, then ends the thread.
  void finish();

  SpscQueue<scanforge::status_t, 16>& statuses() { return statuses_; }
  SpscQueue<scanforge::preview_t, 2>& previews() { return previews_; }
  MeshFileQueue& files() { return files_; }
  SpscQueue<RemoteCommand, 8>& commands() { return commands_; }
  // stdout, printed by this thread (output_lines.hpp): the pipeline's and the export worker's.
  OutputLines& lines() { return lines_; }

  std::uint64_t commands_rejected() const { return rejected_.load(); }
  std::uint64_t publish_failures() const { return publish_failures_.load(); }

 private:
  void run();
  // One step of work; true when there is more to do at once.
  bool publish_some();
  void on_command(const void* data, std::size_t size);
  void resend(std::int64_t mesh_id, std::int32_t first, std::int32_t last, const std::string& sender);
  void reject(const std::string& line);
  void count_publish(const Status& status);

  IoOptions options_;
  bus::LcmBus bus_;
  std::optional<bus::CommandVerifier> verifier_;
  SpscQueue<scanforge::status_t, 16> statuses_;
  SpscQueue<scanforge::preview_t, 2> previews_;
  MeshFileQueue files_;
  SpscQueue<RemoteCommand, 8> commands_;
  OutputLines lines_;
  std::deque<std::shared_ptr<const MeshFile>> kept_;
  ChunkSendQueue sending_;
  std::atomic<bool> finishing_{false};
  std::atomic<std::uint64_t> rejected_{0};
  std::atomic<std::uint64_t> publish_failures_{0};
  std::thread thread_;
};

}  // namespace sf::fw::app
