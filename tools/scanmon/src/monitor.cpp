#include "scanmon/monitor.hpp"

#include <cstdio>
#include <utility>

#include "base/atomic_file.hpp"
#include "bus/channels.hpp"
#include "bus/messages.hpp"
#include "scanmon/preview_png.hpp"
#include "scanmon/status_text.hpp"

namespace sf::scanmon {
namespace {

// Resend requests per poll at most: one command per run of missing chunks.
constexpr std::size_t kMaxRunsPerPoll = 256;

}  // namespace

Monitor::Monitor(MonitorOptions options, Console& console, CommandSender* resend)
    : options_(std::move(options)), console_(console), resend_(resend), planner_(options_.resend_timing) {}

void Monitor::report_malformed(const std::string& channel, const std::string& reason) {
  ++malformed_;
  console_.error("scanmon: malformed " + channel + " message: " + reason);
}

void Monitor::on_message(const std::string& channel, const void* data, std::size_t size, std::int64_t utime) {
  channels_.count(channel, utime);
  if (channel == bus::kStatusChannel) on_status(data, size);
  else if (channel == bus::kPreviewChannel) on_preview(data, size);
  else if (channel == bus::kMeshChannel) on_mesh_chunk(data, size, utime);
  else if (channel == bus::kCommandChannel) on_command(data, size);
}

void Monitor::on_status(const void* data, std::size_t size) {
  scanforge::status_t status;
  if (Status decoded = bus::decode_status(data, size, status); !decoded)
    return report_malformed(bus::kStatusChannel, decoded.message());
  if (status.state != last_state_) {
    console_.line(last_state_ < 0 ? "state " + state_name(status.state)
                                  : "state " + state_name(static_cast<std::int8_t>(last_state_)) + " -> " +
                                        state_name(status.state));
    last_state_ = status.state;
    ++state_changes_;
  }
  const std::string error = last_error_text(status);
  if (error != last_error_ && !error.empty()) console_.line("error " + error);
  last_error_ = error;
  console_.status(format_status_line(status));
}

void Monitor::on_preview(const void* data, std::size_t size) {
  scanforge::preview_t preview;
  if (Status decoded = bus::decode_preview(data, size, preview); !decoded)
    return report_malformed(bus::kPreviewChannel, decoded.message());
  if (options_.preview_dir.empty()) return;
  if (Status written = write_preview_png(preview_path(options_.preview_dir, previews_saved_), preview); !written)
    return console_.error("scanmon: " + written.message());
  ++previews_saved_;
}

void Monitor::on_command(const void* data, std::size_t size) {
  scanforge::command_t command;
  if (Status decoded = bus::decode_command(data, size, command); !decoded)
    return report_malformed(bus::kCommandChannel, decoded.message());
}

void Monitor::on_mesh_chunk(const void* data, std::size_t size, std::int64_t utime) {
  scanforge::mesh_chunk_t chunk;
  if (Status decoded = bus::decode_mesh_chunk(data, size, chunk); !decoded)
    return report_malformed(bus::kMeshChannel, decoded.message());
  if (options_.mesh_dir.empty()) return;
  std::string error;
  switch (reassembler_.add(chunk, &error)) {
    case bus::MeshReassembler::Added::new_chunk: planner_.chunk_stored(chunk.mesh_id, chunk.index, utime); break;
    case bus::MeshReassembler::Added::completed:
      planner_.chunk_stored(chunk.mesh_id, chunk.index, utime);  // other meshes: superseded
      planner_.forget(chunk.mesh_id);
      write_completed_meshes();
      break;
    case bus::MeshReassembler::Added::duplicate: break;
    case bus::MeshReassembler::Added::rejected: report_malformed(bus::kMeshChannel, error); break;
  }
  planner_.keep_at_most(reassembler_.incomplete());
}

void Monitor::write_completed_meshes() {
  bus::MeshReassembler::File file;
  while (reassembler_.take(file)) {
    const std::string path = options_.mesh_dir + "/" + file.file_name;
    std::string error;
    const auto write_bytes = [&](std::FILE* out) {
      return file.bytes.empty() || std::fwrite(file.bytes.data(), 1, file.bytes.size(), out) == file.bytes.size();
    };
    if (!write_file_atomic(path, "mesh", write_bytes, error)) {
      console_.error("scanmon: " + error);
      continue;
    }
    ++meshes_written_;
    console_.line("mesh " + path + " " + std::to_string(file.bytes.size()) + " bytes (mesh id " +
                  std::to_string(file.mesh_id) + ")");
  }
}

void Monitor::poll(std::int64_t now_us) {
  if (resend_ == nullptr || reassembler_.incomplete() == 0) return;
  for (const auto& run : planner_.due(reassembler_.missing(kMaxRunsPerPoll), now_us)) {
    const std::string what = "mesh " + std::to_string(run.mesh_id) + " chunks " + std::to_string(run.first_chunk) +
                             ".." + std::to_string(run.last_chunk);
    if (Status sent = resend_->send_resend(run.mesh_id, run.first_chunk, run.last_chunk); !sent)
      console_.error("scanmon: cannot request a resend of " + what + ": " + sent.message());
    else console_.line("resend " + what);
  }
}

void Monitor::report_incomplete() {
  for (const auto& run : reassembler_.missing())
    console_.error("scanmon: mesh " + std::to_string(run.mesh_id) + " incomplete: chunks " +
                   std::to_string(run.first_chunk) + ".." + std::to_string(run.last_chunk) + " missing");
}

}  // namespace sf::scanmon
