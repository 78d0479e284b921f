#include "firmware/appliance/io_thread.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <utility>

#include "base/quote.hpp"
#include "bus/channels.hpp"
#include "bus/messages.hpp"

namespace sf::fw::app {
namespace {

// Chunks go out one per loop with a short wait between them, so that a receiver's socket
// buffer (lcm-logger, scanmon on a laptop) is not flooded by a whole mesh at once.
constexpr int kChunkGapMs = 2;
constexpr int kIdleWaitMs = 10;
// finish() gives up on unsent chunks after this long (a wedged network must not hang exit).
constexpr auto kFinishBudget = std::chrono::seconds(30);

const char* command_name(std::int8_t command) {
  switch (command) {
    case scanforge::command_t::START: return "START";
    case scanforge::command_t::STOP: return "STOP";
    case scanforge::command_t::EXPORT: return "EXPORT";
    case scanforge::command_t::RESEND: return "RESEND";
    default: return "?";
  }
}

}  // namespace

Status IoThread::start(IoOptions options) {
  finish();
  options_ = std::move(options);
  if (Status s = bus_.open(options_.url); !s) return s;
  if (options_.commands_enabled) {
    verifier_.emplace(options_.key, options_.max_age_us);
    if (Status s = bus_.subscribe(bus::kCommandChannel, [this](const std::string&, const void* data, std::size_t size,
                                                               std::int64_t) { on_command(data, size); });
        !s)
      return s;
  }
  finishing_ = false;
  thread_ = std::thread([this] { run(); });
  return Status::ok();
}

void IoThread::finish() {
  if (!thread_.joinable()) return;
  finishing_ = true;
  thread_.join();
}

void IoThread::count_publish(const Status& status) {
  if (status) return;
  if (publish_failures_.fetch_add(1) == 0)  // the first says why; status counts the rest
    std::fprintf(stderr, "scanforge: %s (further failures are counted, not printed)\n", status.message().c_str());
}

bool IoThread::publish_some() {
  lines_.print();
  scanforge::status_t status;
  while (statuses_.pop(status)) count_publish(bus_.publish(status));
  scanforge::preview_t preview;
  while (previews_.pop(preview)) count_publish(bus_.publish(preview));
  std::shared_ptr<const MeshFile> file;
  // A new file waits in files_ while the send queue is full: it is sent later, never dropped.
  while (!sending_.full() && files_.pop(file)) {
    kept_.push_back(file);
    if (kept_.size() > kKeptFiles) kept_.pop_front();
    if (!file->chunks.empty()) (void)sending_.add(file, 0, static_cast<std::int32_t>(file->chunks.size()) - 1);
  }
  const scanforge::mesh_chunk_t* chunk = sending_.front();
  if (!chunk) return false;
  count_publish(bus_.publish(*chunk));
  sending_.pop_chunk();
  return !sending_.empty();
}

void IoThread::run() {
  if (options_.on_open) options_.on_open(bus_);
  std::optional<std::chrono::steady_clock::time_point> finish_by;
  for (;;) {
    const bool more = publish_some();
    if (options_.on_tick) options_.on_tick(bus_);
    // Drain what has arrived (memq:// hands over one message per call), then wait a little.
    for (int i = 0; i < 64 && bus_.handle(0).is_ok(); ++i) {}
    if (finishing_) {
      if (!finish_by) finish_by = std::chrono::steady_clock::now() + kFinishBudget;
      const bool queued = !statuses_.empty() || !previews_.empty() || !files_.empty() || !lines_.empty() || more;
      if (!queued) break;
      if (std::chrono::steady_clock::now() > *finish_by) {
        std::fprintf(stderr, "scanforge: exit with mesh chunks unsent (the network did not take them in %lld s)\n",
                     static_cast<long long>(kFinishBudget.count()));
        break;
      }
    }
    (void)bus_.handle(more ? kChunkGapMs : kIdleWaitMs);
  }
}

void IoThread::reject(const std::string& line) {
  const std::uint64_t count = rejected_.fetch_add(1) + 1;
  std::fprintf(stderr, "scanforge: %s\n", line.c_str());
  RemoteCommand note;
  note.accepted = false;
  note.note.set(line + " (" + std::to_string(count) + " rejected this run)");
  (void)commands_.push(note);  // full: the pipeline is behind; the count above still holds
}

void IoThread::on_command(const void* data, std::size_t size) {
  scanforge::command_t command;
  if (Status s = bus::decode_command(data, size, command); !s) {
    reject("remote command rejected: " + s.message());
    return;
  }
  const std::string sender = quote_text(command.sender);
  const bus::CommandVerdict verdict = verifier_->check(command, bus::wall_utime());
  if (verdict != bus::CommandVerdict::accepted) {
    reject(std::string("remote command ") + command_name(command.command) + " from " + sender +
           " rejected: " + bus::to_string(verdict));
    return;
  }
  if (command.command == scanforge::command_t::RESEND) {
    resend(command.mesh_id, command.first_chunk, command.last_chunk, sender);
    return;
  }
  RemoteCommand accepted;
  accepted.accepted = true;
  accepted.command = command.command;
  std::fprintf(stderr, "scanforge: remote command %s from %s accepted\n", command_name(command.command),
               sender.c_str());
  if (!commands_.push(accepted))
    std::fprintf(stderr, "scanforge: remote command %s dropped: 8 commands wait already\n",
                 command_name(command.command));
}

void IoThread::resend(std::int64_t mesh_id, std::int32_t first, std::int32_t last, const std::string& sender) {
  for (const auto& file : kept_) {
    if (file->mesh_id != mesh_id) continue;
    const auto count = static_cast<std::int32_t>(file->chunks.size());
    if (first >= count) break;
    const ChunkSendQueue::Added added = sending_.add(file, first, last);
    if (added == ChunkSendQueue::Added::dropped) {
      std::fprintf(stderr,
                   "scanforge: RESEND from %s: chunks %d..%d of mesh %lld dropped: %zu runs wait already "
                   "(%llu dropped this run)\n",
                   sender.c_str(), first, std::min(last, count - 1), static_cast<long long>(mesh_id),
                   ChunkSendQueue::kCapacity, static_cast<unsigned long long>(sending_.dropped()));
    } else if (added != ChunkSendQueue::Added::duplicate) {  // a repeated request is not news
      std::fprintf(stderr, "scanforge: resending chunks %d..%d of mesh %lld (%s) for %s\n", first,
                   std::min(last, count - 1), static_cast<long long>(mesh_id), file->file_name.c_str(), sender.c_str());
    }
    return;
  }
  std::fprintf(stderr, "scanforge: RESEND from %s: mesh %lld chunks %d..%d not held (the last %zu files are kept)\n",
               sender.c_str(), static_cast<long long>(mesh_id), first, last, kKeptFiles);
}

}  // namespace sf::fw::app
