#pragma once
// The appliance's export thread: on STOP it extracts the mesh of the model (marching cubes,
// which allocates and takes long enough that the pipeline loop must not wait for it), holds it
// until every configured format is written to the export directory (atomically, write_mesh),
// prints one line per file written (through the I/O thread), and hands each file's bytes, as SCANFORGE_MESH chunks, to
// the I/O thread. A write that fails (disk full, read-only) leaves the scan held here; the next
// write_pending request tries again with the same names. Nothing is dropped: at most
// kMaxPending scans wait, and the pipeline starts no scan while that many do.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <ctime>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <scanforge/mesh_chunk_t.hpp>

#include "firmware/appliance/links.hpp"
#include "firmware/appliance/output_lines.hpp"
#include "firmware/appliance/spsc_queue.hpp"
#include "firmware/mesh_export.hpp"
#include "pipeline/mesh.hpp"
#include "pipeline/pipeline.hpp"

namespace sf::fw::app {

// One exported file as chunks, for the I/O thread (which keeps the last few for RESEND).
struct MeshFile {
  std::int64_t mesh_id = 0;
  std::string file_name;
  std::vector<scanforge::mesh_chunk_t> chunks;
};
using MeshFileQueue = SpscQueue<std::shared_ptr<const MeshFile>, 16>;

struct ExportOptions {
  std::string dir;
  std::vector<MeshFormat> formats{MeshFormat::ply, MeshFormat::stl};
  bool zstd = false;  // chunks compressed with zstd
};

class ExportWorker {
 public:
  static constexpr int kMaxPending = 4;

  ~ExportWorker() { stop(); }
  // pipeline: read only while a finalize request runs. files and lines (stdout): to the I/O thread.
  void start(const pipe::Pipeline& pipeline, ExportOptions options, MeshFileQueue& files, OutputLines& lines);
  // Pipeline thread. False when the request queue is full (it holds 4).
  bool request(ExportRequest request);
  bool poll(ExportResult& out) { return results_.pop(out); }
  // Finishes the request in hand, then ends the thread.
  void stop();

  // The last mesh finalized (tests compare the files with what write_mesh writes of it).
  std::shared_ptr<const pipe::Mesh> last_mesh() const;

 private:
  struct Pending {
    std::shared_ptr<const pipe::Mesh> mesh;
    std::time_t finished_at = 0;
    std::string base;           // chosen at the first attempt, kept for the retries
    std::vector<bool> written;  // per format
  };
  void run();
  void finalize();
  void write_pending();
  // false with *error set when the file could not be written.
  bool write_one(Pending& scan, std::size_t format_index, std::string& error);
  void send_chunks(const std::string& path, const std::string& file_name);
  void post(const ExportResult& result);

  const pipe::Pipeline* pipeline_ = nullptr;
  ExportOptions options_;
  MeshFileQueue* files_ = nullptr;
  OutputLines* lines_ = nullptr;
  SpscQueue<ExportRequest, 4> requests_;
  SpscQueue<ExportResult, 8> results_;
  std::vector<Pending> pending_;
  std::int64_t next_mesh_id_ = 0;
  mutable std::mutex mutex_;  // wake-ups, last_mesh_
  std::condition_variable wake_;
  bool quit_ = false;
  std::shared_ptr<const pipe::Mesh> last_mesh_;
  std::thread thread_;
};

}  // namespace sf::fw::app
