#include "firmware/appliance/export_worker.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>

#include "base/quote.hpp"
#include "bus/lcm_bus.hpp"
#include "bus/mesh_chunks.hpp"
#include "firmware/appliance/export_naming.hpp"

namespace sf::fw::app {

void ExportWorker::start(const pipe::Pipeline& pipeline, ExportOptions options, MeshFileQueue& files,
                         OutputLines& lines) {
  stop();
  pipeline_ = &pipeline;
  options_ = std::move(options);
  files_ = &files;
  lines_ = &lines;
  pending_.clear();
  pending_.reserve(kMaxPending);
  next_mesh_id_ = bus::wall_utime();  // unique across restarts of this appliance
  quit_ = false;
  thread_ = std::thread([this] { run(); });
}

bool ExportWorker::request(ExportRequest request) {
  if (!requests_.push(request)) return false;
  { std::lock_guard lock(mutex_); }  // the worker is either waiting (and woken) or will see it
  wake_.notify_one();
  return true;
}

void ExportWorker::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

std::shared_ptr<const pipe::Mesh> ExportWorker::last_mesh() const {
  std::lock_guard lock(mutex_);
  return last_mesh_;
}

void ExportWorker::post(const ExportResult& result) {
  // The pipeline polls every loop; 8 results never wait for it unless it has stalled.
  while (!results_.push(result)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

void ExportWorker::run() {
  for (;;) {
    ExportRequest request{};
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return quit_ || !requests_.empty(); });
      if (!requests_.pop(request)) return;  // quit, nothing left
    }
    if (request == ExportRequest::finalize) finalize();
    else write_pending();
  }
}

void ExportWorker::finalize() {
  auto mesh = std::make_shared<pipe::Mesh>();
  pipeline_->extract_mesh(*mesh);
  ExportResult result;
  if (mesh->triangles.empty()) {
    result.kind = ExportResult::Kind::finalized_empty;
    result.message.set("the scan holds no surface: nothing to export");
  } else {
    {
      std::lock_guard lock(mutex_);
      last_mesh_ = mesh;
    }
    Pending scan;
    scan.mesh = std::move(mesh);
    scan.finished_at = std::time(nullptr);
    scan.written.assign(options_.formats.size(), false);
    pending_.push_back(std::move(scan));
    result.kind = ExportResult::Kind::finalized;
    result.message.set(std::to_string(pending_.back().mesh->vertices.size()) + " vertices, " +
                       std::to_string(pending_.back().mesh->triangles.size()) + " triangles");
  }
  result.pending = static_cast<int>(pending_.size());
  post(result);
}

void ExportWorker::write_pending() {
  ExportResult result;
  std::string error;
  std::error_code ec;
  std::filesystem::create_directories(options_.dir, ec);  // a failure shows in write_mesh's error
  for (std::size_t i = 0; i < pending_.size() && error.empty();) {
    Pending& scan = pending_[i];
    if (scan.base.empty()) {
      std::vector<std::string> reserved;
      for (const Pending& other : pending_)
        if (!other.base.empty()) reserved.push_back(other.base);
      const std::string wanted = scan_base_name(scan.finished_at);
      scan.base = free_export_base(options_.dir, wanted, options_.formats, reserved);
      if (scan.base.empty()) {
        error = escape_text(options_.dir) + ": no free name for " + wanted + " (" + wanted + " to " + wanted +
                "-9999 are taken)";
        std::fprintf(stderr, "scanforge: %s\n", error.c_str());
        break;
      }
    }
    for (std::size_t f = 0; f < options_.formats.size() && error.empty(); ++f)
      if (!scan.written[f] && write_one(scan, f, error)) scan.written[f] = true;
    if (!error.empty()) break;
    pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(i));
    ++result.scans_written;
  }
  result.pending = static_cast<int>(pending_.size());
  if (error.empty()) {
    result.kind = ExportResult::Kind::exported;
  } else {
    result.kind = ExportResult::Kind::export_failed;
    result.message.set(error + "; the scan is kept, EXPORT retries");
  }
  post(result);
}

bool ExportWorker::write_one(Pending& scan, std::size_t format_index, std::string& error) {
  const std::string file_name = scan.base + "." + extension_of(options_.formats[format_index]);
  const std::string path = (std::filesystem::path(options_.dir) / file_name).string();
  if (Status s = write_mesh(*scan.mesh, path); !s) {
    error = s.message();
    std::fprintf(stderr, "scanforge: %s\n", error.c_str());
    return false;
  }
  lines_->say(OutputLines::From::export_worker, "scanforge: exported %s (%zu vertices, %zu triangles)",
              escape_text(path).c_str(), scan.mesh->vertices.size(), scan.mesh->triangles.size());
  send_chunks(path, file_name);
  return true;
}

void ExportWorker::send_chunks(const std::string& path, const std::string& file_name) {
  // The bytes on disk, read back: what the laptop reassembles is the exported file exactly.
  std::ifstream in(path, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) {
    std::fprintf(stderr, "scanforge: cannot read back %s to send it: not sent\n", escape_text(path).c_str());
    return;
  }
  auto file = std::make_shared<MeshFile>();
  file->mesh_id = next_mesh_id_++;
  file->file_name = file_name;
  bus::ChunkingOptions chunking;
  chunking.zstd = options_.zstd;
  if (Status s = bus::make_mesh_chunks(bytes, file->mesh_id, file_name, bus::wall_utime(), chunking, file->chunks);
      !s) {
    std::fprintf(stderr, "scanforge: %s: not sent\n", s.message().c_str());
    return;
  }
  std::shared_ptr<const MeshFile> ready = std::move(file);
  while (!files_->push(ready)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

}  // namespace sf::fw::app
